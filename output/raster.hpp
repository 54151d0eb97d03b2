#pragma once

#include "output/image.hpp"
#include "output/scene.hpp"

namespace stiffmap::output {

// Draws a scene on the CPU by the GL painter's rules (gl_painter.cpp): vertices snapped to 1/256
// px, four samples a pixel in the standard 4x pattern with a top-left fill rule, each primitive's
// colour computed once a pixel at its centre, source-alpha blending per sample (blending off for
// fields), samples averaged. A pixel is kept as four samples only once an edge crosses it, so the
// cost follows the drawn area and edges rather than 4x the frame. Deterministic; thread-safe
// (buffers are per thread). Throws std::invalid_argument for an empty frame.
void raster_scene(const Scene& scene, Image& image);
Image raster_scene(const Scene& scene);

}  // namespace stiffmap::output
