// The closed-form eigen solve of the lumped model (Cholesky of M_x, then Eigen's computeDirect)
// against Eigen's iterative generalized solver, over the workspace: the same frequencies and
// M_x-normalised modes (up to sign) to round-off.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include "lumped/model.hpp"

using namespace stiffmap;

namespace {

template <class R>
void expect_same_as_iterative(const R& r, const char* where) {
  Eigen::GeneralizedSelfAdjointEigenSolver<typename R::MatN> ref(
      r.stiffness, r.Mx, Eigen::ComputeEigenvectors | Eigen::Ax_lBx);
  ASSERT_EQ(ref.info(), Eigen::Success);
  for (int i = 0; i < R::dof; ++i) {
    const double f = std::sqrt(ref.eigenvalues()(i)) / (2 * M_PI);
    EXPECT_NEAR(r.frequencies_hz(i), f, 1e-12 * f) << where << " mode " << i;
    const auto a = r.modes.col(i), b = ref.eigenvectors().col(i);
    const double sign = a.dot(r.Mx * b) < 0 ? -1 : 1;
    EXPECT_LT((a - sign * b).norm(), 1e-9 * b.norm()) << where << " mode " << i;
    EXPECT_NEAR(a.dot(r.Mx * a), 1.0, 1e-12) << "M_x-normalised";
  }
}

}  // namespace

TEST(LumpedModes, ClosedFormEqualsIterativeAcrossTheWorkspace) {
  for (auto reading : {lumped::PassiveInertia::Paper, lumped::PassiveInertia::Consistent}) {
    const lumped::Model model(mechanism::table1(), lumped::Options{reading});
    lumped::Data data;
    int poses = 0;
    for (double x = -0.3; x <= 0.3; x += 0.025)
      for (double y = 0.3; y <= 0.8; y += 0.025) {
        if (lumped::evaluate(model, data, {x, y, 0}) != mechanism::Reason::Reachable) continue;
        ++poses;
        std::string where = "(";
        where += std::to_string(x);
        where += ", ";
        where += std::to_string(y);
        where += ") m";
        expect_same_as_iterative(data.passive, where.c_str());
        expect_same_as_iterative(data.no_passive, where.c_str());
      }
    EXPECT_GT(poses, 200);
  }
}
