#include <GL/osmesa.h>

#include <cstdio>
#include <stdexcept>
#include <vector>

#include "output/gl.hpp"
#include "output/render_target.hpp"

namespace stiffmap::output {
namespace {

class OsmesaBackend final : public RenderTarget {
 public:
  OsmesaBackend() {
    const int core[] = {OSMESA_FORMAT,
                        OSMESA_RGBA,
                        OSMESA_DEPTH_BITS,
                        0,
                        OSMESA_STENCIL_BITS,
                        0,
                        OSMESA_ACCUM_BITS,
                        0,
                        OSMESA_PROFILE,
                        OSMESA_CORE_PROFILE,
                        OSMESA_CONTEXT_MAJOR_VERSION,
                        3,
                        OSMESA_CONTEXT_MINOR_VERSION,
                        3,
                        0};
    context_ = OSMesaCreateContextAttribs(core, nullptr);
    if (context_ == nullptr) {
      context_ = OSMesaCreateContextExt(OSMESA_RGBA, 0, 0, 0, nullptr);
      legacy_ = true;
    }
    if (context_ == nullptr) throw std::runtime_error("OSMesa: cannot create a GL context");
    make_current();

    int major = 0, minor = 0;
    const char* version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
    if (version == nullptr || std::sscanf(version, "%d.%d", &major, &minor) != 2) {
      throw std::runtime_error("OSMesa: context reports no GL version");
    }
    if (major < 3) {
      throw std::runtime_error(std::string("OSMesa: GL ") + version +
                               " lacks framebuffer objects and GLSL 1.30 (need GL 3.0)");
    }
    glsl_ = (major > 3 || minor >= 3) ? 330 : 130;
    const char* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    description_ = std::string(legacy_ ? "OSMesa (legacy context): " : "OSMesa: ") + version +
                   " (" + (renderer ? renderer : "unknown renderer") + ")";
    GLint max_samples = 0;
    glGetIntegerv(GL_MAX_SAMPLES, &max_samples);
    samples_ = max_samples >= 4 ? 4 : 1;
    check_gl("OSMesa context set-up");
  }

  ~OsmesaBackend() override {
    make_current();
    painter_state.reset();
    framebuffer_.release();
    OSMesaMakeCurrent(nullptr, nullptr, GL_UNSIGNED_BYTE, 0, 0);
    OSMesaDestroyContext(context_);
  }

  void begin(int width, int height) override {
    if (width <= 0 || height <= 0) throw std::invalid_argument("figure size must be positive");
    make_current();
    framebuffer_.bind(width, height, samples_);
  }

  Image read_rgba() override {
    Image image;
    read_rgba_into(image);
    return image;
  }

  void read_rgba_into(Image& image) override {
    framebuffer_.read(image.rgba);
    image.width = framebuffer_.width();
    image.height = framebuffer_.height();
  }

  std::string describe() const override { return description_; }
  int glsl_version() const override { return glsl_; }

 private:
  void make_current() {
    // The default framebuffer is never drawn to (figures go to an FBO); OSMesa still needs one.
    if (!OSMesaMakeCurrent(context_, dummy_.data(), GL_UNSIGNED_BYTE, kDummySize, kDummySize)) {
      throw std::runtime_error("OSMesa: cannot make the context current");
    }
  }

  static constexpr int kDummySize = 4;
  OSMesaContext context_ = nullptr;
  bool legacy_ = false;
  int glsl_ = 330;
  std::string description_;
  int samples_ = 1;
  std::vector<unsigned char> dummy_ = std::vector<unsigned char>(kDummySize * kDummySize * 4);
  GlFramebuffer framebuffer_;
};

}  // namespace

std::unique_ptr<RenderTarget> make_osmesa_target() { return std::make_unique<OsmesaBackend>(); }

RenderTarget& thread_render_target() {
  thread_local std::unique_ptr<RenderTarget> target = make_osmesa_target();
  return *target;
}

}  // namespace stiffmap::output
