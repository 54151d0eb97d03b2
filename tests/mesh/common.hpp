#pragma once

#include <Eigen/Core>
#include <cmath>
#include <vector>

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
