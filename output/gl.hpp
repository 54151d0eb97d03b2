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
// one for reading. It is kept at the largest size bound so far and a smaller figure is drawn into
// its bottom-left corner (viewport, resolve and read-back cover that corner only; the clear stays
// a whole-buffer one, llvmpipe's fast path). llvmpipe zero-fills a renderbuffer when it creates
// it (~40 MB at 1600x1200 with 4 samples), and a map's figures alternate between three heights.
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
  int width() const { return view_width_; }
  int height() const { return view_height_; }

 private:
  struct Buffers {
    int width = 0, height = 0, samples = 0;
    GLuint draw_fbo = 0, draw_rb = 0, resolve_fbo = 0, resolve_rb = 0;
  };
  static Buffers create(int width, int height, int samples);
  static void destroy(Buffers& b);

  int view_width_ = 0, view_height_ = 0;
  Buffers current_;
  int pack_invert_ = -1;                  // GL_MESA_pack_invert: -1 not yet asked, 0 no, 1 yes
  std::vector<unsigned char> bottom_up_;  // without pack_invert: rows as read, before flipping
};

}  // namespace stiffmap::output
