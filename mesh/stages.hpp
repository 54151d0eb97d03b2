#pragma once
// The stages of one variant's solve at a pose, shared by the one-pose path (mesh/model.cpp) and
// the batched one (mesh/batch.cpp). Internal to mesh/.
#include <chrono>
#include <vector>

#include "mesh/batch.hpp"
#include "mesh/model.hpp"

namespace stiffmap::mesh {

using Clock = std::chrono::steady_clock;

// Seconds from t to now; t becomes now.
double seconds_since(Clock::time_point& t);

struct Stages {
  // Element count of every member at this pose, into c (no allocation once sized).
  static void topology(const Model& model, const mechanism::Data& md, Variant v,
                       std::vector<int>& c);
  // Returns true when the previous topology was reused.
  static bool mesh(const Model& model, const mechanism::Data& md, Variant v, Mesh& m);
  static void build_only(const Model& model, const mechanism::Data& md, Variant v, Mesh& m);
  static void member_energy(const Mesh& m, int k, Result& res);

  // Mesh and assembly at the pose, and `res` cleared: everything before the first solve.
  template <int N>
  static void prepare(const Model& model, Mesh& m, Result& res, const mechanism::Data& md,
                      Variant v);
  // Compliance, stiffness, deflection (and the static mass) from m.U_ and the reduced solution.
  template <int N>
  static void read_statics(const Model& model, const Mesh& m, const Eigen::MatrixXd& q,
                           Result& res);
  // The number of modes to solve for, from the Sturm count `below` of the modes under the
  // pose's bound (-1: no bound, Options::modes).
  static int mode_count(const Model& model, const Result& res, int below);
  // After m.modes_ holds the solved (and refined) modes: their check, expansion, platform
  // motion, frequencies and energy shares. `expanded`: the modes at every full DOF already
  // (taken, not copied), or null.
  template <int N>
  static fem::Status finish_modes(Mesh& m, Result& res, Eigen::MatrixXd* expanded = nullptr);
  // Everything after prepare(): statics, mode count, eigen solve, certificate, finish_modes.
  template <int N>
  static fem::Status solve_prepared(const Model& model, Mesh& m, Result& res, double below_hz);
  // mesh/batch.cpp: evaluate_batch.
  template <int N>
  static void solve_batch(const Model& model, BatchData& data, const mechanism::Data* const* poses,
                          int count, Variant v, const double* below_hz);
  template <int N>
  static fem::Status solve(const Model& model, Mesh& m, Result& res, const mechanism::Data& md,
                           Variant v, double below_hz);
};

}  // namespace stiffmap::mesh
