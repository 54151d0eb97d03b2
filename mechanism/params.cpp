#include "mechanism/params.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace stiffmap::mechanism {

Params table1() {
  constexpr double mm = 1e-3, mm2 = 1e-6, mm4 = 1e-12;
  Params p;
  p.L0 = 180 * mm;
  const Link lower{350 * mm, 0.321, 220.0 * mm2, 1.47e4 * mm4};
  const Link distal{422 * mm, 0.213, 160.6 * mm2, 2.05e3 * mm4};
  p.link[1] = lower;
  p.link[3] = lower;
  p.link[2] = distal;
  p.link[4] = distal;
  p.link[5] = {160 * mm, 0.650, 220.0 * mm2, 1.47e4 * mm4};
  p.link[6] = {100 * mm, 0.143, 220.0 * mm2, 1.47e4 * mm4};
  p.link[7] = {385 * mm, 0.134, 160.6 * mm2, 2.05e3 * mm4};
  p.link[8] = p.link[7];
  p.cursor = {0.0, 0.0, p.link[6].area, p.link[6].inertia};
  p.E = 69e9;
  p.poisson = 0.33;
  p.shear_coefficient = 5.0 / 6.0;
  p.yP = 0;
  p.cursor_min = 20 * mm;
  p.cursor_max = 400 * mm;
  p.singular_sin_min = 0.01;
  p.load_fy = 1.0;
  return p;
}

void validate(const Params& p) {
  auto positive = [](double v, const std::string& what) {
    if (!(v > 0) || !std::isfinite(v))
      throw std::invalid_argument(what + " = " + std::to_string(v) +
                                  " must be positive and finite");
  };
  positive(p.L0, "L0");
  for (int i = 1; i <= 8; ++i) {
    const std::string n = "link " + std::to_string(i);
    positive(p.link[i].length, n + " length");
    positive(p.link[i].mass, n + " mass");
    positive(p.link[i].area, n + " area");
    positive(p.link[i].inertia, n + " second moment");
  }
  positive(p.cursor.area, "cursor area");
  positive(p.cursor.inertia, "cursor second moment");
  positive(p.E, "E");
  positive(p.shear_coefficient, "shear coefficient");
  positive(p.cursor_min, "cursor_min");
  positive(p.cursor_max, "cursor_max");
  if (!(p.poisson > -1 && p.poisson < 0.5))
    throw std::invalid_argument("Poisson ratio = " + std::to_string(p.poisson) +
                                " must lie in (-1, 0.5)");
  if (!(p.cursor_min < p.cursor_max))
    throw std::invalid_argument("cursor_min must be smaller than cursor_max");
  if (!(p.singular_sin_min >= 0 && p.singular_sin_min < 1))
    throw std::invalid_argument("singular_sin_min = " + std::to_string(p.singular_sin_min) +
                                " must lie in [0, 1)");
  if (!std::isfinite(p.yP) || !std::isfinite(p.load_fx) || !std::isfinite(p.load_fy) ||
      !std::isfinite(p.load_mz))
    throw std::invalid_argument("yP and the load at B must be finite");
  if (!(p.actuator_stiffness > 0))
    throw std::invalid_argument("actuator stiffness must be positive (inf = locked)");
}

}  // namespace stiffmap::mechanism
