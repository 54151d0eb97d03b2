#pragma once
// Table 1 of the paper with MODEL.md's assumed values, in the units the paper gives them: the
// one source of the built-in defaults (mechanism::table1() converts it to SI, the configuration
// registry shows it as its defaults).
#include <array>

namespace stiffmap::mechanism::table1_data {

struct LinkRow {
  double length_mm;  // half-length for links 5 and 6
  double mass_kg;
  double area_mm2;
  double I_mm4;
};

inline constexpr double L0_mm = 180;
inline constexpr double passive_base_y_mm = 0;
// Index 1..8 (0 unused). A6 = A1, I7 = I8 = I_A2: MODEL.md's assumptions for what Table 1 omits.
inline constexpr std::array<LinkRow, 9> links = {{{0, 0, 0, 0},
                                                  {350, 0.321, 220.0, 1.47e4},
                                                  {422, 0.213, 160.6, 2.05e3},
                                                  {350, 0.321, 220.0, 1.47e4},
                                                  {422, 0.213, 160.6, 2.05e3},
                                                  {160, 0.650, 220.0, 1.47e4},
                                                  {100, 0.143, 220.0, 1.47e4},
                                                  {385, 0.134, 160.6, 2.05e3},
                                                  {385, 0.134, 160.6, 2.05e3}}};
inline constexpr double cursor_area_mm2 = 220.0;  // the coupler's section
inline constexpr double cursor_I_mm4 = 1.47e4;
inline constexpr double E_GPa = 69;
inline constexpr double poisson = 0.33;
inline constexpr double shear_coefficient = 5.0 / 6.0;
inline constexpr double cursor_min_mm = 20;
inline constexpr double cursor_max_mm = 400;
inline constexpr double singularity_sin_min = 0.01;
inline constexpr double load_Fx_N = 0, load_Fy_N = 1, load_Mz_Nm = 0;

}  // namespace stiffmap::mechanism::table1_data
