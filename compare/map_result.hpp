#pragma once
// What a map holds in memory: the pose records of every grid point, typed, from which the CSV
// rows, the summary, the study metrics and the figures are all made.
#include <optional>
#include <vector>

#include "compare/evaluate.hpp"
#include "compare/grid.hpp"
#include "compare/settings.hpp"

namespace stiffmap::compare {

// The cost of one pose, µs (converted once, when the pose is done): what timings.csv holds.
struct PoseTiming {
  double ik_us = 0;
  double lumped_us[2] = {0, 0};  // [variant]
  double fe_us[2] = {0, 0};
  double stage_us[2][5] = {};  // [variant][mesh, assemble, factor, static, eigen]
  double disc_us[2] = {0, 0};  // the half-mesh solve of the discretisation error
};

PoseTiming timing_of(const PoseRecord& p);

struct MapResult {
  Settings settings;
  Selection selection;
  Grid grid;
  std::vector<PoseRecord> poses;   // grid order, k = iy * nx + ix
  std::vector<PoseTiming> timing;  // the same order
  std::vector<char> line_done;     // [iy]: every pose of grid line iy is in `poses`
  // The FE mesh and modes (passive chain) at centre(), when this run computed that pose.
  std::optional<Evaluator::FeShape> centre_shape;

  bool complete() const;
  std::size_t centre() const {
    return grid.y_mm.size() / 2 * grid.x_mm.size() + grid.x_mm.size() / 2;
  }
  double error_length() const { return settings.mech.link[5].length; }  // L5, m
};

}  // namespace stiffmap::compare
