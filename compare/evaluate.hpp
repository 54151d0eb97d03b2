#pragma once
// One pose through every model and variant asked for, into plain results that the point
// report, the map and the studies share.
#include <Eigen/Core>
#include <array>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "compare/settings.hpp"
#include "fem/certificate.hpp"
#include "mechanism/model.hpp"
#include "mechanism/reason.hpp"
#include "mechanism/variant.hpp"
#include "mesh/seconds.hpp"

namespace stiffmap::mesh {
class Mesh;
}

namespace stiffmap::compare {

enum class ModelKind { Lumped = 0, Fe = 1 };
inline const char* name(ModelKind m) { return m == ModelKind::Lumped ? "lumped" : "fe"; }

// The variant is the mechanism's (with or without its passive chain): one type for every layer.
using mechanism::name;
using mechanism::pose_dofs;
using mechanism::Variant;

inline constexpr ModelKind kModels[] = {ModelKind::Lumped, ModelKind::Fe};
inline constexpr Variant kVariants[] = {Variant::Passive, Variant::NoPassive};

// Which models and variants a run computes.
struct Selection {
  bool lumped = true, fe = true;
  bool passive = true, no_passive = true;
  // The FE solved again on the half mesh for its discretisation error (compare/fe_error.hpp).
  bool fe_error = false;
  // A map's FE poses in batches of a grid line (mesh::evaluate_batch; `--no-fe-batch`: one by
  // one, each warm-started from the previous pose).
  bool fe_batch = true;

  bool has(ModelKind m) const { return m == ModelKind::Lumped ? lumped : fe; }
  bool has(Variant v) const { return v == Variant::Passive ? passive : no_passive; }
  bool has(ModelKind m, Variant v) const { return has(m) && has(v); }
  bool both_models() const { return lumped && fe; }
};

struct VariantResult {
  bool computed = false;  // false: not asked, unreachable, or failed (then `error` says why)
  std::string error;
  Eigen::Vector3d deflection = Eigen::Vector3d::Zero();  // m, m, rad (rad 0 without chain)
  Eigen::Matrix3d compliance = Eigen::Matrix3d::Zero();  // top-left 2x2 without chain
  std::vector<double> frequencies_hz;                    // ascending
  Eigen::MatrixXd platform_modes;  // 3 x modes: (x_B m, y_B m, theta_B rad) of each mode
  // FE only: index of the FE mode paired with each lumped mode, its MAC, each FE mode's share.
  std::vector<int> matched_to_lumped;
  std::vector<double> mac;
  std::vector<double> platform_share;
  // FE only: (members + 1) x modes, the share of each mode's kinetic energy carried by each
  // member's elements, rows in mesh::Member order, the last the point masses (the rigid
  // platform); each column sums to 1 (mesh::Result::member_energy).
  Eigen::MatrixXd member_energy;
  // FE only: each mode's dominant part (compare/parts.hpp, -1 for none) and its energy share;
  // along a map's grid line, 1 where the lowest mode is not the continuation of the previous
  // pose's lowest (followed by MAC, compare::track_lowest_mode), 0 where it is, NaN at a line's
  // first pose.
  std::vector<int> mode_part;
  std::vector<double> mode_part_share;
  double lowest_changed = std::numeric_limits<double>::quiet_NaN();
  // FE only: the M-normalised mode shapes at every node (full DOFs x modes, mesh::Mesh::
  // mode_shapes) and the full mass matrix times them, to follow modes from one pose to the next;
  // a map drops them once the next pose of the line has been compared (drop_mode_shapes).
  Eigen::MatrixXd mode_shapes, mass_mode_shapes;
  // FE with Selection::fe_error: the estimated relative discretisation error of each mode's
  // frequency (NaN where the half mesh has no counterpart or its solve is not certified) and of
  // |(dx, dy, L5 dtheta)| (compare/fe_error.hpp), and the cost of the half- and quarter-mesh
  // solves.
  std::vector<double> frequency_disc_rel;
  double deflection_disc_rel = std::numeric_limits<double>::quiet_NaN();
  double disc_seconds = 0;
  // FE only: the Sturm count and the residuals passed (mesh::Result::certificate). A result
  // computed but not certified keeps its numbers; certificate.reason() says why (not stored in
  // map.csv: read back, only `certified` is known).
  bool certified = false;
  fem::Certificate certificate;
  // FE with fe.modes = "auto": the Sturm count of the modes below kAutoModesFactor times the
  // variant's highest lumped frequency (more than frequencies_hz.size() when fe.modes_max capped
  // it, fewer when the floor of 3 raised it); -1 for a fixed fe.modes.
  int modes_below = -1;
  int dofs = 0;
  int elements = 0;
  int nodes = 0;  // FE only
  double k7 = 0;  // lumped passive only, N m/rad
  double seconds = 0;
  mesh::Seconds stages;
};

struct Joints {
  double q1 = 0, q2 = 0, phi = 0, cursor_length = 0;  // rad, rad, rad, m
  mechanism::Joints points;                           // every joint's position, m
};

// The pose record: everything one pose computes, typed, from which every file is written.
struct PoseRecord {
  double x_mm = 0, y_mm = 0;
  mechanism::Reason reason = mechanism::Reason::Reachable;
  Joints joints;
  double ik_seconds = 0;  // inverse kinematics and workspace test, shared by every model
  std::array<std::array<VariantResult, 2>, 2> r;  // [model][variant]
  VariantResult& at(ModelKind m, Variant v) { return r[static_cast<int>(m)][static_cast<int>(v)]; }
  const VariantResult& at(ModelKind m, Variant v) const {
    return r[static_cast<int>(m)][static_cast<int>(v)];
  }
};

// Per-thread evaluator: owns the preallocated data of every model, so that pose after pose
// reuses meshes, patterns and factorizations. `warm` lets the FE eigen solve start from the
// previous pose's modes.
class Evaluator {
 public:
  Evaluator(const Settings& settings, Selection selection);
  ~Evaluator();
  Evaluator(Evaluator&&) noexcept;
  Evaluator& operator=(Evaluator&&) noexcept;

  // B at (x_mm, y_mm), theta_B = 0. The position stays in the millimetres the user gave (it is
  // the grid coordinate written back unchanged); it becomes metres here, once.
  PoseRecord record(double x_mm, double y_mm, bool warm = false);
  // The records of up to kBatch poses (x_mm[i], y_mm) of a grid line, into out[0..count), as
  // record() at each, cold; the FE of the poses runs batched (mesh::evaluate_batch) when
  // batched(), otherwise pose by pose.
  static constexpr int kBatch = 8;
  void record_batch(const double* x_mm, double y_mm, int count, PoseRecord* out);
  // Selection::fe_batch and a mesh that is batched (mesh::batched).
  bool batched() const;

  // After record(): node coordinates, element connectivity and mode shapes of the last FE
  // solve of a variant, for drawing (empty when the FE did not run).
  struct FeShape {
    std::vector<Eigen::Vector2d> nodes;
    std::vector<std::pair<int, int>> elements;
    Eigen::MatrixXd modes;  // (3 * nodes) x k: u_x, u_y, r_z of every node
  };
  // After record_batch(), `slot` names the pose of the batch (-1: the last one).
  FeShape fe_shape(Variant v, int slot = -1) const;

  // After record(): the FE mesh of a variant and its solutions at every node (unit load cases,
  // mode shapes), for exporting them whole; nullptr when the FE did not build one.
  const mesh::Mesh* fe_mesh(Variant v) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace stiffmap::compare
