#include "output/figure.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <string_view>

#include "output/raster.hpp"
#include "output/render_target.hpp"

namespace stiffmap::output {
namespace {

constexpr Color kBlack{0, 0, 0, 1};
constexpr Color kAxisGrey{0.25f, 0.25f, 0.25f, 1};
constexpr Color kGridGrey{0.88f, 0.88f, 0.88f, 1};
constexpr Color kWhite{1, 1, 1, 1};

struct Box {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  double w() const { return x1 - x0; }
  double h() const { return y1 - y0; }
  ClipRect clip() const {
    return {static_cast<int>(std::floor(x0)), static_cast<int>(std::floor(y0)),
            static_cast<int>(std::ceil(x1)), static_cast<int>(std::ceil(y1))};
  }
};

ClipRect to_clip(const Box& b) { return b.clip(); }

struct Style {
  int font = 20;         // axis and colour-bar labels
  int tick_font = 17;    // tick labels, legends
  int title_font = 21;   // panel titles (bold)
  int figure_font = 24;  // figure title (bold)
  double line = 2;       // data lines
  double axis = 1;       // frames and ticks
  double tick = 6;       // tick length
  double pad = 6;
};

Style make_style(const Figure& f, double cell_w, double cell_h) {
  // Sizes follow the panel, so a panel printed ~8.5 cm wide (one journal column, or half the text
  // width in a 2-column layout) keeps ~7 pt labels whatever the pixel count.
  const double base = std::min(cell_w, cell_h * 4.0 / 3.0) * f.font_scale;
  Style s;
  s.font = std::max(10, static_cast<int>(std::lround(base * 0.027)));
  s.tick_font = std::max(9, static_cast<int>(std::lround(s.font * 0.85)));
  s.title_font = std::max(10, static_cast<int>(std::lround(s.font * 1.05)));
  s.figure_font = std::max(11, static_cast<int>(std::lround(s.font * 1.25)));
  s.axis = std::max(1.0, std::round(s.font / 18.0));
  s.line = std::max(1.5, s.font / 9.0);
  s.tick = std::round(s.font * 0.35);
  s.pad = std::round(s.font * 0.3);
  return s;
}

// Axis ticks: positions in data units, labels, and an optional "×10^k" note for the axis.
struct Ticks {
  std::vector<double> major;
  std::vector<std::string> labels;
  std::vector<double> minor;
  std::string multiplier;
};

Ticks linear_ticks(double lo, double hi, int target) {
  Ticks t;
  t.major = nice_ticks(lo, hi, target);
  const double step = t.major.size() > 1 ? t.major[1] - t.major[0] : nice_step(lo, hi, target);
  const double largest = std::max(std::abs(lo), std::abs(hi));
  int exponent = 0;
  if (largest > 0 && (largest < 1e-2 || largest >= 1e5)) {
    exponent = static_cast<int>(std::floor(std::log10(largest)));
    t.multiplier = "\u00d710^{" + format_number(exponent, 1) + "}";
  }
  const double scale = std::pow(10.0, -exponent);
  for (double v : t.major) t.labels.push_back(format_number(v * scale, step * scale));
  return t;
}

// The densest nice ticks whose labels fit along `pixels` without touching.
Ticks fitted_ticks(double lo, double hi, double pixels, int size, bool horizontal) {
  Ticks t;
  for (int target = 6; target >= 2; --target) {
    t = linear_ticks(lo, hi, target);
    double need = 0;
    for (const auto& l : t.labels) {
      const TextExtent e = Canvas::measure(l, size);
      need += horizontal ? e.width + size : 1.6 * e.height;
    }
    if (need <= pixels) break;
  }
  return t;
}

Ticks log_ticks(double lo_exp, double hi_exp) {
  Ticks t;
  const int first = static_cast<int>(std::ceil(lo_exp - 1e-9));
  const int last = static_cast<int>(std::floor(hi_exp + 1e-9));
  const int every = (last - first) > 8 ? 2 : 1;
  for (int k = first; k <= last; ++k) {
    if ((k - first) % every != 0) continue;
    t.major.push_back(std::pow(10.0, k));
    t.labels.push_back("10^{" + format_number(k, 1) + "}");
  }
  const bool sparse = t.major.size() < 2;
  if (sparse) {
    t.major.clear();
    t.labels.clear();
  }
  for (int k = first - 1; k <= last; ++k) {
    for (int m = 1; m <= 9; ++m) {
      const double v = m * std::pow(10.0, k);
      const double e = std::log10(v);
      if (!(e > lo_exp - 1e-9 && e < hi_exp + 1e-9)) continue;
      if (sparse && (m == 1 || m == 2 || m == 5)) {
        t.major.push_back(v);
        t.labels.push_back(k >= -3 && k <= 4
                               ? format_number(v, std::pow(10.0, k))
                               : std::to_string(m) + "\u00d710^{" + format_number(k, 1) + "}");
      } else if (m != 1) {
        t.minor.push_back(v);
      }
    }
  }
  return t;
}

double max_label_width(const std::vector<std::string>& labels, int size) {
  double w = 0;
  for (const auto& l : labels) w = std::max(w, Canvas::measure(l, size).width);
  return w;
}

struct Frame {
  Box plot;
  double x_min, x_max, y_min, y_max;  // log10 on log axes
  bool log_x = false, log_y = false;

  double px(double x) const {
    const double u = log_x ? std::log10(x) : x;
    return plot.x0 + (u - x_min) / (x_max - x_min) * plot.w();
  }
  double py(double y) const {
    const double u = log_y ? std::log10(y) : y;
    return plot.y1 - (u - y_min) / (y_max - y_min) * plot.h();
  }
  Eigen::Vector2d p(Eigen::Vector2d d) const { return {px(d.x()), py(d.y())}; }
};

struct LegendEntry {
  enum Kind { line, swatch, point } kind = line;
  std::string label;
  Color color;
  bool dashed = false;
  Marker marker = Marker::none;
  double width = 2;
};

void draw_marker(Canvas& c, Eigen::Vector2d p, Marker m, double r, Color color) {
  switch (m) {
    case Marker::none:
      return;
    case Marker::circle:
      c.circle(p, r, color);
      return;
    case Marker::square:
      c.rect(p.x() - 0.85 * r, p.y() - 0.85 * r, p.x() + 0.85 * r, p.y() + 0.85 * r, color);
      return;
    case Marker::triangle:
      c.triangle(p + Eigen::Vector2d(0, -1.15 * r), p + Eigen::Vector2d(r, 0.75 * r),
                 p + Eigen::Vector2d(-r, 0.75 * r), color);
      return;
    case Marker::diamond:
      c.convex_polygon({p + Eigen::Vector2d(0, -1.2 * r), p + Eigen::Vector2d(r, 0),
                        p + Eigen::Vector2d(0, 1.2 * r), p + Eigen::Vector2d(-r, 0)},
                       color);
      return;
  }
}

double legend_column_width(const std::vector<LegendEntry>& entries, const Style& s) {
  double w = 0;
  for (const auto& e : entries) w = std::max(w, Canvas::measure(e.label, s.tick_font).width);
  return w + s.tick_font * 2.6 + 3 * s.pad;
}

Eigen::Vector2d legend_size(const std::vector<LegendEntry>& entries, const Style& s,
                            int columns = 1) {
  const double row = s.tick_font * 1.45;
  const std::size_t rows = (entries.size() + columns - 1) / columns;
  return {columns * legend_column_width(entries, s), rows * row + 1.6 * s.pad};
}

// The most legend columns that fit in `width`, at most one per entry.
int legend_columns(const std::vector<LegendEntry>& entries, const Style& s, double width) {
  const double col = legend_column_width(entries, s);
  return std::clamp(static_cast<int>(width / col), 1,
                    std::max(1, static_cast<int>(entries.size())));
}

Box draw_legend(Canvas& c, const std::vector<LegendEntry>& entries, Eigen::Vector2d top_left,
                const Style& s, bool framed, int columns = 1) {
  const Eigen::Vector2d size = legend_size(entries, s, columns);
  const double col_w = legend_column_width(entries, s);
  Box box{top_left.x(), top_left.y(), top_left.x() + size.x(), top_left.y() + size.y()};
  if (framed) {
    c.rect(box.x0, box.y0, box.x1, box.y1, Color{1, 1, 1, 0.9f});
    const Color edge{0.6f, 0.6f, 0.6f, 1};
    c.hline(box.x0, box.x1, box.y0 + 0.5, 1, edge);
    c.hline(box.x0, box.x1, box.y1 - 0.5, 1, edge);
    c.vline(box.x0 + 0.5, box.y0, box.y1, 1, edge);
    c.vline(box.x1 - 0.5, box.y0, box.y1, 1, edge);
  }
  const double row = s.tick_font * 1.45;
  const double sample = s.tick_font * 2.0;
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const LegendEntry& e = entries[i];
    const double cy = box.y0 + 0.8 * s.pad + (i / columns + 0.5) * row;
    const double sx0 = box.x0 + (i % columns) * col_w + 1.2 * s.pad, sx1 = sx0 + sample;
    if (e.kind == LegendEntry::swatch) {
      const double half = s.tick_font * 0.45;
      const double mid = 0.5 * (sx0 + sx1);
      c.rect(mid - 1.4 * half, cy - half, mid + 1.4 * half, cy + half, e.color);
    } else {
      if (e.kind == LegendEntry::line) {
        LineStyle ls{e.width, e.color, {}};
        if (e.dashed) ls.dash = {3 * e.width, 2 * e.width};
        c.polyline({{sx0, cy}, {sx1, cy}}, ls);
      }
      draw_marker(c, {0.5 * (sx0 + sx1), cy}, e.marker, s.tick_font * 0.3, e.color);
    }
    c.text(e.label, sx1 + 1.5 * s.pad, cy, s.tick_font, kBlack, HAlign::left, VAlign::middle);
  }
  return box;
}

// Picks the plot corner whose legend box covers the fewest of `points` (pixels).
Eigen::Vector2d best_corner(const Box& plot, Eigen::Vector2d size,
                            const std::vector<Eigen::Vector2d>& points, double inset) {
  const Eigen::Vector2d corners[4] = {{plot.x1 - inset - size.x(), plot.y0 + inset},
                                      {plot.x0 + inset, plot.y0 + inset},
                                      {plot.x1 - inset - size.x(), plot.y1 - inset - size.y()},
                                      {plot.x0 + inset, plot.y1 - inset - size.y()}};
  int best = 0;
  std::size_t best_count = std::numeric_limits<std::size_t>::max();
  for (int k = 0; k < 4; ++k) {
    std::size_t count = 0;
    for (const auto& p : points) {
      if (p.x() >= corners[k].x() && p.x() <= corners[k].x() + size.x() &&
          p.y() >= corners[k].y() && p.y() <= corners[k].y() + size.y()) {
        ++count;
      }
    }
    if (count < best_count) {
      best_count = count;
      best = k;
    }
  }
  return corners[best];
}

// Frame, ticks, tick labels and axis labels around a plot box.
void draw_axes(Canvas& c, const Frame& f, const Ticks& xt, const Ticks& yt,
               const std::string& x_label, const std::string& y_label, const Style& s, bool grid,
               PanelLayout& layout) {
  const Box& p = f.plot;
  if (grid) {
    for (double v : xt.major) c.vline(f.px(v), p.y0, p.y1, 1, kGridGrey);
    for (double v : yt.major) c.hline(p.x0, p.x1, f.py(v), 1, kGridGrey);
  }
  const double a = s.axis;
  c.hline(p.x0 - a, p.x1 + a, p.y0 - 0.5 * a, a, kAxisGrey);
  c.hline(p.x0 - a, p.x1 + a, p.y1 + 0.5 * a, a, kAxisGrey);
  c.vline(p.x0 - 0.5 * a, p.y0, p.y1, a, kAxisGrey);
  c.vline(p.x1 + 0.5 * a, p.y0, p.y1, a, kAxisGrey);

  const double x_text_top = p.y1 + a + s.tick + s.pad;
  for (std::size_t i = 0; i < xt.major.size(); ++i) {
    const double x = f.px(xt.major[i]);
    c.vline(x, p.y1 + a, p.y1 + a + s.tick, a, kAxisGrey);
    c.text(xt.labels[i], x, x_text_top, s.tick_font, kBlack, HAlign::center, VAlign::top);
  }
  for (double v : xt.minor) c.vline(f.px(v), p.y1 + a, p.y1 + a + 0.55 * s.tick, a, kAxisGrey);
  double label_w = 0;
  for (std::size_t i = 0; i < yt.major.size(); ++i) {
    const double y = f.py(yt.major[i]);
    c.hline(p.x0 - a - s.tick, p.x0 - a, y, a, kAxisGrey);
    const ClipRect r = c.text(yt.labels[i], p.x0 - a - s.tick - s.pad, y, s.tick_font, kBlack,
                              HAlign::right, VAlign::middle);
    label_w = std::max(label_w, static_cast<double>(r.x1 - r.x0));
  }
  for (double v : yt.minor) c.hline(p.x0 - a - 0.55 * s.tick, p.x0 - a, f.py(v), a, kAxisGrey);

  const double tick_h = Canvas::measure("0", s.tick_font).height;
  layout.x_label = c.text(x_label, 0.5 * (p.x0 + p.x1), x_text_top + tick_h + s.pad, s.font, kBlack,
                          HAlign::center, VAlign::top);
  if (!xt.multiplier.empty()) {
    c.text(xt.multiplier, p.x1, x_text_top + tick_h + s.pad, s.tick_font, kBlack, HAlign::right,
           VAlign::top);
  }
  layout.y_label = c.text(y_label, p.x0 - a - s.tick - 2 * s.pad - label_w, 0.5 * (p.y0 + p.y1),
                          s.font, kBlack, HAlign::center, VAlign::bottom, true);
  if (!yt.multiplier.empty()) {
    c.text(yt.multiplier, p.x0, p.y0 - s.pad, s.tick_font, kBlack, HAlign::left, VAlign::bottom);
  }
}

// Space the axes need outside the plot box.
struct Margins {
  double left, right, top, bottom;
};

Margins axis_margins(const Ticks& yt, const Style& s, bool title) {
  const double tick_h = Canvas::measure("0", s.tick_font).height;
  const double label_h = Canvas::measure("x", s.font).height;
  Margins m;
  m.left = s.axis + s.tick + 2 * s.pad + max_label_width(yt.labels, s.tick_font) + label_h;
  m.bottom = s.axis + s.tick + 2 * s.pad + tick_h + label_h;
  m.top = s.pad + (title ? Canvas::measure("T", s.title_font, FontStyle::bold).height + s.pad : 0) +
          (yt.multiplier.empty() ? 0 : tick_h);
  m.right = s.pad + s.axis;
  return m;
}

// Places a plot box in `cell` after margins; equal_aspect keeps mm square.
Box place_plot(const Box& cell, const Margins& m, double right_extra, bool equal_aspect,
               double data_w, double data_h) {
  const double inset = 0.02 * std::min(cell.w(), cell.h());
  Box avail{cell.x0 + inset + m.left, cell.y0 + inset + m.top,
            cell.x1 - inset - m.right - right_extra, cell.y1 - inset - m.bottom};
  if (avail.w() < 20 || avail.h() < 20) {
    throw std::invalid_argument("figure too small for its panels: enlarge --width/--height");
  }
  if (!equal_aspect) return avail;
  const double scale = std::min(avail.w() / data_w, avail.h() / data_h);
  const double w = data_w * scale, h = data_h * scale;
  const double ox = 0.5 * (avail.w() - w), oy = 0.5 * (avail.h() - h);
  return {std::round(avail.x0 + ox), std::round(avail.y0 + oy), std::round(avail.x0 + ox + w),
          std::round(avail.y0 + oy + h)};
}

void draw_title(Canvas& c, const std::string& title, const Box& plot, const Style& s,
                const Ticks& yt, PanelLayout& layout) {
  if (title.empty()) return;
  const double tick_h = Canvas::measure("0", s.tick_font).height;
  const double y = plot.y0 - s.axis - s.pad - (yt.multiplier.empty() ? 0 : tick_h);
  layout.title = c.text(title, 0.5 * (plot.x0 + plot.x1), y, s.title_font, kBlack, HAlign::center,
                        VAlign::bottom, false, FontStyle::bold);
}

void draw_overlays(Canvas& c, const Frame& f, const std::vector<Overlay>& overlays,
                   const Style& s) {
  for (const Overlay& o : overlays) {
    Polyline px;
    for (const auto& p : o.points_mm) px.push_back(f.p(p));
    LineStyle ls{o.width_px > 0 ? o.width_px : s.line, Color::from(o.color), {}};
    if (o.dashed) ls.dash = {4 * ls.width, 3 * ls.width};
    c.polyline(px, ls, o.closed);
  }
}

void add_overlay_legend(std::vector<LegendEntry>& entries, const std::vector<Overlay>& overlays,
                        const Style& s) {
  for (const Overlay& o : overlays) {
    if (o.label.empty()) continue;
    entries.push_back({LegendEntry::line, o.label, Color::from(o.color), o.dashed, Marker::none,
                       o.width_px > 0 ? o.width_px : s.line});
  }
}

bool finite4(const double v[4]) {
  return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]) && std::isfinite(v[3]);
}

// --- heat map -----------------------------------------------------------------------------------

void draw_contours(Canvas& c, const Frame& f, const FieldGrid& field,
                   const std::vector<double>& levels, double step, const Style& s) {
  const LineStyle ls{std::max(1.0, s.line * 0.6), Color{0.1f, 0.1f, 0.1f, 0.85f}, {}};
  std::vector<Box> placed;
  for (double level : levels) {
    const std::string label = format_number(level, step);
    const TextExtent ext = Canvas::measure(label, s.tick_font);
    const double gap = 0.5 * ext.width + s.pad;
    for (const Polyline& line : contour_lines_to_boundary(field, level)) {
      Polyline px;
      for (const auto& p : line) px.push_back(f.p(p));
      double length = 0;
      for (std::size_t i = 1; i < px.size(); ++i) length += (px[i] - px[i - 1]).norm();
      // Label the line at half its length when it is long enough to carry the label and the
      // label box meets neither another label nor the plot frame; the line is cut around it.
      std::optional<Eigen::Vector2d> at;
      if (length > 4 * ext.width) {
        double walked = 0;
        for (std::size_t i = 1; i < px.size() && !at; ++i) {
          const double seg = (px[i] - px[i - 1]).norm();
          if (walked + seg >= 0.5 * length) {
            at = px[i - 1] + (px[i] - px[i - 1]) * ((0.5 * length - walked) / seg);
          }
          walked += seg;
        }
        const Box box{at->x() - gap, at->y() - 0.6 * ext.height, at->x() + gap,
                      at->y() + 0.6 * ext.height};
        bool free =
            box.x0 > f.plot.x0 && box.x1 < f.plot.x1 && box.y0 > f.plot.y0 && box.y1 < f.plot.y1;
        for (const Box& other : placed) {
          if (box.x0 < other.x1 && other.x0 < box.x1 && box.y0 < other.y1 && other.y0 < box.y1) {
            free = false;
          }
        }
        if (free) {
          placed.push_back(box);
        } else {
          at.reset();
        }
      }
      if (!at) {
        c.polyline(px, ls);
        continue;
      }
      Polyline piece;
      auto flush = [&] {
        if (piece.size() > 1) c.polyline(piece, ls);
        piece.clear();
      };
      auto inside = [&](const Eigen::Vector2d& q) {
        return std::abs(q.x() - at->x()) < gap && std::abs(q.y() - at->y()) < 0.6 * ext.height;
      };
      for (std::size_t i = 0; i < px.size(); ++i) {
        if (inside(px[i])) {
          flush();
        } else {
          piece.push_back(px[i]);
        }
      }
      flush();
      const Color halo{1, 1, 1, 0.75f};
      for (int dx = -1; dx <= 1; ++dx) {
        for (int dy = -1; dy <= 1; ++dy) {
          if (dx != 0 || dy != 0) {
            c.text(label, at->x() + dx, at->y() + dy, s.tick_font, halo, HAlign::center,
                   VAlign::middle);
          }
        }
      }
      c.text(label, at->x(), at->y(), s.tick_font, kBlack, HAlign::center, VAlign::middle);
    }
  }
}

void draw_reachable_outline(Canvas& c, const Frame& f, const FieldGrid& field, double width) {
  FieldGrid indicator{field.x_mm, field.y_mm, {}};
  for (double v : field.values) indicator.values.push_back(std::isfinite(v) ? 1.0 : 0.0);
  const LineStyle ls{width, kBlack, {}};
  for (const Polyline& line : contour_lines(indicator, 0.5)) {
    Polyline px;
    for (const auto& p : line) px.push_back(f.p(p));
    c.polyline(px, ls);
  }
}

}  // namespace

std::pair<double, double> resolve_range(const ColorScale& scale, const FieldGrid& field) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo, big = 0;
  for (double v : field.values) {
    if (!std::isfinite(v)) continue;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
    big = std::max(big, std::abs(v));
  }
  if (!std::isfinite(lo)) lo = hi = big = 0;
  if (scale.map == ColorMapKind::cool_warm) {
    lo = -big;
    hi = big;
  }
  if (scale.min) lo = *scale.min;
  if (scale.max) hi = *scale.max;
  if (!(hi > lo)) {
    // A constant field still needs a non-empty scale; widen symmetrically.
    const double d = lo == 0 ? 1.0 : std::abs(lo) * 0.01;
    lo -= d;
    hi += d;
  }
  return {lo, hi};
}

Eigen::Vector2d PanelLayout::to_pixel(Eigen::Vector2d d) const {
  const double u = log_x ? std::log10(d.x()) : d.x();
  const double v = log_y ? std::log10(d.y()) : d.y();
  return {plot.x0 + (u - x_min) / (x_max - x_min) * (plot.x1 - plot.x0),
          plot.y1 - (v - y_min) / (y_max - y_min) * (plot.y1 - plot.y0)};
}

namespace {

std::string with_unit(const std::string& quantity, const std::string& unit) {
  return unit.empty() ? quantity : quantity + " (" + unit + ")";
}

void store_frame(const Frame& f, PanelLayout& layout) {
  layout.plot = to_clip(f.plot);
  layout.x_min = f.x_min;
  layout.x_max = f.x_max;
  layout.y_min = f.y_min;
  layout.y_max = f.y_max;
  layout.log_x = f.log_x;
  layout.log_y = f.log_y;
}

void draw_panel(Canvas& c, const HeatMapPanel& panel, const Box& cell, const Style& s,
                PanelLayout& layout) {
  const FieldGrid& field = panel.field;
  field.validate(panel.title.empty() ? "heat map" : panel.title);
  const auto [lo, hi] = resolve_range(panel.scale, field);
  layout.color_lo = lo;
  layout.color_hi = hi;
  const ColorMap& map = color_map(panel.scale.map);
  const bool any_unreachable = std::any_of(field.values.begin(), field.values.end(),
                                           [](double v) { return !std::isfinite(v); });

  const double x0 = field.x_mm.front(), x1 = field.x_mm.back();
  const double y0 = field.y_mm.front(), y1 = field.y_mm.back();
  const Ticks yt = linear_ticks(y0, y1, 5);
  const Ticks ct_guess = linear_ticks(lo, hi, 6);

  const double bar_w = std::round(s.font * 0.9);
  const double label_h = Canvas::measure("x", s.font).height;
  const std::string bar_label = with_unit(panel.quantity, panel.unit);
  const double swatch_text_w =
      any_unreachable
          ? Canvas::measure(panel.missing_label, s.tick_font).width + s.tick_font + s.pad
          : 0;
  const double bar_column = std::max(
      s.axis + s.tick + s.pad + max_label_width(ct_guess.labels, s.tick_font) + s.pad + label_h,
      swatch_text_w - bar_w);
  const double right_extra = s.font + bar_w + bar_column;

  Margins m = axis_margins(yt, s, !panel.title.empty());
  const double tick_h = Canvas::measure("0", s.tick_font).height;
  if (!ct_guess.multiplier.empty()) m.top = std::max(m.top, tick_h + 2 * s.pad);
  const Box plot = place_plot(cell, m, right_extra, panel.equal_aspect, x1 - x0, y1 - y0);
  const Frame f{plot, x0, x1, y0, y1};
  const Ticks xt = fitted_ticks(x0, x1, plot.w(), s.tick_font, true);
  const double swatch_h = any_unreachable ? s.tick_font * 1.9 : 0;
  const Ticks ct = fitted_ticks(lo, hi, plot.h() - swatch_h, s.tick_font, false);
  store_frame(f, layout);

  c.set_clip(plot.clip());
  if (any_unreachable) c.rect(plot.x0, plot.y0, plot.x1, plot.y1, Color::from(kUnreachableGrey));
  const FieldGrid extended = extend_to_boundary(field);
  // Whole cells go to the GPU as a grid of normalised node values and are drawn a run of cells
  // along a row at a time (a quad per run instead of per cell); runs merge only where the columns
  // are evenly spaced, so that the cell coordinate is affine across the quad.
  ValueGrid values;
  values.nx = static_cast<int>(field.nx());
  values.ny = static_cast<int>(field.ny());
  for (double v : field.values) {
    values.t.push_back(std::isfinite(v) ? static_cast<float>((v - lo) / (hi - lo)) : 0.0f);
  }
  const int grid = c.value_grid(std::move(values));
  const double dx = (x1 - x0) / static_cast<double>(field.nx() - 1);
  bool even_columns = true;
  for (std::size_t ix = 0; ix + 1 < field.nx(); ++ix) {
    if (std::abs(field.x_mm[ix + 1] - field.x_mm[ix] - dx) > 1e-6 * dx) even_columns = false;
  }
  auto whole = [&](std::size_t ix, std::size_t iy) {
    return std::isfinite(field.at(ix, iy)) && std::isfinite(field.at(ix + 1, iy)) &&
           std::isfinite(field.at(ix, iy + 1)) && std::isfinite(field.at(ix + 1, iy + 1));
  };
  for (std::size_t iy = 0; iy + 1 < field.ny(); ++iy) {
    const double y_top = f.py(field.y_mm[iy + 1]), y_bottom = f.py(field.y_mm[iy]);
    for (std::size_t ix = 0; ix + 1 < field.nx();) {
      if (!whole(ix, iy)) {
        ++ix;
        continue;
      }
      std::size_t end = ix + 1;
      while (even_columns && end + 1 < field.nx() && whole(end, iy)) ++end;
      c.field_run(f.px(field.x_mm[ix]), y_top, f.px(field.x_mm[end]), y_bottom, grid,
                  static_cast<int>(ix), static_cast<int>(end), static_cast<int>(iy), map);
      ix = end;
    }
  }
  for (std::size_t iy = 0; iy + 1 < field.ny(); ++iy) {
    for (std::size_t ix = 0; ix + 1 < field.nx(); ++ix) {
      if (whole(ix, iy)) continue;
      const double x_left = f.px(field.x_mm[ix]), x_right = f.px(field.x_mm[ix + 1]);
      const double y_top = f.py(field.y_mm[iy + 1]), y_bottom = f.py(field.y_mm[iy]);
      // A cell on the reachability boundary: fill only its reachable part (cut at the edge
      // midpoints, matching the boundary line); unreachable corners borrow their reachable
      // neighbours' mean so colours and contours continue to the boundary.
      const double e[4] = {extended.at(ix, iy + 1), extended.at(ix + 1, iy + 1),
                           extended.at(ix, iy), extended.at(ix + 1, iy)};
      if (!finite4(e)) continue;
      for (const Polyline& part : reachable_part(field, ix, iy)) {
        std::vector<Eigen::Vector2d> px;
        for (const auto& p : part) px.push_back(f.p(p));
        c.field_cell(x_left, y_top, x_right, y_bottom, e, map, lo, hi, &px);
      }
    }
  }
  std::vector<double> levels = panel.contour_levels;
  double level_step = levels.size() > 1 ? std::abs(levels[1] - levels[0]) : 0;
  if (levels.empty() && panel.auto_contours > 0) {
    levels = nice_ticks(lo, hi, panel.auto_contours);
    level_step = nice_step(lo, hi, panel.auto_contours);
    levels.erase(
        std::remove_if(levels.begin(), levels.end(), [&](double v) { return v <= lo || v >= hi; }),
        levels.end());
  }
  if (level_step == 0) level_step = nice_step(lo, hi, 6);
  if (!levels.empty()) draw_contours(c, f, field, levels, level_step, s);
  if (panel.draw_boundary && any_unreachable) draw_reachable_outline(c, f, field, s.line * 0.8);
  draw_overlays(c, f, panel.overlays, s);
  c.set_clip(std::nullopt);

  draw_axes(c, f, xt, yt, panel.x_label, panel.y_label, s, false, layout);
  draw_title(c, panel.title, plot, s, yt, layout);

  // Colour bar: one field cell from hi (top) to lo (bottom) through the same GL colour lookup.
  const Box bar{plot.x1 + s.font, plot.y0, plot.x1 + s.font + bar_w, plot.y1 - swatch_h};
  const double bv[4] = {hi, hi, lo, lo};
  c.field_cell(bar.x0, bar.y0, bar.x1, bar.y1, bv, map, lo, hi);
  const double a = s.axis;
  c.hline(bar.x0 - a, bar.x1 + a, bar.y0 - 0.5 * a, a, kAxisGrey);
  c.hline(bar.x0 - a, bar.x1 + a, bar.y1 + 0.5 * a, a, kAxisGrey);
  c.vline(bar.x0 - 0.5 * a, bar.y0, bar.y1, a, kAxisGrey);
  c.vline(bar.x1 + 0.5 * a, bar.y0, bar.y1, a, kAxisGrey);
  layout.colorbar = bar.clip();
  double tick_w = 0;
  for (std::size_t i = 0; i < ct.major.size(); ++i) {
    const double y = bar.y1 - (ct.major[i] - lo) / (hi - lo) * bar.h();
    c.hline(bar.x1 + a, bar.x1 + a + s.tick, y, a, kAxisGrey);
    const ClipRect r = c.text(ct.labels[i], bar.x1 + a + s.tick + s.pad, y, s.tick_font, kBlack,
                              HAlign::left, VAlign::middle);
    tick_w = std::max(tick_w, static_cast<double>(r.x1 - r.x0));
  }
  if (!ct.multiplier.empty()) {
    c.text(ct.multiplier, bar.x0, bar.y0 - s.pad, s.tick_font, kBlack, HAlign::left,
           VAlign::bottom);
  }
  layout.colorbar_label =
      c.text(bar_label, bar.x1 + a + s.tick + 2 * s.pad + tick_w, 0.5 * (bar.y0 + bar.y1), s.font,
             kBlack, HAlign::center, VAlign::top, true);
  if (any_unreachable) {
    const double half = 0.45 * s.tick_font;
    const double cy = plot.y1 - half;
    c.rect(bar.x0, cy - half, bar.x0 + 2 * half, cy + half, Color::from(kUnreachableGrey));
    c.text(panel.missing_label, bar.x0 + 2 * half + s.pad, cy, s.tick_font, kBlack, HAlign::left,
           VAlign::middle);
  }
}

void draw_panel(Canvas& c, const CategoryMapPanel& panel, const Box& cell, const Style& s,
                PanelLayout& layout) {
  FieldGrid shape{panel.x_mm, panel.y_mm,
                  std::vector<double>(panel.codes.begin(), panel.codes.end())};
  shape.validate(panel.title.empty() ? "category map" : panel.title);
  const std::size_t nx = shape.nx(), ny = shape.ny();
  // Each node owns the cell reaching half-way to its neighbours.
  auto edges = [](const std::vector<double>& v) {
    std::vector<double> e(v.size() + 1);
    e.front() = v.front() - 0.5 * (v[1] - v[0]);
    e.back() = v.back() + 0.5 * (v[v.size() - 1] - v[v.size() - 2]);
    for (std::size_t i = 1; i < v.size(); ++i) e[i] = 0.5 * (v[i - 1] + v[i]);
    return e;
  };
  const std::vector<double> ex = edges(panel.x_mm), ey = edges(panel.y_mm);
  const Ticks yt = linear_ticks(ey.front(), ey.back(), 5);

  std::vector<LegendEntry> entries;
  for (const Category& cat : panel.categories) {
    entries.push_back({LegendEntry::swatch, cat.label, Color::from(cat.color)});
  }
  add_overlay_legend(entries, panel.overlays, s);
  // The legend goes right of the map or below it, whichever leaves the larger map.
  const double data_w = ex.back() - ex.front(), data_h = ey.back() - ey.front();
  const Margins m = axis_margins(yt, s, !panel.title.empty());
  const Box side = place_plot(cell, m, s.font + legend_size(entries, s).x(), true, data_w, data_h);
  const int columns = legend_columns(entries, s, 0.94 * cell.w());
  Margins m_below = m;
  m_below.bottom += legend_size(entries, s, columns).y() + s.pad;
  const Box below = place_plot(cell, m_below, 0, true, data_w, data_h);
  const bool legend_below = below.w() > side.w() * 1.05;
  const Box plot = legend_below ? below : side;
  const Frame f{plot, ex.front(), ex.back(), ey.front(), ey.back()};
  const Ticks xt = fitted_ticks(ex.front(), ex.back(), plot.w(), s.tick_font, true);
  store_frame(f, layout);

  c.set_clip(plot.clip());
  auto color_of = [&](int code) {
    for (const Category& cat : panel.categories) {
      if (cat.code == code) return Color::from(cat.color);
    }
    return Color::from(kUnreachableGrey);
  };
  // One rectangle per run of equal codes along a row: the same pixels as one per cell (the runs
  // share the cells' edges exactly and are opaque), with far fewer triangles to rasterise.
  for (std::size_t iy = 0; iy < ny; ++iy) {
    for (std::size_t ix = 0; ix < nx;) {
      const int code = panel.codes[iy * nx + ix];
      std::size_t end = ix + 1;
      while (end < nx && panel.codes[iy * nx + end] == code) ++end;
      c.rect(f.px(ex[ix]), f.py(ey[iy + 1]), f.px(ex[end]), f.py(ey[iy]), color_of(code));
      ix = end;
    }
  }
  draw_overlays(c, f, panel.overlays, s);
  c.set_clip(std::nullopt);
  draw_axes(c, f, xt, yt, "x (mm)", "y (mm)", s, false, layout);
  draw_title(c, panel.title, plot, s, yt, layout);
  if (legend_below) {
    const double w = legend_size(entries, s, columns).x();
    layout.legend =
        draw_legend(c, entries, {0.5 * (plot.x0 + plot.x1) - 0.5 * w, layout.x_label.y1 + s.pad}, s,
                    false, columns)
            .clip();
  } else {
    layout.legend = draw_legend(c, entries, {plot.x1 + s.font, plot.y0}, s, false).clip();
  }
}

void draw_panel(Canvas& c, const LineChartPanel& panel, const Box& cell, const Style& s,
                PanelLayout& layout) {
  double xl = std::numeric_limits<double>::infinity(), xh = -xl, yl = xl, yh = -xl;
  for (const LineSeries& ser : panel.series) {
    if (ser.x.size() != ser.y.size()) {
      throw std::invalid_argument("line series '" + ser.label + "': x and y differ in length");
    }
    for (std::size_t i = 0; i < ser.x.size(); ++i) {
      const double x = ser.x[i], y = ser.y[i];
      if (!std::isfinite(x) || !std::isfinite(y)) continue;
      if ((panel.x.log && x <= 0) || (panel.y.log && y <= 0)) continue;
      xl = std::min(xl, x);
      xh = std::max(xh, x);
      yl = std::min(yl, y);
      yh = std::max(yh, y);
    }
  }
  if (!std::isfinite(xl)) {
    xl = yl = 1;
    xh = yh = 10;
  }
  auto range = [](const Axis& axis, double lo, double hi, double& out_lo, double& out_hi,
                  Ticks& ticks) {
    if (axis.min) lo = *axis.min;
    if (axis.max) hi = *axis.max;
    if (axis.log) {
      if (lo <= 0 || hi <= 0)
        throw std::invalid_argument("log axis '" + axis.label + "' needs positive limits");
      // Whole decades when they leave room around the data, else a margin of 5 % of the span
      // so that no marker sits on the frame.
      const double l = std::log10(lo), h = std::log10(hi);
      const double margin = std::max(0.1, 0.05 * (h - l));
      out_lo = axis.min ? l : (l - std::floor(l) >= margin ? std::floor(l) : l - margin);
      out_hi = axis.max ? h : (std::ceil(h) - h >= margin ? std::ceil(h) : h + margin);
      if (out_hi <= out_lo) out_hi = out_lo + 1;
      ticks = log_ticks(out_lo, out_hi);
    } else {
      if (!(hi > lo)) {
        lo -= 0.5;
        hi += 0.5;
      }
      const double padding = (axis.min || axis.max) ? 0 : 0.05 * (hi - lo);
      out_lo = axis.min ? lo : lo - padding;
      out_hi = axis.max ? hi : hi + padding;
      ticks = linear_ticks(out_lo, out_hi, 5);
    }
  };
  Frame f{};
  Ticks xt, yt;
  range(panel.x, xl, xh, f.x_min, f.x_max, xt);
  range(panel.y, yl, yh, f.y_min, f.y_max, yt);
  f.log_x = panel.x.log;
  f.log_y = panel.y.log;
  const Margins m = axis_margins(yt, s, !panel.title.empty());
  f.plot = place_plot(
      cell, m, Canvas::measure(xt.labels.empty() ? "" : xt.labels.back(), s.tick_font).width * 0.5,
      false, 1, 1);
  store_frame(f, layout);

  draw_axes(c, f, xt, yt, panel.x.label, panel.y.label, s, true, layout);
  draw_title(c, panel.title, f.plot, s, yt, layout);

  std::vector<LegendEntry> entries;
  std::vector<Eigen::Vector2d> all_points;
  c.set_clip(f.plot.clip());
  for (std::size_t k = 0; k < panel.series.size(); ++k) {
    const LineSeries& ser = panel.series[k];
    const Color col = Color::from(ser.color.value_or(qualitative_color(static_cast<int>(k))));
    Polyline px;
    for (std::size_t i = 0; i < ser.x.size(); ++i) {
      if (!std::isfinite(ser.x[i]) || !std::isfinite(ser.y[i])) continue;
      if ((f.log_x && ser.x[i] <= 0) || (f.log_y && ser.y[i] <= 0)) continue;
      px.push_back({f.px(ser.x[i]), f.py(ser.y[i])});
    }
    LineStyle ls{s.line, col, {}};
    if (ser.dashed) ls.dash = {4 * s.line, 3 * s.line};
    if (ser.lines) c.polyline(px, ls);
    for (const auto& p : px) draw_marker(c, p, ser.marker, s.tick_font * 0.3, col);
    all_points.insert(all_points.end(), px.begin(), px.end());
    // Sample points along the segments so the legend avoids lines, not only markers.
    for (std::size_t i = 1; ser.lines && i < px.size(); ++i) {
      for (int j = 1; j < 8; ++j) all_points.push_back(px[i - 1] + (px[i] - px[i - 1]) * (j / 8.0));
    }
    if (!ser.label.empty()) {
      entries.push_back({LegendEntry::line, ser.label, col, ser.dashed, ser.marker, s.line});
    }
  }
  c.set_clip(std::nullopt);
  if (!entries.empty()) {
    const Eigen::Vector2d size = legend_size(entries, s);
    layout.legend =
        draw_legend(c, entries, best_corner(f.plot, size, all_points, s.pad), s, true).clip();
  }
}

void draw_panel(Canvas& c, const WaterfallPanel& panel, const Box& cell, const Style& s,
                PanelLayout& layout) {
  const std::size_t n = panel.values.size();
  if (n < 2 || panel.labels.size() != n)
    throw std::invalid_argument("waterfall '" + panel.title +
                                "': needs two values at least and a label for each");
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double v : panel.values)
    if (std::isfinite(v)) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  if (!std::isfinite(lo)) lo = hi = 0;
  if (!(hi > lo)) {
    const double pad = lo != 0 ? 0.01 * std::abs(lo) : 1;
    lo -= pad;
    hi += pad;
  }
  // Room under the lowest value for the total bars to show, and above for the change labels.
  const double span = hi - lo;
  Frame f{};
  f.y_min = panel.y.min.value_or(lo >= 0 ? std::max(0.0, lo - 0.35 * span) : lo - 0.35 * span);
  f.y_max = panel.y.max.value_or(hi + 0.2 * span);
  f.x_min = -0.5;
  f.x_max = static_cast<double>(n) + 0.5;
  const Ticks yt = linear_ticks(f.y_min, f.y_max, 5);
  std::vector<std::string> xl = panel.labels;
  xl.push_back(panel.end_label);
  Margins m = axis_margins(yt, s, !panel.title.empty());
  const double tick_h = Canvas::measure("0", s.tick_font).height;
  m.bottom = s.axis + s.tick + 2 * s.pad + max_label_width(xl, s.tick_font) - tick_h;
  f.plot = place_plot(cell, m, 0, false, 1, 1);
  store_frame(f, layout);
  Ticks xt;  // the bars are labelled below, rotated, not by ticks
  draw_axes(c, f, xt, yt, "", panel.y.label, s, true, layout);
  draw_title(c, panel.title, f.plot, s, yt, layout);

  const double half = 0.32;
  c.set_clip(f.plot.clip());
  const auto bar = [&](double x, double a, double b, Rgb rgb) {
    if (!std::isfinite(a) || !std::isfinite(b)) return;
    const double y0 = std::min(f.py(a), f.py(b)), y1 = std::max(f.py(a), f.py(b));
    c.rect(f.px(x - half), y0, f.px(x + half), std::max(y1, y0 + 1), Color::from(rgb));
  };
  bar(0, f.y_min, panel.values[0], panel.total);
  bar(static_cast<double>(n), f.y_min, panel.values[n - 1], panel.total);
  for (std::size_t i = 1; i < n; ++i) {
    const double a = panel.values[i - 1], b = panel.values[i];
    bar(static_cast<double>(i), a, b, b >= a ? panel.up : panel.down);
  }
  // Connectors: each bar's end level carried to the next bar.
  LineStyle thin{s.axis, kAxisGrey, {2 * s.axis, 2 * s.axis}};
  for (std::size_t i = 0; i < n; ++i) {
    const double v = panel.values[i];
    if (!std::isfinite(v)) continue;
    c.segment({f.px(i + half), f.py(v)}, {f.px(i + 1 - half), f.py(v)}, thin);
  }
  c.set_clip(std::nullopt);
  for (std::size_t i = 1; i < n; ++i) {
    const double a = panel.values[i - 1], b = panel.values[i];
    const double top = std::isfinite(b) ? std::max(a, b) : a;
    std::string t = "n/a";
    if (std::isfinite(a) && std::isfinite(b) && a != 0) {
      char buf[32];
      const double pct = 100 * (b - a) / std::abs(a);
      std::snprintf(buf, sizeof buf, std::abs(pct) < 9.95 ? "%+.1f%%" : "%+.0f%%", pct);
      t = buf;
      if (t[0] == '-') t = "\u2212" + t.substr(1);
    }
    if (std::isfinite(top))
      c.text(t, f.px(static_cast<double>(i)), f.py(top) - s.pad, s.tick_font, kBlack, HAlign::left,
             VAlign::middle, true);
  }
  for (std::size_t i = 0; i <= n; ++i)
    c.text(xl[i], f.px(static_cast<double>(i)), f.plot.y1 + s.axis + s.pad, s.tick_font, kBlack,
           HAlign::right, VAlign::middle, true);
}

void draw_mechanism(Canvas& c, const Frame& f, const MechanismDrawing& d, Color link_color,
                    double link_width, const Style& s, bool joints) {
  const LineStyle ls{link_width, link_color, {}};
  for (const auto& [a, b] : d.links) {
    c.segment(f.p(a), f.p(b), ls);
    c.circle(f.p(a), 0.5 * link_width, link_color);
    c.circle(f.p(b), 0.5 * link_width, link_color);
  }
  if (!joints) return;
  const double r = std::max(3.0, 0.32 * s.font);
  for (const auto& g : d.ground) {
    const Eigen::Vector2d p = f.p(g);
    c.triangle(p, p + Eigen::Vector2d(-1.6 * r, 2.4 * r), p + Eigen::Vector2d(1.6 * r, 2.4 * r),
               kAxisGrey);
    c.hline(p.x() - 2.4 * r, p.x() + 2.4 * r, p.y() + 2.4 * r + s.axis, 2 * s.axis, kAxisGrey);
  }
  for (const auto& j : d.joints) {
    c.circle(f.p(j), r, kBlack);
    c.circle(f.p(j), r - std::max(1.5, s.axis * 1.5), kWhite);
  }
}

void draw_panel(Canvas& c, const MechanismPanel& panel, const Box& cell, const Style& s,
                PanelLayout& layout) {
  double xl = std::numeric_limits<double>::infinity(), xh = -xl, yl = xl, yh = -xl;
  auto grow = [&](const Eigen::Vector2d& p) {
    xl = std::min(xl, p.x());
    xh = std::max(xh, p.x());
    yl = std::min(yl, p.y());
    yh = std::max(yh, p.y());
  };
  auto grow_drawing = [&](const MechanismDrawing& d) {
    for (const auto& [a, b] : d.links) {
      grow(a);
      grow(b);
    }
    for (const auto& j : d.joints) grow(j);
    for (const auto& g : d.ground) grow(g);
  };
  grow_drawing(panel.pose);
  if (panel.deformed_pose) grow_drawing(*panel.deformed_pose);
  for (const auto& line : panel.mesh_mm) std::for_each(line.begin(), line.end(), grow);
  for (const auto& line : panel.deformed_mm) std::for_each(line.begin(), line.end(), grow);
  if (!std::isfinite(xl))
    throw std::invalid_argument("mechanism panel '" + panel.title + "' is empty");
  const double span = std::max({xh - xl, yh - yl, 1e-9});
  // Room for ground symbols below the lowest joint and a margin around the drawing.
  xl -= 0.08 * span;
  xh += 0.08 * span;
  yl -= 0.14 * span;
  yh += 0.08 * span;
  if (panel.view_min_mm && panel.view_max_mm) {
    xl = panel.view_min_mm->x();
    yl = panel.view_min_mm->y();
    xh = panel.view_max_mm->x();
    yh = panel.view_max_mm->y();
    if (!(xh > xl && yh > yl)) throw std::invalid_argument("mechanism panel: empty view box");
  }
  const Ticks yt = linear_ticks(yl, yh, 5);

  std::vector<LegendEntry> entries;
  const Color pose_color{0.55f, 0.55f, 0.55f, 1};
  const Color def_color = Color::from(panel.deformed_color);
  entries.push_back(
      {LegendEntry::line, panel.pose_label, pose_color, false, Marker::none, s.line * 2});
  if (panel.deformed_pose || !panel.deformed_mm.empty()) {
    entries.push_back({LegendEntry::line, panel.deformed_label, def_color, false, Marker::none,
                       panel.deformed_mm.empty() ? s.line * 2 : s.line});
  }
  const int columns = legend_columns(entries, s, 0.94 * cell.w());
  const Eigen::Vector2d lsize = legend_size(entries, s, columns);
  Margins m = axis_margins(yt, s, !panel.title.empty());
  m.bottom += lsize.y() + s.pad;
  const Box plot = place_plot(cell, m, 0, true, xh - xl, yh - yl);
  const Frame f{plot, xl, xh, yl, yh};
  const Ticks xt = fitted_ticks(xl, xh, plot.w(), s.tick_font, true);
  store_frame(f, layout);

  c.set_clip(plot.clip());
  const LineStyle mesh_style{1.0, Color{0.55f, 0.55f, 0.55f, 0.6f}, {}};
  for (const auto& line : panel.mesh_mm) {
    Polyline px;
    for (const auto& p : line) px.push_back(f.p(p));
    c.polyline(px, mesh_style);
  }
  const double link_w = std::max(3.0, s.line * 2.2);
  draw_mechanism(c, f, panel.pose, pose_color, link_w, s,
                 panel.deformed_mm.empty() && !panel.deformed_pose);
  const LineStyle def_style{std::max(1.0, s.line * 0.7), def_color, {}};
  for (const auto& line : panel.deformed_mm) {
    Polyline px;
    for (const auto& p : line) px.push_back(f.p(p));
    c.polyline(px, def_style);
  }
  if (panel.deformed_pose) {
    Color translucent = def_color;
    translucent.a = 0.9f;
    draw_mechanism(c, f, *panel.deformed_pose, translucent, link_w, s, false);
  }
  if (panel.deformed_pose || !panel.deformed_mm.empty()) {
    draw_mechanism(c, f, MechanismDrawing{{}, panel.pose.joints, panel.pose.ground}, pose_color,
                   link_w, s, true);
  }
  c.set_clip(std::nullopt);
  draw_axes(c, f, xt, yt, "x (mm)", "y (mm)", s, false, layout);
  draw_title(c, panel.title, plot, s, yt, layout);
  const double legend_top = static_cast<double>(layout.x_label.y1) + s.pad;
  layout.legend = draw_legend(c, entries, {0.5 * (plot.x0 + plot.x1) - 0.5 * lsize.x(), legend_top},
                              s, false, columns)
                      .clip();
}

}  // namespace

DrawnFigure draw_figure(const Figure& fig) {
  if (fig.width < 50 || fig.height < 50) {
    throw std::invalid_argument("figure size " + std::to_string(fig.width) + "x" +
                                std::to_string(fig.height) + " px is too small");
  }
  if (fig.panels.empty()) throw std::invalid_argument("figure has no panels");
  const int cols = std::max(1, fig.columns);
  const int rows = static_cast<int>((fig.panels.size() + cols - 1) / cols);
  const Style s = make_style(fig, static_cast<double>(fig.width) / cols,
                             static_cast<double>(fig.height) / rows);
  Canvas canvas(fig.width, fig.height);
  DrawnFigure out;
  double top = 0;
  if (!fig.title.empty()) {
    const double h = Canvas::measure(fig.title, s.figure_font, FontStyle::bold).height;
    out.layout.title = canvas.text(fig.title, 0.5 * fig.width, s.pad * 2, s.figure_font, kBlack,
                                   HAlign::center, VAlign::top, false, FontStyle::bold);
    top = 2 * s.pad + h + s.pad;
  }
  const double cw = static_cast<double>(fig.width) / cols;
  const double ch = (fig.height - top) / rows;
  for (std::size_t i = 0; i < fig.panels.size(); ++i) {
    const int r = static_cast<int>(i) / cols, col = static_cast<int>(i) % cols;
    const Box cell{col * cw, top + r * ch, (col + 1) * cw, top + (r + 1) * ch};
    PanelLayout layout;
    layout.cell = cell.clip();
    std::visit([&](const auto& panel) { draw_panel(canvas, panel, cell, s, layout); },
               fig.panels[i]);
    out.layout.panels.push_back(layout);
  }
  out.scene = std::move(canvas.scene());
  return out;
}

Image render_figure(const Figure& figure, RenderTarget& target) {
  return render_scene(draw_figure(figure).scene, target);
}

Image render_figure(const Figure& figure) {
  return render_scene(draw_figure(figure).scene, thread_render_target());
}

Renderer default_renderer() {
  const char* name = std::getenv("STIFFMAP_RENDERER");
  return name != nullptr && std::string_view(name) == "gl" ? Renderer::gl : Renderer::cpu;
}

Image render_figure(const Figure& figure, Renderer renderer) {
  if (renderer == Renderer::gl) return render_figure(figure);
  return raster_scene(draw_figure(figure).scene);
}

void save_figure(const Figure& figure, const std::filesystem::path& path, Renderer renderer) {
  // One pixel buffer per thread, reused from figure to figure (its pages stay mapped).
  thread_local Image image;
  const DrawnFigure drawn = draw_figure(figure);
  if (renderer == Renderer::gl) {
    render_scene(drawn.scene, thread_render_target(), image);
  } else {
    raster_scene(drawn.scene, image);
  }
  write_png(image, path);
}

}  // namespace stiffmap::output
