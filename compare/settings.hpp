#pragma once
#include <string>
#include <vector>

#include "lumped/options.hpp"
#include "mechanism/params.hpp"
#include "mesh/options.hpp"

namespace stiffmap::compare {

// fe.modes = "auto": at each pose and variant the FE computes every mode below this factor times
// the variant's highest lumped frequency (its Sturm count), at least 3 and at most
// mesh::Options::modes_max (fe.modes_max), so that every lumped mode has its counterpart.
inline constexpr double kAutoModesFactor = 1.3;

// Everything a computation needs, in SI (io::settings() builds it from a configuration).
struct Settings {
  mechanism::Params mech;
  lumped::Options lumped;
  mesh::Options fe;
  // fe.modes = "auto" (the configuration's default, io::Config); false (a Settings built in code,
  // or fe.modes = an integer): fe.modes modes everywhere.
  bool fe_modes_auto = false;
  // budget.steps: the error budget's rungs in order, by their keys (compare/budget.hpp); empty:
  // the default ladder.
  std::vector<std::string> budget_steps;
};

// The most FE modes a pose can have, i.e. map.csv's columns per FE mode: fe.modes_max under
// "auto", else fe.modes.
inline int fe_mode_columns(const Settings& s) {
  return s.fe_modes_auto ? s.fe.modes_max : s.fe.modes;
}

}  // namespace stiffmap::compare
