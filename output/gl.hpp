#pragma once

// GL entry points: libOSMesa exports the full GL API, so prototypes link directly. An EGL backend
// gets the same symbols from libOpenGL.
#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glext.h>

#include <string>
#include <vector>

namespace stiffmap::output {

// Throws std::runtime_error("<where>: GL error 0x....") if glGetError reports one.
void check_gl(const char* where);

// A colour framebuffer object, multisampled when the driver allows, resolved into a single-sample
// one for reading. Reused while the size stays the same.
class GlFramebuffer {
 public:
  GlFramebuffer() = default;
  GlFramebuffer(const GlFramebuffer&) = delete;
  GlFramebuffer& operator=(const GlFramebuffer&) = delete;
  ~GlFramebuffer();

  void bind(int width, int height, int samples);
  // Resolves (if multisampled) and reads RGBA rows, flipped to top-down, alpha 255.
  std::vector<unsigned char> read();
  // The same into `out`, reusing its capacity: a fresh 8 MB buffer per figure costs more in page
  // faults than the read itself.
  void read(std::vector<unsigned char>& out);
  void release();
  int width() const { return width_; }
  int height() const { return height_; }

 private:
  void create(int width, int height, int samples);

  int width_ = 0, height_ = 0, samples_ = 0;
  int pack_invert_ = -1;                  // GL_MESA_pack_invert: -1 not yet asked, 0 no, 1 yes
  std::vector<unsigned char> bottom_up_;  // without pack_invert: rows as read, before flipping
  GLuint draw_fbo_ = 0, draw_rb_ = 0, resolve_fbo_ = 0, resolve_rb_ = 0;
};

}  // namespace stiffmap::output
