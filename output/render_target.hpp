#pragma once

#include <memory>
#include <string>

#include "output/image.hpp"
#include "output/scene.hpp"

namespace stiffmap::output {

// The only seam between figures and the GL platform layer. A backend owns a GL (>= 3.0) context
// and an offscreen framebuffer object; the GL drawing itself (render_scene) is shared, so an
// EGL-surfaceless backend can replace OSMesa by implementing these three calls.
class RenderTarget {
 public:
  virtual ~RenderTarget() = default;
  // Makes the context current on this thread and binds a complete w×h framebuffer for drawing.
  virtual void begin(int width, int height) = 0;
  // Reads the framebuffer drawn since begin(), rows top to bottom, alpha 255.
  virtual Image read_rgba() = 0;
  // The same into `image`, which backends may fill reusing its pixel buffer's capacity.
  virtual void read_rgba_into(Image& image) { image = read_rgba(); }
  // "<backend>: <GL_VERSION> (<GL_RENDERER>)".
  virtual std::string describe() const = 0;
  // 330 for a 3.3+ context, 130 for a 3.0-3.2 one.
  virtual int glsl_version() const = 0;

  // GL objects that render_scene keeps from scene to scene in this target's context (shader
  // program, vertex array and buffer). A backend resets it, with its context current, before it
  // destroys the context.
  std::shared_ptr<void> painter_state;
};

// OSMesa: asks for a 3.3 core profile, falls back to a legacy context. Throws std::runtime_error
// with the reason when no usable context exists.
std::unique_ptr<RenderTarget> make_osmesa_target();

// This thread's target, created on first use (OSMesa) and kept until the thread ends.
RenderTarget& thread_render_target();

// Draws a scene with GL into `target`. Throws std::runtime_error on a GL error.
Image render_scene(const Scene& scene, RenderTarget& target);
// The same into `image` (see RenderTarget::read_rgba_into), for callers that render many scenes.
void render_scene(const Scene& scene, RenderTarget& target, Image& image);
Image render_scene(const Scene& scene);

}  // namespace stiffmap::output
