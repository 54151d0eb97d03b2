#include "output/field.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <stdexcept>

namespace stiffmap::output {

void FieldGrid::validate(const std::string& what) const {
  if (x_mm.size() < 2 || y_mm.size() < 2) {
    throw std::invalid_argument(what + ": needs at least 2 grid nodes along x and y");
  }
  if (values.size() != x_mm.size() * y_mm.size()) {
    throw std::invalid_argument(what + ": " + std::to_string(values.size()) + " values for a " +
                                std::to_string(x_mm.size()) + " x " + std::to_string(y_mm.size()) +
                                " grid");
  }
  for (std::size_t i = 1; i < x_mm.size(); ++i) {
    if (!(x_mm[i] > x_mm[i - 1])) throw std::invalid_argument(what + ": x_mm must increase");
  }
  for (std::size_t i = 1; i < y_mm.size(); ++i) {
    if (!(y_mm[i] > y_mm[i - 1])) throw std::invalid_argument(what + ": y_mm must increase");
  }
}

std::vector<Polyline> contour_lines(const FieldGrid& f, double level) {
  const std::size_t nx = f.nx(), ny = f.ny();
  // Edge ids: 2*(iy*nx+ix) is the edge from node (ix,iy) to (ix+1,iy); +1 the one to (ix,iy+1).
  struct Segment {
    long a, b;
    Eigen::Vector2d pa, pb;
  };
  std::vector<Segment> segments;
  auto node = [&](std::size_t ix, std::size_t iy) {
    return Eigen::Vector2d(f.x_mm[ix], f.y_mm[iy]);
  };
  auto cross = [&](std::size_t ix0, std::size_t iy0, std::size_t ix1, std::size_t iy1) {
    const double va = f.at(ix0, iy0), vb = f.at(ix1, iy1);
    const double t = (level - va) / (vb - va);
    return Eigen::Vector2d(node(ix0, iy0) + t * (node(ix1, iy1) - node(ix0, iy0)));
  };
  for (std::size_t iy = 0; iy + 1 < ny; ++iy) {
    for (std::size_t ix = 0; ix + 1 < nx; ++ix) {
      const double v00 = f.at(ix, iy), v10 = f.at(ix + 1, iy), v01 = f.at(ix, iy + 1),
                   v11 = f.at(ix + 1, iy + 1);
      if (!std::isfinite(v00) || !std::isfinite(v10) || !std::isfinite(v01) ||
          !std::isfinite(v11)) {
        continue;
      }
      const bool h00 = v00 > level, h10 = v10 > level, h01 = v01 > level, h11 = v11 > level;
      const long base = static_cast<long>(iy * nx + ix);
      // Edges: 0 bottom (00-10), 1 right (10-11), 2 top (01-11), 3 left (00-01).
      const long id[4] = {2 * base, 2 * (base + 1) + 1, 2 * (base + static_cast<long>(nx)),
                          2 * base + 1};
      const bool crosses[4] = {h00 != h10, h10 != h11, h01 != h11, h00 != h01};
      auto point = [&](int e) {
        switch (e) {
          case 0:
            return cross(ix, iy, ix + 1, iy);
          case 1:
            return cross(ix + 1, iy, ix + 1, iy + 1);
          case 2:
            return cross(ix, iy + 1, ix + 1, iy + 1);
          default:
            return cross(ix, iy, ix, iy + 1);
        }
      };
      auto add = [&](int e1, int e2) {
        segments.push_back({id[e1], id[e2], point(e1), point(e2)});
      };
      const int count = crosses[0] + crosses[1] + crosses[2] + crosses[3];
      if (count == 2) {
        int e[2] = {0, 0}, k = 0;
        for (int i = 0; i < 4; ++i) {
          if (crosses[i]) e[k++] = i;
        }
        add(e[0], e[1]);
      } else if (count == 4) {
        const bool centre_high = 0.25 * (v00 + v10 + v01 + v11) > level;
        // Join the two corners that share the centre's side; cut off the other two.
        if (h00 == centre_high) {
          add(0, 1);  // around corner 10
          add(2, 3);  // around corner 01
        } else {
          add(0, 3);  // around corner 00
          add(1, 2);  // around corner 11
        }
      }
    }
  }

  std::multimap<long, std::size_t> by_edge;
  for (std::size_t i = 0; i < segments.size(); ++i) {
    by_edge.emplace(segments[i].a, i);
    by_edge.emplace(segments[i].b, i);
  }
  std::vector<bool> used(segments.size(), false);
  auto other = [&](long edge, std::size_t self) -> long {
    auto [lo, hi] = by_edge.equal_range(edge);
    for (auto it = lo; it != hi; ++it) {
      if (it->second != self && !used[it->second]) return static_cast<long>(it->second);
    }
    return -1;
  };
  auto walk = [&](std::size_t start, long start_edge) {
    Polyline line;
    std::size_t s = start;
    long edge = start_edge;
    line.push_back(segments[s].a == edge ? segments[s].pa : segments[s].pb);
    while (true) {
      used[s] = true;
      const bool forward = segments[s].a == edge;
      line.push_back(forward ? segments[s].pb : segments[s].pa);
      edge = forward ? segments[s].b : segments[s].a;
      const long next = other(edge, s);
      if (next < 0) break;
      s = static_cast<std::size_t>(next);
    }
    return line;
  };
  std::vector<Polyline> lines;
  // Open chains start at an edge touched once (the grid border or the unreachable region).
  for (std::size_t i = 0; i < segments.size(); ++i) {
    if (used[i]) continue;
    for (long edge : {segments[i].a, segments[i].b}) {
      if (by_edge.count(edge) == 1 && !used[i]) lines.push_back(walk(i, edge));
    }
  }
  for (std::size_t i = 0; i < segments.size(); ++i) {
    if (!used[i]) lines.push_back(walk(i, segments[i].a));
  }
  return lines;
}

double nice_step(double lo, double hi, int target) {
  const double span = hi - lo;
  if (!(span > 0) || !std::isfinite(span)) return 1.0;
  const double raw = span / std::max(1, target);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  return (f < 1.5 ? 1.0 : f < 3.0 ? 2.0 : f < 7.0 ? 5.0 : 10.0) * mag;
}

std::vector<double> nice_ticks(double lo, double hi, int target) {
  std::vector<double> ticks;
  if (!(hi > lo)) {
    if (std::isfinite(lo)) ticks.push_back(lo);
    return ticks;
  }
  const double step = nice_step(lo, hi, target);
  const double eps = 1e-9 * step;
  for (double k = std::ceil((lo - eps) / step); k * step <= hi + eps; k += 1.0) {
    const double v = k * step;
    ticks.push_back(std::abs(v) < eps ? 0.0 : v);
  }
  return ticks;
}

std::string format_number(double value, double step) {
  int decimals = 0;
  if (step > 0 && std::isfinite(step)) {
    decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  }
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", std::min(decimals, 12), std::abs(value));
  std::string digits = buf;
  const bool zero = digits.find_first_not_of("0.") == std::string::npos;
  return (value < 0 && !zero) ? "\u2212" + digits : digits;
}

}  // namespace stiffmap::output
