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

void GlFramebuffer::release() {
  if (draw_fbo_ != 0 && draw_fbo_ != resolve_fbo_) glDeleteFramebuffers(1, &draw_fbo_);
  if (draw_rb_ != 0 && draw_rb_ != resolve_rb_) glDeleteRenderbuffers(1, &draw_rb_);
  if (resolve_fbo_ != 0) glDeleteFramebuffers(1, &resolve_fbo_);
  if (resolve_rb_ != 0) glDeleteRenderbuffers(1, &resolve_rb_);
  draw_fbo_ = draw_rb_ = resolve_fbo_ = resolve_rb_ = 0;
  width_ = height_ = samples_ = 0;
}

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

void GlFramebuffer::create(int width, int height, int samples) {
  release();
  GLint max_size = 0;
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_size);
  if (width > max_size || height > max_size) {
    throw std::runtime_error("figure " + std::to_string(width) + "x" + std::to_string(height) +
                             " exceeds the GL renderbuffer limit " + std::to_string(max_size));
  }
  make_fbo(resolve_fbo_, resolve_rb_, width, height, 1);
  if (samples > 1) {
    make_fbo(draw_fbo_, draw_rb_, width, height, samples);
  } else {
    draw_fbo_ = resolve_fbo_;
    draw_rb_ = resolve_rb_;
  }
  width_ = width;
  height_ = height;
  samples_ = samples;
  check_gl("creating the framebuffer");
}

void GlFramebuffer::bind(int width, int height, int samples) {
  if (width != width_ || height != height_ || samples != samples_) create(width, height, samples);
  glBindFramebuffer(GL_FRAMEBUFFER, draw_fbo_);
  glViewport(0, 0, width, height);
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
  if (draw_fbo_ != resolve_fbo_) {
    glBindFramebuffer(GL_READ_FRAMEBUFFER, draw_fbo_);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, resolve_fbo_);
    glBlitFramebuffer(0, 0, width_, height_, 0, 0, width_, height_, GL_COLOR_BUFFER_BIT,
                      GL_NEAREST);
  }
  glBindFramebuffer(GL_READ_FRAMEBUFFER, resolve_fbo_);
  const std::size_t row = static_cast<std::size_t>(width_) * 4;
  const std::size_t size = row * static_cast<std::size_t>(height_);
  out.resize(size);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  if (pack_invert_ == 1) {
    // Rows come top-down straight into `out`.
    glPixelStorei(GL_PACK_INVERT_MESA, GL_TRUE);
    glReadPixels(0, 0, width_, height_, GL_RGBA, GL_UNSIGNED_BYTE, out.data());
    glPixelStorei(GL_PACK_INVERT_MESA, GL_FALSE);
  } else {
    bottom_up_.resize(size);
    glReadPixels(0, 0, width_, height_, GL_RGBA, GL_UNSIGNED_BYTE, bottom_up_.data());
    for (int y = 0; y < height_; ++y) {
      std::copy_n(bottom_up_.data() + (height_ - 1 - y) * row, row, out.data() + y * row);
    }
  }
  check_gl("reading the framebuffer");
  glFinish();
  for (std::size_t i = 3; i < size; i += 4) out[i] = 255;
}

}  // namespace stiffmap::output
