#include "output/scene.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>

namespace stiffmap::output {

Canvas::Canvas(int width, int height, Rgb background) {
  scene_.width = width;
  scene_.height = height;
  scene_.background = background;
}

void Canvas::set_clip(std::optional<ClipRect> clip) { clip_ = clip; }

Batch& Canvas::batch(BatchKind kind, int resource, float lo, float hi, int grid) {
  auto same_clip = [&](const Batch& b) {
    if (b.clip.has_value() != clip_.has_value()) return false;
    if (!clip_) return true;
    return b.clip->x0 == clip_->x0 && b.clip->y0 == clip_->y0 && b.clip->x1 == clip_->x1 &&
           b.clip->y1 == clip_->y1;
  };
  if (!scene_.batches.empty()) {
    Batch& last = scene_.batches.back();
    if (last.kind == kind && last.resource == resource && last.lo == lo && last.hi == hi &&
        last.grid == grid && same_clip(last)) {
      return last;
    }
  }
  scene_.batches.push_back(Batch{kind, {}, resource, lo, hi, clip_, grid});
  return scene_.batches.back();
}

void Canvas::push_solid(Eigen::Vector2d p, Color c) {
  scene_.batches.back().vertices.push_back({static_cast<float>(p.x()),
                                            static_cast<float>(p.y()),
                                            c.r,
                                            c.g,
                                            c.b,
                                            c.a,
                                            0,
                                            0,
                                            {0, 0, 0, 0}});
}

void Canvas::triangle(Eigen::Vector2d a, Eigen::Vector2d b, Eigen::Vector2d c, Color color) {
  batch(BatchKind::solid);
  push_solid(a, color);
  push_solid(b, color);
  push_solid(c, color);
}

void Canvas::rect(double x0, double y0, double x1, double y1, Color color) {
  triangle({x0, y0}, {x1, y0}, {x1, y1}, color);
  triangle({x0, y0}, {x1, y1}, {x0, y1}, color);
}

void Canvas::convex_polygon(const std::vector<Eigen::Vector2d>& points, Color color) {
  for (std::size_t i = 1; i + 1 < points.size(); ++i) {
    triangle(points[0], points[i], points[i + 1], color);
  }
}

void Canvas::circle(Eigen::Vector2d center, double radius, Color color) {
  const int n = std::clamp(static_cast<int>(radius * 4), 12, 64);
  std::vector<Eigen::Vector2d> points;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * std::numbers::pi * i / n;
    points.push_back(center + radius * Eigen::Vector2d(std::cos(a), std::sin(a)));
  }
  convex_polygon(points, color);
}

void Canvas::segment(Eigen::Vector2d a, Eigen::Vector2d b, const LineStyle& style) {
  const Eigen::Vector2d d = b - a;
  const double len = d.norm();
  if (len <= 0) return;
  const Eigen::Vector2d n = Eigen::Vector2d(-d.y(), d.x()) * (0.5 * style.width / len);
  triangle(a + n, b + n, b - n, style.color);
  triangle(a + n, b - n, a - n, style.color);
}

void Canvas::polyline(const std::vector<Eigen::Vector2d>& input, const LineStyle& style,
                      bool closed) {
  std::vector<Eigen::Vector2d> points = input;
  if (closed && points.size() > 2) points.push_back(points.front());
  if (points.size() < 2) return;
  const bool round_joins = style.width > 1.2;
  if (style.dash.empty()) {
    auto cross = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
      return a.x() * b.y() - a.y() * b.x();
    };
    // Consecutive segments along one straight line are drawn as one: the same band of pixels in
    // two triangles instead of two per segment plus a join (contours and reachability outlines
    // are long runs of collinear marching-squares segments).
    std::vector<Eigen::Vector2d> kept{points.front()};
    for (std::size_t i = 1; i + 1 < points.size(); ++i) {
      const Eigen::Vector2d d1 = points[i] - kept.back(), d2 = points[i + 1] - points[i];
      const bool straight =
          d1.dot(d2) > 0 && std::abs(cross(d1, d2)) <= 1e-9 * d1.norm() * d2.norm();
      if (!straight) kept.push_back(points[i]);
    }
    kept.push_back(points.back());
    // An opaque line's round join is left out where the line turns by less than ~2.6°: it would
    // cover under 0.05 px beyond the segments. (A translucent one keeps it: overlaps blend.)
    auto needs_join = [&](const Eigen::Vector2d& d1, const Eigen::Vector2d& d2) {
      return style.color.a < 1 || d1.dot(d2) < 0.999 * d1.norm() * d2.norm();
    };
    for (std::size_t i = 0; i + 1 < kept.size(); ++i) {
      segment(kept[i], kept[i + 1], style);
      if (!round_joins) continue;
      if (i + 2 < kept.size()) {
        if (needs_join(kept[i + 1] - kept[i], kept[i + 2] - kept[i + 1])) {
          circle(kept[i + 1], 0.5 * style.width, style.color);
        }
      } else if (closed && kept.size() > 2) {
        if (needs_join(kept[i + 1] - kept[i], kept[1] - kept[0])) {
          circle(kept[i + 1], 0.5 * style.width, style.color);
        }
      }
    }
    return;
  }
  std::size_t k = 0;
  double remaining = std::max(style.dash[0], 0.5);
  for (std::size_t i = 0; i + 1 < points.size(); ++i) {
    const Eigen::Vector2d a = points[i], b = points[i + 1];
    const double len = (b - a).norm();
    double s = 0;
    while (len - s > 1e-9) {
      const double step = std::min(remaining, len - s);
      if (k % 2 == 0) segment(a + (b - a) * (s / len), a + (b - a) * ((s + step) / len), style);
      s += step;
      remaining -= step;
      if (remaining <= 1e-9) {
        k = (k + 1) % style.dash.size();
        remaining = std::max(style.dash[k], 0.5);
      }
    }
  }
}

void Canvas::hline(double x0, double x1, double y, double width, Color color) {
  const double w = std::max(1.0, std::round(width));
  const double top = std::round(y - 0.5 * w);
  rect(std::round(x0), top, std::round(x1), top + w, color);
}

void Canvas::vline(double x, double y0, double y1, double width, Color color) {
  const double w = std::max(1.0, std::round(width));
  const double left = std::round(x - 0.5 * w);
  rect(left, std::round(y0), left + w, std::round(y1), color);
}

int Canvas::color_map_index(const ColorMap& map) {
  for (std::size_t i = 0; i < scene_.color_maps.size(); ++i) {
    if (scene_.color_maps[i] == &map) return static_cast<int>(i);
  }
  scene_.color_maps.push_back(&map);
  return static_cast<int>(scene_.color_maps.size()) - 1;
}

int Canvas::value_grid(ValueGrid grid) {
  scene_.value_grids.push_back(std::move(grid));
  return static_cast<int>(scene_.value_grids.size()) - 1;
}

void Canvas::field_run(double x0, double y0, double x1, double y1, int grid, int ix0, int ix1,
                       int iy, const ColorMap& map) {
  Batch& b = batch(BatchKind::field_grid, color_map_index(map), 0.0f, 1.0f, grid);
  const float run[4] = {static_cast<float>(ix0), static_cast<float>(ix1), static_cast<float>(iy),
                        0};
  auto push = [&](double x, double y, float u, float w) {
    b.vertices.push_back({static_cast<float>(x),
                          static_cast<float>(y),
                          0,
                          0,
                          0,
                          1,
                          u,
                          w,
                          {run[0], run[1], run[2], run[3]}});
  };
  push(x0, y0, run[0], 0);
  push(x1, y0, run[1], 0);
  push(x1, y1, run[1], 1);
  push(x0, y0, run[0], 0);
  push(x1, y1, run[1], 1);
  push(x0, y1, run[0], 1);
}

void Canvas::field_cell(double x0, double y0, double x1, double y1, const double v[4],
                        const ColorMap& map, double lo, double hi,
                        const std::vector<Eigen::Vector2d>* polygon) {
  const int index = color_map_index(map);
  // Values are normalised here in double precision so the GPU's floats only see [0, 1]
  // (a frequency map of 1234.5 to 1234.6 Hz would otherwise lose its contrast).
  float t[4];
  for (int k = 0; k < 4; ++k) t[k] = static_cast<float>((v[k] - lo) / (hi - lo));
  Batch& b = batch(BatchKind::field, index, 0.0f, 1.0f);
  auto push = [&](double x, double y, float u, float w) {
    b.vertices.push_back(
        {static_cast<float>(x), static_cast<float>(y), 0, 0, 0, 1, u, w, {t[0], t[1], t[2], t[3]}});
  };
  if (polygon == nullptr) {
    push(x0, y0, 0, 0);
    push(x1, y0, 1, 0);
    push(x1, y1, 1, 1);
    push(x0, y0, 0, 0);
    push(x1, y1, 1, 1);
    push(x0, y1, 0, 1);
    return;
  }
  // (u, v) is affine in position inside the rectangle, so per-vertex values are exact.
  auto uv = [&](const Eigen::Vector2d& p) {
    push(p.x(), p.y(), static_cast<float>((p.x() - x0) / (x1 - x0)),
         static_cast<float>((p.y() - y0) / (y1 - y0)));
  };
  for (std::size_t i = 1; i + 1 < polygon->size(); ++i) {
    uv((*polygon)[0]);
    uv((*polygon)[i]);
    uv((*polygon)[i + 1]);
  }
}

TextExtent Canvas::measure(std::string_view s, int size, FontStyle style) {
  const TextBitmap& bm = rasterize_text(s, size, style);
  return {static_cast<double>(bm.width), static_cast<double>(bm.height)};
}

ClipRect Canvas::text(std::string_view s, double x, double y, int size, Color color, HAlign h,
                      VAlign v, bool rotated, FontStyle style) {
  const TextBitmap& bm = rasterize_text(s, size, style);
  int index = -1;
  for (std::size_t i = 0; i < scene_.bitmaps.size(); ++i) {
    if (scene_.bitmaps[i] == &bm) index = static_cast<int>(i);
  }
  if (index < 0) {
    index = static_cast<int>(scene_.bitmaps.size());
    scene_.bitmaps.push_back(&bm);
  }
  // Along the reading direction `along` and across it `across` (down the glyphs).
  const double along = h == HAlign::left ? 0 : h == HAlign::center ? bm.width / 2.0 : bm.width;
  const double across = v == VAlign::top      ? 0
                        : v == VAlign::middle ? bm.height / 2.0
                        : v == VAlign::bottom ? bm.height
                                              : bm.baseline;
  int x0, y0, x1, y1;
  if (!rotated) {
    x0 = static_cast<int>(std::lround(x - along));
    y0 = static_cast<int>(std::lround(y - across));
    x1 = x0 + bm.width;
    y1 = y0 + bm.height;
  } else {
    // Rotated 90° counter-clockwise: reading goes up the page, glyph tops face left.
    x0 = static_cast<int>(std::lround(x - across));
    y1 = static_cast<int>(std::lround(y + along));
    x1 = x0 + bm.height;
    y0 = y1 - bm.width;
  }
  Batch& b = batch(BatchKind::text, index);
  auto push = [&](int px, int py, float u, float w) {
    b.vertices.push_back({static_cast<float>(px),
                          static_cast<float>(py),
                          color.r,
                          color.g,
                          color.b,
                          color.a,
                          u,
                          w,
                          {0, 0, 0, 0}});
  };
  if (!rotated) {
    push(x0, y0, 0, 0);
    push(x1, y0, 1, 0);
    push(x1, y1, 1, 1);
    push(x0, y0, 0, 0);
    push(x1, y1, 1, 1);
    push(x0, y1, 0, 1);
  } else {
    // Texture u runs along the text (bottom to top on screen), v across (left to right).
    push(x0, y1, 0, 0);
    push(x0, y0, 1, 0);
    push(x1, y0, 1, 1);
    push(x0, y1, 0, 0);
    push(x1, y0, 1, 1);
    push(x1, y1, 0, 1);
  }
  return {x0, y0, x1, y1};
}

}  // namespace stiffmap::output
