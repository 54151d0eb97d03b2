#pragma once

#include <Eigen/Core>
#include <cmath>
#include <vector>

#include "lumped/model.hpp"
#include "mechanism/kinematics.hpp"
#include "mechanism/params.hpp"
#include "mesh/model.hpp"

namespace stiffmap::mesh::test {

// Poses spread over the default map region (x -250..250 mm, y 450..650 mm), reachable ones.
inline std::vector<mechanism::Pose> spread_poses(const mechanism::Model& m) {
  std::vector<mechanism::Pose> out;
  mechanism::Data d;
  for (double x : {-0.25, -0.17, -0.08, 0.0, 0.06, 0.14, 0.25})
    for (double y : {0.45, 0.55, 0.65})
      if (mechanism::workspace_check(m, d, {x, y, 0}) == mechanism::Reason::Reachable)
        out.push_back({x, y, 0});
  return out;
}

// One pose as the tests check it: the inverse kinematics, solved once, both FE variants on it,
// and the lumped model on it in the paper reading (`lumped`: the identities) and the consistent
// one (`consistent`: the mass identity, the platform share). The FE model never sees the lumped.
struct Case {
  mechanism::Data mech;
  Data fe;
  lumped::Data lumped, consistent;

  Mesh& mesh(Variant v) { return fe.mesh(v); }
  const Mesh& mesh(Variant v) const { return fe.mesh(v); }
  Result& result(Variant v) { return fe.result(v); }
  const Result& result(Variant v) const { return fe.result(v); }
};

// workspace_check() of the pose; when Reachable, both lumped readings and both FE variants.
inline mechanism::Reason evaluate(const Model& model, Case& c, const mechanism::Pose& pose) {
  const mechanism::Reason r = mechanism::workspace_check(model.mech, c.mech, pose);
  if (r != mechanism::Reason::Reachable) return r;
  const lumped::Model paper(model.mech.params);
  const lumped::Model consistent(model.mech.params,
                                 lumped::Options{lumped::PassiveInertia::Consistent});
  for (Variant v : {Variant::Passive, Variant::NoPassive}) {
    lumped::evaluate(paper, c.lumped, c.mech, v);
    lumped::evaluate(consistent, c.consistent, c.mech, v);
    (void)mesh::evaluate(model, c.fe, c.mech, v);
  }
  return r;
}

// max_ij |A_ij - B_ij| / sqrt(B_ii B_jj): unit-free, B a compliance (positive diagonal).
template <class MA, class MB>
double compliance_error(const MA& A, const MB& B) {
  double e = 0;
  for (int i = 0; i < B.rows(); ++i)
    for (int j = 0; j < B.cols(); ++j)
      e = std::max(e, std::abs(A(i, j) - B(i, j)) / std::sqrt(B(i, i) * B(j, j)));
  return e;
}

}  // namespace stiffmap::mesh::test
