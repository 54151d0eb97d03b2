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
// one for reading. One pair is kept per size (up to kMaxSizes, least recently used dropped):
// llvmpipe zero-fills a renderbuffer when it is created (~40 MB at 1600x1200 with 4 samples), and
// a map's figures alternate between three heights.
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
  int width() const { return current_.width; }
  int height() const { return current_.height; }

  static constexpr std::size_t kMaxSizes = 4;

 private:
  struct Buffers {
    int width = 0, height = 0, samples = 0;
    GLuint draw_fbo = 0, draw_rb = 0, resolve_fbo = 0, resolve_rb = 0;
  };
  static Buffers create(int width, int height, int samples);
  static void destroy(Buffers& b);

  Buffers current_;                       // bound by the last bind()
  std::vector<Buffers> spare_;            // other sizes, most recently used last
  int pack_invert_ = -1;                  // GL_MESA_pack_invert: -1 not yet asked, 0 no, 1 yes
  std::vector<unsigned char> bottom_up_;  // without pack_invert: rows as read, before flipping
};

}  // namespace stiffmap::output
