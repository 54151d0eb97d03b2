#pragma once
// What the map figures draw, taken pose by pose from the records as a map streams (or a folder
// is read back): one number per pose for each plotted quantity the selection can give, stored as
// float (a pixel needs no more), and the centre pose for the mode figure. A map of 4 million
// lumped poses holds 6 of these fields, 96 MB, instead of its records.
#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "compare/evaluate.hpp"
#include "compare/grid.hpp"
#include "compare/map_result.hpp"
#include "compare/settings.hpp"

namespace stiffmap::plots {

// The plotted quantities, one index each.
namespace field {
constexpr int kCount = 27;
// δx (q = 0), δy (1) in m, f1 (2) in Hz, of a model and variant.
constexpr int result(compare::ModelKind m, compare::Variant v, int q) {
  return (static_cast<int>(m) * 2 + static_cast<int>(v)) * 3 + q;
}
// Relative deflection error, component c (0 x, 1 y), as map.csv's err_*_dx_rel/dy_rel.
constexpr int deflection_error(compare::Variant v, int c) {
  return 12 + static_cast<int>(v) * 2 + c;
}
// Relative f1 error against the MAC-paired (lowest = false) or the lowest FE mode.
constexpr int frequency_error(compare::Variant v, bool lowest) {
  return 16 + static_cast<int>(v) * 2 + (lowest ? 1 : 0);
}
// The FE's estimated relative discretisation error of mode j + 1's frequency (j = 0, 1).
constexpr int fe_error(compare::Variant v, int j) { return 20 + static_cast<int>(v) * 2 + j; }
// 1 where the lowest FE mode is local (paired with no lumped mode), 0 where it is global.
constexpr int lowest_local(compare::Variant v) { return 24 + static_cast<int>(v); }
// Relative error of lumped f3 (the platform rotation, with the passive chain only) against its
// paired FE mode, as map.csv's err_passive_f3_rel.
constexpr int f3_error() { return 26; }
}  // namespace field

class MapFields {
 public:
  MapFields(const compare::Settings& settings, const compare::Selection& selection,
            const compare::Grid& grid);
  // The fields a selection plots, and the bytes they take for `poses` poses.
  static std::vector<int> plotted(const compare::Selection& selection);
  static std::uint64_t bytes_for(const compare::Selection& selection, std::uint64_t poses);
  // Pose k of the grid (k = iy * nx + ix).
  void add(std::size_t k, const compare::PoseRecord& p);

  // The values of quantity `id` in grid order, NaN where it does not exist; empty when the
  // selection cannot give it.
  const std::vector<float>& values(int id) const { return values_[id]; }
  // A finite value at one pose at least.
  bool has(int id) const { return finite_[id]; }

  const compare::Settings& settings() const { return settings_; }
  const compare::Grid& grid() const { return grid_; }
  std::size_t centre() const {
    return grid_.y_mm.size() / 2 * grid_.x_mm.size() + grid_.x_mm.size() / 2;
  }
  const std::optional<compare::PoseRecord>& centre_record() const { return centre_record_; }
  // Poses where an FE variant failed or is not certified.
  std::size_t fe_not_certified() const { return not_certified_; }
  // The FE mesh and modes at the centre pose, when the map computed it (a folder read back
  // does not hold them).
  std::optional<compare::Evaluator::FeShape> centre_shape;

 private:
  compare::Settings settings_;
  compare::Grid grid_;
  std::array<std::vector<float>, field::kCount> values_;
  std::array<bool, field::kCount> finite_{};
  std::optional<compare::PoseRecord> centre_record_;
  std::size_t not_certified_ = 0;
};

// The fields of a map held in memory (its lines done).
MapFields fields_of(const compare::MapResult& map);

}  // namespace stiffmap::plots
