#include "output/field.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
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
  if (!std::isfinite(hi - lo)) return ticks;  // no finite scale to put ticks on
  const double step = nice_step(lo, hi, target);
  const double eps = 1e-9 * step;
  // A step that does not resolve lo..hi (1e308 + step == 1e308) would never end the loop.
  const int most = 10 * std::max(1, target) + 10;
  for (double k = std::ceil((lo - eps) / step); k * step <= hi + eps; k += 1.0) {
    if (static_cast<int>(ticks.size()) >= most) break;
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

namespace stiffmap::output {

FieldGrid extend_to_boundary(const FieldGrid& f) {
  FieldGrid out = f;
  const long nx = static_cast<long>(f.nx()), ny = static_cast<long>(f.ny());
  for (long iy = 0; iy < ny; ++iy) {
    for (long ix = 0; ix < nx; ++ix) {
      if (std::isfinite(f.at(ix, iy))) continue;
      auto value = [&](long x, long y) {
        return x < 0 || y < 0 || x >= nx || y >= ny ? std::numeric_limits<double>::quiet_NaN()
                                                    : f.at(x, y);
      };
      // Linear extrapolations where two finite nodes line up; the nearest values only if none do.
      double linear = 0, nearest = 0;
      int n_linear = 0, n_nearest = 0;
      for (long dy = -1; dy <= 1; ++dy) {
        for (long dx = -1; dx <= 1; ++dx) {
          const double v1 = value(ix + dx, iy + dy), v2 = value(ix + 2 * dx, iy + 2 * dy);
          if ((dx == 0 && dy == 0) || !std::isfinite(v1)) continue;
          nearest += v1;
          ++n_nearest;
          if (std::isfinite(v2)) {
            linear += 2 * v1 - v2;
            ++n_linear;
          }
        }
      }
      if (n_linear > 0) {
        out.values[iy * nx + ix] = linear / n_linear;
      } else if (n_nearest > 0) {
        out.values[iy * nx + ix] = nearest / n_nearest;
      }
    }
  }
  return out;
}

std::vector<Polyline> reachable_part(const FieldGrid& f, std::size_t ix, std::size_t iy) {
  const Eigen::Vector2d corner[4] = {{f.x_mm[ix], f.y_mm[iy]},
                                     {f.x_mm[ix + 1], f.y_mm[iy]},
                                     {f.x_mm[ix + 1], f.y_mm[iy + 1]},
                                     {f.x_mm[ix], f.y_mm[iy + 1]}};
  const bool in[4] = {std::isfinite(f.at(ix, iy)), std::isfinite(f.at(ix + 1, iy)),
                      std::isfinite(f.at(ix + 1, iy + 1)), std::isfinite(f.at(ix, iy + 1))};
  const int count = in[0] + in[1] + in[2] + in[3];
  if (count == 0) return {};
  if (count == 4) return {{corner[0], corner[1], corner[2], corner[3]}};
  auto mid = [&](int a, int b) { return Eigen::Vector2d(0.5 * (corner[a] + corner[b])); };
  if (count == 2 && in[0] == in[2]) {
    std::vector<Polyline> parts;
    for (int k = 0; k < 4; ++k) {
      if (in[k]) parts.push_back({corner[k], mid(k, (k + 1) % 4), mid(k, (k + 3) % 4)});
    }
    return parts;
  }
  Polyline poly;
  for (int k = 0; k < 4; ++k) {
    if (in[k]) poly.push_back(corner[k]);
    if (in[k] != in[(k + 1) % 4]) poly.push_back(mid(k, (k + 1) % 4));
  }
  return {poly};
}

namespace {

// Cyrus–Beck: the parameter interval of a + t (b - a), t in [0, 1], inside a convex CCW polygon.
bool clip_to_convex(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Polyline& poly,
                    double& t_lo, double& t_hi) {
  t_lo = 0;
  t_hi = 1;
  const Eigen::Vector2d d = b - a;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Eigen::Vector2d p = poly[i], e = poly[(i + 1) % poly.size()] - p;
    const double num = e.x() * (a - p).y() - e.y() * (a - p).x();
    const double den = e.x() * d.y() - e.y() * d.x();
    if (std::abs(den) < 1e-300) {
      if (num < 0) return false;
      continue;
    }
    const double t = -num / den;
    if (den > 0) {
      t_lo = std::max(t_lo, t);
    } else {
      t_hi = std::min(t_hi, t);
    }
  }
  return t_hi - t_lo > 1e-12;
}

}  // namespace

std::vector<Polyline> contour_lines_to_boundary(const FieldGrid& field, double level) {
  const FieldGrid extended = extend_to_boundary(field);
  std::vector<Polyline> out;
  constexpr double kEps = 1e-9;
  for (const Polyline& line : contour_lines(extended, level)) {
    Polyline piece;
    auto flush = [&] {
      if (piece.size() > 1) out.push_back(piece);
      piece.clear();
    };
    for (std::size_t i = 0; i + 1 < line.size(); ++i) {
      const Eigen::Vector2d a = line[i], b = line[i + 1];
      const Eigen::Vector2d m = 0.5 * (a + b);
      const auto cx = std::upper_bound(field.x_mm.begin(), field.x_mm.end(), m.x());
      const auto cy = std::upper_bound(field.y_mm.begin(), field.y_mm.end(), m.y());
      const std::size_t ix =
          std::clamp<std::size_t>(cx - field.x_mm.begin(), 1, field.nx() - 1) - 1;
      const std::size_t iy =
          std::clamp<std::size_t>(cy - field.y_mm.begin(), 1, field.ny() - 1) - 1;
      bool kept = false;
      for (const Polyline& part : reachable_part(field, ix, iy)) {
        double lo, hi;
        if (!clip_to_convex(a, b, part, lo, hi)) continue;
        kept = true;
        const Eigen::Vector2d p = a + lo * (b - a), q = a + hi * (b - a);
        if (lo > kEps || piece.empty()) {
          flush();
          piece.push_back(p);
        }
        piece.push_back(q);
        if (hi < 1 - kEps) flush();
        break;
      }
      if (!kept) flush();
    }
    flush();
  }
  return out;
}

}  // namespace stiffmap::output
