#pragma once

// Synthetic inputs shaped like the real ones (a workspace in mm with an unreachable border).
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>

#include "output/figure.hpp"

namespace synthetic {

namespace so = stiffmap::output;

inline bool reachable(double x, double y) {
  const double u = x / 70.0, v = (y - 135.0) / 62.0;
  return u * u + v * v <= 1.0 && !(y < 95 && std::abs(x) > 25);
}

inline so::FieldGrid grid(std::size_t nx, std::size_t ny) {
  so::FieldGrid g;
  for (std::size_t i = 0; i < nx; ++i) g.x_mm.push_back(-80.0 + 160.0 * i / (nx - 1));
  for (std::size_t j = 0; j < ny; ++j) g.y_mm.push_back(70.0 + 130.0 * j / (ny - 1));
  return g;
}

inline so::FieldGrid workspace_field(std::size_t nx, std::size_t ny, double scale, bool y_dir) {
  so::FieldGrid g = grid(nx, ny);
  for (double y : g.y_mm) {
    for (double x : g.x_mm) {
      const double r2 = (x * x) / 3600.0 + (y - 140.0) * (y - 140.0) / 3600.0;
      const double v = scale * (2.0 + 6.0 * r2 + (y_dir ? 1.5 * x / 60.0 : 0.0));
      g.values.push_back(reachable(x, y) ? v : std::numeric_limits<double>::quiet_NaN());
    }
  }
  return g;
}

inline so::FieldGrid signed_field(std::size_t nx, std::size_t ny) {
  so::FieldGrid g = grid(nx, ny);
  for (double y : g.y_mm) {
    for (double x : g.x_mm) {
      const double v = 6.0 * std::sin(x / 30.0) * std::cos((y - 130.0) / 40.0) - 1.0;
      g.values.push_back(reachable(x, y) ? v : std::numeric_limits<double>::quiet_NaN());
    }
  }
  return g;
}

inline so::Polyline rectangle(double x0, double y0, double x1, double y1) {
  return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
}

inline so::CategoryMapPanel category_panel() {
  so::CategoryMapPanel p;
  p.title = "Reachable workspace";
  const so::FieldGrid g = grid(81, 66);
  p.x_mm = g.x_mm;
  p.y_mm = g.y_mm;
  for (double y : g.y_mm) {
    for (double x : g.x_mm) {
      const double u = x / 70.0, v = (y - 135.0) / 62.0;
      int code = 0;
      if (u * u + v * v > 1.0) {
        code = 1;
      } else if (y < 95 && std::abs(x) > 25) {
        code = 2;
      } else if (std::abs(x) > 55) {
        code = 3;
      }
      p.codes.push_back(code);
    }
  }
  p.categories = {{0, "reachable", so::qualitative_color(2)},
                  {1, "out of reach", so::qualitative_color(5)},
                  {2, "link collision", so::qualitative_color(1)},
                  {3, "singular (cond > 10^{3})", so::qualitative_color(3)}};
  p.overlays.push_back({rectangle(-40, 100, 40, 170), true, {0, 0, 0}, 0, true, "mapped region"});
  return p;
}

inline so::LineChartPanel convergence_panel() {
  so::LineChartPanel p;
  p.title = "Mesh convergence";
  p.x = {"element size h (mm)", true, {}, {}};
  p.y = {"relative error in f_{1}", true, {}, {}};
  so::LineSeries linear{"linear triangles", {}, {}, {}, so::Marker::circle, false};
  so::LineSeries quad{"quadratic triangles", {}, {}, {}, so::Marker::square, false};
  so::LineSeries ref{"O(h^{2})", {}, {}, so::Rgb{120, 120, 120}, so::Marker::none, true};
  for (double h : {8.0, 4.0, 2.0, 1.0, 0.5}) {
    linear.x.push_back(h);
    linear.y.push_back(0.02 * h);
    quad.x.push_back(h);
    quad.y.push_back(0.004 * h * h);
    ref.x.push_back(h);
    ref.y.push_back(0.0015 * h * h);
  }
  p.series = {linear, quad, ref};
  return p;
}

inline so::LineChartPanel cost_panel() {
  so::LineChartPanel p;
  p.title = "Cost against accuracy";
  p.x = {"wall-clock time per pose (s)", true, {}, {}};
  p.y = {"relative error in f_{1}", true, {}, {}};
  so::LineSeries fe{"FE (mesh sizes 8 to 0.5 mm)",
                    {0.02, 0.08, 0.4, 2.1, 11.0},
                    {0.16, 0.08, 0.04, 0.02, 0.01},
                    {},
                    so::Marker::circle,
                    false};
  so::LineSeries lumped{"lumped model", {0.0004}, {0.035}, {}, so::Marker::diamond, false};
  p.series = {fe, lumped};
  return p;
}

inline so::MechanismDrawing pose(double dx, double dy, double rot) {
  const Eigen::Vector2d a(-60, 0), b(60, 0);
  const Eigen::Vector2d c = Eigen::Vector2d(0, 140) + Eigen::Vector2d(dx, dy);
  const Eigen::Vector2d pl(-20 * std::cos(rot), -20 * std::sin(rot));
  const Eigen::Vector2d ka(-55, 75), kb(55, 75);
  so::MechanismDrawing d;
  d.links = {{a, ka + Eigen::Vector2d(dx, dy) * 0.5},
             {ka + Eigen::Vector2d(dx, dy) * 0.5, c + pl},
             {b, kb + Eigen::Vector2d(dx, dy) * 0.5},
             {kb + Eigen::Vector2d(dx, dy) * 0.5, c - pl},
             {c + pl, c - pl},
             {Eigen::Vector2d(0, 0), c}};
  d.joints = {a,      b,     ka + Eigen::Vector2d(dx, dy) * 0.5, kb + Eigen::Vector2d(dx, dy) * 0.5,
              c + pl, c - pl};
  d.ground = {a, b, Eigen::Vector2d(0, 0)};
  return d;
}

// An FE-like mesh of the platform bar (a strip of quads' edges) and its deformed copy.
inline std::pair<so::MechanismPanel, so::MechanismPanel> mode_panels(int mode) {
  const double f_fe[2] = {182.4, 431.0}, f_l[2] = {176.9, 455.2};
  so::MechanismPanel fe;
  fe.title = "FE mode " + std::to_string(mode + 1) + ": " +
             std::to_string(f_fe[mode]).substr(0, 5) + " Hz";
  fe.pose = pose(0, 0, 0);
  auto strip = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b, double w, int n, double amp,
                   double phase, std::vector<so::Polyline>& out) {
    const Eigen::Vector2d d = (b - a) / n;
    const Eigen::Vector2d nrm = Eigen::Vector2d(-d.y(), d.x()).normalized() * (0.5 * w);
    auto disp = [&](double s) {
      return Eigen::Vector2d(amp * std::sin(std::numbers::pi * (mode + 1) * s + phase), 0);
    };
    so::Polyline left, right;
    for (int i = 0; i <= n; ++i) {
      const double s = static_cast<double>(i) / n;
      const Eigen::Vector2d p = a + d * i + disp(s);
      left.push_back(p + nrm);
      right.push_back(p - nrm);
      out.push_back({p + nrm, p - nrm});
    }
    out.push_back(left);
    out.push_back(right);
  };
  for (const auto& [a, b] : fe.pose.links) {
    strip(a, b, 6, 12, 0, 0, fe.mesh_mm);
    strip(a, b, 6, 12, 9.0, 0.3, fe.deformed_mm);
  }
  fe.deformed_label = "FE mode shape (×40)";
  so::MechanismPanel lumped;
  lumped.title = "Lumped mode " + std::to_string(mode + 1) + ": " +
                 std::to_string(f_l[mode]).substr(0, 5) + " Hz";
  lumped.pose = pose(0, 0, 0);
  lumped.deformed_pose = mode == 0 ? pose(9, 0, 0.02) : pose(0, 6, 0.15);
  lumped.deformed_label = "lumped mode shape (×40)";
  for (so::MechanismPanel* p : {&fe, &lumped}) {
    p->view_min_mm = Eigen::Vector2d(-85, -20);
    p->view_max_mm = Eigen::Vector2d(85, 160);
  }
  return {fe, lumped};
}

}  // namespace synthetic
