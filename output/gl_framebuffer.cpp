#include <algorithm>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "output/gl.hpp"

namespace stiffmap::output {

void check_gl(const char* where) {
  const GLenum err = glGetError();
  if (err != GL_NO_ERROR) {
    char code[16];
    std::snprintf(code, sizeof code, "0x%04x", err);
    throw std::runtime_error(std::string(where) + ": GL error " + code);
  }
}

GlFramebuffer::~GlFramebuffer() { release(); }

void GlFramebuffer::destroy(Buffers& b) {
  if (b.draw_fbo != 0 && b.draw_fbo != b.resolve_fbo) glDeleteFramebuffers(1, &b.draw_fbo);
  if (b.draw_rb != 0 && b.draw_rb != b.resolve_rb) glDeleteRenderbuffers(1, &b.draw_rb);
  if (b.resolve_fbo != 0) glDeleteFramebuffers(1, &b.resolve_fbo);
  if (b.resolve_rb != 0) glDeleteRenderbuffers(1, &b.resolve_rb);
  b = Buffers{};
}

void GlFramebuffer::release() { destroy(current_); }

namespace {

void make_fbo(GLuint& fbo, GLuint& rb, int width, int height, int samples) {
  glGenRenderbuffers(1, &rb);
  glBindRenderbuffer(GL_RENDERBUFFER, rb);
  if (samples > 1) {
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_RGBA8, width, height);
  } else {
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
  }
  glGenFramebuffers(1, &fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb);
  const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
  if (status != GL_FRAMEBUFFER_COMPLETE) {
    char code[16];
    std::snprintf(code, sizeof code, "0x%04x", status);
    throw std::runtime_error("framebuffer object " + std::to_string(width) + "x" +
                             std::to_string(height) + " (" + std::to_string(samples) +
                             " samples) is incomplete: status " + code);
  }
}

}  // namespace

GlFramebuffer::Buffers GlFramebuffer::create(int width, int height, int samples) {
  GLint max_size = 0;
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_size);
  if (width > max_size || height > max_size) {
    throw std::runtime_error("figure " + std::to_string(width) + "x" + std::to_string(height) +
                             " exceeds the GL renderbuffer limit " + std::to_string(max_size));
  }
  Buffers b;
  try {
    make_fbo(b.resolve_fbo, b.resolve_rb, width, height, 1);
    if (samples > 1) {
      make_fbo(b.draw_fbo, b.draw_rb, width, height, samples);
    } else {
      b.draw_fbo = b.resolve_fbo;
      b.draw_rb = b.resolve_rb;
    }
    check_gl("creating the framebuffer");
  } catch (...) {
    destroy(b);
    throw;
  }
  b.width = width;
  b.height = height;
  b.samples = samples;
  return b;
}

void GlFramebuffer::bind(int width, int height, int samples) {
  if (width > current_.width || height > current_.height || samples != current_.samples) {
    // Grown to cover every size drawn so far, so alternating sizes never re-create it.
    const int w = samples == current_.samples ? std::max(width, current_.width) : width;
    const int h = samples == current_.samples ? std::max(height, current_.height) : height;
    destroy(current_);
    current_ = create(w, h, samples);
  }
  glBindFramebuffer(GL_FRAMEBUFFER, current_.draw_fbo);
  glViewport(0, 0, width, height);
  view_width_ = width;
  view_height_ = height;
  check_gl("binding the framebuffer");
}

std::vector<unsigned char> GlFramebuffer::read() {
  std::vector<unsigned char> out;
  read(out);
  return out;
}

void GlFramebuffer::read(std::vector<unsigned char>& out) {
  if (pack_invert_ < 0) {
    pack_invert_ = 0;
    GLint n = 0;
    glGetIntegerv(GL_NUM_EXTENSIONS, &n);
    for (GLint i = 0; i < n; ++i) {
      const char* name = reinterpret_cast<const char*>(glGetStringi(GL_EXTENSIONS, i));
      if (name != nullptr && std::strcmp(name, "GL_MESA_pack_invert") == 0) pack_invert_ = 1;
    }
  }
  if (current_.draw_fbo != current_.resolve_fbo) {
    glBindFramebuffer(GL_READ_FRAMEBUFFER, current_.draw_fbo);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, current_.resolve_fbo);
    glBlitFramebuffer(0, 0, view_width_, view_height_, 0, 0, view_width_, view_height_,
                      GL_COLOR_BUFFER_BIT, GL_NEAREST);
  }
  glBindFramebuffer(GL_READ_FRAMEBUFFER, current_.resolve_fbo);
  const std::size_t row = static_cast<std::size_t>(view_width_) * 4;
  const std::size_t size = row * static_cast<std::size_t>(view_height_);
  out.resize(size);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  if (pack_invert_ == 1) {
    // Rows come top-down straight into `out`.
    glPixelStorei(GL_PACK_INVERT_MESA, GL_TRUE);
    glReadPixels(0, 0, view_width_, view_height_, GL_RGBA, GL_UNSIGNED_BYTE, out.data());
    glPixelStorei(GL_PACK_INVERT_MESA, GL_FALSE);
  } else {
    bottom_up_.resize(size);
    glReadPixels(0, 0, view_width_, view_height_, GL_RGBA, GL_UNSIGNED_BYTE, bottom_up_.data());
    for (int y = 0; y < view_height_; ++y) {
      std::copy_n(bottom_up_.data() + (view_height_ - 1 - y) * row, row, out.data() + y * row);
    }
  }
  check_gl("reading the framebuffer");
  glFinish();
  for (std::size_t i = 3; i < size; i += 4) out[i] = 255;
}

}  // namespace stiffmap::output
