#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cstdio>
#include <cstdlib>

#include "common.hpp"
#include "fem/eigen_solver.hpp"
#include "long_double.hpp"

namespace stiffmap::mesh {
namespace {

using test::compliance_error;

TEST(PrecisionMeasure, Table) {
  if (!std::getenv("STIFFMAP_MEASURE")) GTEST_SKIP();
  const bool dense = std::getenv("STIFFMAP_DENSE") != nullptr;
  for (const mechanism::Pose pose :
       {mechanism::Pose{-0.1594, 0.5433, 0}, mechanism::Pose{0, 0.55, 0}}) {
    for (int n : {1, 2, 4, 8, 16, 32, 64}) {
      Options o;
      o.elements_per_link = n;
      const Model model(mechanism::table1(), o);
      test::Case data;
      ASSERT_EQ(test::evaluate(model, data, pose), mechanism::Reason::Reachable);
      for (Variant v : {Variant::Passive, Variant::NoPassive}) {
        const Mesh& m = data.mesh(v);
        const Result& r = data.result(v);
        ASSERT_TRUE(r.status.ok()) << r.status.message;
        const int N = v == Variant::Passive ? 3 : 2;
        const fem::Model& f = m.fem_model();
        Eigen::MatrixXd F = Eigen::MatrixXd::Zero(f.num_dofs(), N);
        for (int c = 0; c < N; ++c) F(f.dof(m.node_B(), static_cast<fem::Dof>(c)), c) = 1;
        const test::LongDouble ld(f, m.system());
        const test::LongDouble cv(m.system());
        test::LongDouble rd(f, m.system());
        rd.Kr = rd.Kr.cast<double>().cast<long double>();
        rd.Mr = rd.Mr.cast<double>().cast<long double>();
        test::LongDouble fk(m.system());
        fk.Kr = test::LongDouble::Sparse(fk.T.transpose() * fk.K * fk.T);
        fk.Mr = test::LongDouble::Sparse(fk.T.transpose() * fk.M * fk.T);
        test::LongDouble rk(f, m.system());
        rk.K = rk.K.cast<double>().cast<long double>();
        rk.Kr = test::LongDouble::Sparse(rk.T.transpose() * rk.K * rk.T);
        const int dB = f.dof(m.node_B(), fem::Dof::Ux);
        const Eigen::MatrixXd Cld = ld.displacements(F).block(dB, 0, N, N).cast<double>();
        const Eigen::MatrixXd Ccv = cv.displacements(F).block(dB, 0, N, N).cast<double>();
        const Eigen::MatrixXd Cfe = r.compliance.topLeftCorner(N, N);
        const Eigen::MatrixXd Cl = v == Variant::Passive
                                       ? Eigen::MatrixXd(data.lumped.passive.compliance)
                                       : Eigen::MatrixXd(data.lumped.no_passive.compliance);
        const Eigen::VectorXd x0 = m.modes().shapes.col(0);
        const long double lam = ld.eigenvalue(x0);
        const long double lcv = cv.eigenvalue(x0);
        const long double fref = std::sqrt(lam) / (2 * 3.14159265358979323846264338327950288L);
        const long double fcv = std::sqrt(lcv) / (2 * 3.14159265358979323846264338327950288L);
        const auto frel = [&](const test::LongDouble& z) {
          const long double l = z.eigenvalue(x0);
          return double(std::abs(std::sqrt(l) / std::sqrt(lam) - 1));
        };
        const auto crel = [&](const test::LongDouble& z) {
          return compliance_error(
              Eigen::MatrixXd(z.displacements(F).block(dB, 0, N, N).cast<double>()), Cld);
        };
        std::printf(
            "   f1/C: Kr rounded %.2e %.2e | K double, ld reduction %.2e %.2e | K ld rounded, ld "
            "reduction %.2e %.2e\n",
            frel(rd), crel(rd), frel(fk), crel(fk), frel(rk), crel(rk));
        double fdense = NAN;
        if (dense) {
          fem::Modes dm;
          (void)fem::solve_dense_eigen(m.system().Kr(), m.system().Mr(), 1, dm);
          fdense = std::sqrt(dm.eigenvalues(0)) / (2 * 3.14159265358979323846);
        }
        std::printf(
            "%7.1f %6.1f %-10s n=%2d dofs=%4d | f1 fe %.2e cv %.2e dense %.2e | C fe-ld %.2e cv-ld "
            "%.2e | id fe %.2e ld %.2e\n",
            pose.x * 1e3, pose.y * 1e3, v == Variant::Passive ? "passive" : "no_passive", n, r.dofs,
            double(std::abs(r.frequencies_hz[0] - fref) / fref),
            double(std::abs(fcv - fref) / fref), double(std::abs(fdense - fref) / fref),
            compliance_error(Cfe, Cld), compliance_error(Ccv, Cld), compliance_error(Cfe, Cl),
            compliance_error(Cld, Cl));
      }
    }
  }
}

}  // namespace
}  // namespace stiffmap::mesh
