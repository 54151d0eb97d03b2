#include "mechanism/params.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "mechanism/table1.hpp"

namespace stiffmap::mechanism {

Params table1() {
  namespace t = table1_data;
  constexpr double mm = 1e-3, mm2 = 1e-6, mm4 = 1e-12;
  Params p;
  p.L0 = t::L0_mm * mm;
  for (int i = 1; i <= 8; ++i) {
    const auto& l = t::links[i];
    p.link[i] = {l.length_mm * mm, l.mass_kg, l.area_mm2 * mm2, l.I_mm4 * mm4};
  }
  p.cursor = {0.0, 0.0, t::cursor_area_mm2 * mm2, t::cursor_I_mm4 * mm4};
  p.E = t::E_GPa * 1e9;
  p.poisson = t::poisson;
  p.shear_coefficient = t::shear_coefficient;
  p.yP = t::passive_base_y_mm * mm;
  p.cursor_min = t::cursor_min_mm * mm;
  p.cursor_max = t::cursor_max_mm * mm;
  p.singular_sin_min = t::singularity_sin_min;
  p.load_fx = t::load_Fx_N;
  p.load_fy = t::load_Fy_N;
  p.load_mz = t::load_Mz_Nm;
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
