// mesh::evaluate_batch against mesh::evaluate (one pose, cold), and the independence of a
// pose's numbers from the other poses of its batch.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "common.hpp"
#include "mesh/batch.hpp"

namespace stiffmap::mesh {
namespace {

constexpr int W = fem::kLanes;

// Reachable poses of one grid line of the default region (y = 550 mm), 10 mm apart, and one of
// another line: different pose, same pattern.
std::vector<mechanism::Data> line_poses(const Model& model, int count) {
  std::vector<mechanism::Data> out;
  for (double x = -0.25; static_cast<int>(out.size()) < count && x <= 0.25; x += 0.01) {
    mechanism::Data d;
    if (mechanism::workspace_check(model.mech, d, {x, x > 0.1 ? 0.6 : 0.55, 0}) ==
        mechanism::Reason::Reachable)
      out.push_back(d);
  }
  return out;
}

double rel(double a, double b) { return std::abs(a - b) / std::max(std::abs(b), 1e-300); }

void expect_agree(const Result& batch, const Result& one, const char* what) {
  SCOPED_TRACE(what);
  ASSERT_TRUE(one.status.ok()) << one.status.message;
  ASSERT_TRUE(batch.status.ok()) << batch.status.message;
  EXPECT_EQ(batch.certificate.status, one.certificate.status);
  EXPECT_EQ(batch.certificate.found, one.certificate.found);
  EXPECT_EQ(batch.modes_below, one.modes_below);
  ASSERT_EQ(batch.frequencies_hz.size(), one.frequencies_hz.size());
  for (std::size_t j = 0; j < one.frequencies_hz.size(); ++j)
    EXPECT_LE(rel(batch.frequencies_hz[j], one.frequencies_hz[j]), 1e-12) << "mode " << j;
  EXPECT_LE(test::compliance_error(batch.compliance.topLeftCorner(2, 2),
                                   one.compliance.topLeftCorner(2, 2)),
            1e-12);
  EXPECT_LE((batch.deflection - one.deflection).norm(), 1e-12 * one.deflection.norm());
  for (Eigen::Index j = 0; j < one.platform_modes.cols(); ++j) {
    // Unit-free: the platform motion of M-normalised modes, against its largest component.
    const double scale = one.platform_modes.col(j).cwiseAbs().maxCoeff();
    EXPECT_LE((batch.platform_modes.col(j) - one.platform_modes.col(j)).norm(), 1e-7 * scale)
        << "mode " << j;
  }
  EXPECT_LE((batch.member_energy - one.member_energy).cwiseAbs().maxCoeff(), 1e-8);
}

class Batch : public ::testing::TestWithParam<int> {};

// Auto mode count (a bound per pose, as the map's fe.modes = "auto") and a fixed count.
TEST_P(Batch, AgreesWithTheOnePosePathOnEveryLaneAndVariant) {
  Options o;
  o.elements_per_link = GetParam();
  const Model model(mechanism::table1(), o);
  const auto poses = line_poses(model, W);
  ASSERT_EQ(static_cast<int>(poses.size()), W);
  std::vector<const mechanism::Data*> ptr;
  for (const auto& p : poses) ptr.push_back(&p);
  for (const double bound : {0.0, 400.0}) {
    const std::vector<double> below(W, bound);
    for (const Variant v : {Variant::Passive, Variant::NoPassive}) {
      BatchData batch;
      evaluate_batch(model, batch, ptr.data(), W, v, below.data());
      EXPECT_EQ(batch.one_pose, 0u) << "every lane batched";
      for (int i = 0; i < W; ++i) {
        Data one;
        (void)evaluate(model, one, poses[i], v, bound);
        expect_agree(batch.lanes[i].result(v), one.result(v),
                     v == Variant::Passive ? "with chain" : "without chain");
        EXPECT_TRUE(batch.lanes[i].result(v).certificate.certified());
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(ElementsALink, Batch, ::testing::Values(2, 8, 16, 64));

Eigen::VectorXd bytes_of(const Result& r) {
  Eigen::VectorXd out(r.frequencies_hz.size() + 9 + 3);
  int k = 0;
  for (double f : r.frequencies_hz) out[k++] = f;
  for (int i = 0; i < 9; ++i) out[k++] = r.compliance.data()[i];
  for (int i = 0; i < 3; ++i) out[k++] = r.deflection[i];
  return out;
}

// The same pose gives the same bits in any lane, beside any poses, in a full or partial batch.
TEST(Batch, APoseGivesTheSameBitsWhateverItsLaneAndNeighbours) {
  const Model model(mechanism::table1());
  const auto poses = line_poses(model, 2 * W);
  ASSERT_EQ(static_cast<int>(poses.size()), 2 * W);
  const std::vector<double> below(W, 300.0);
  const Variant v = Variant::Passive;
  BatchData a, b, c;
  std::vector<const mechanism::Data*> pa, pb, pc;
  for (int i = 0; i < W; ++i) pa.push_back(&poses[i]);
  for (int i = 0; i < W; ++i) pb.push_back(&poses[i == 5 ? 3 : W + i]);  // pose 3 in lane 5
  pc = {&poses[3], &poses[W]};                                           // a batch of two
  evaluate_batch(model, a, pa.data(), W, v, below.data());
  evaluate_batch(model, b, pb.data(), W, v, below.data());
  evaluate_batch(model, c, pc.data(), 2, v, below.data());
  const Eigen::VectorXd ref = bytes_of(a.lanes[3].result(v));
  for (const Eigen::VectorXd& got :
       {bytes_of(b.lanes[5].result(v)), bytes_of(c.lanes[0].result(v))}) {
    ASSERT_EQ(got.size(), ref.size());
    EXPECT_EQ(std::memcmp(got.data(), ref.data(), sizeof(double) * ref.size()), 0);
  }
}

// A lane whose pattern differs (here: a second mesh with the cursor as beams, so its own
// topology) is solved by the one-pose path and agrees with it exactly.
TEST(Batch, ALaneOfAnotherPatternIsSolvedByTheOnePosePath) {
  Options o;
  o.element_length = 0.02;  // element counts follow the cursor's length: patterns differ
  o.cursor = MemberModel::Beam;
  const Model model(mechanism::table1(), o);
  const auto poses = line_poses(model, W);
  std::vector<const mechanism::Data*> ptr;
  for (int i = 0; i < W; ++i) ptr.push_back(&poses[i % 2 ? 0 : W - 1]);
  const std::vector<double> below(W, 0.0);
  BatchData batch;
  evaluate_batch(model, batch, ptr.data(), W, Variant::Passive, below.data());
  EXPECT_EQ(batch.one_pose, 0xAAu) << "the odd lanes have the other pattern";
  for (int i = 0; i < W; ++i) {
    Data one;
    (void)evaluate(model, one, *ptr[i], Variant::Passive, 0.0);
    expect_agree(batch.lanes[i].result(Variant::Passive), one.result(Variant::Passive), "lane");
  }
}

}  // namespace
}  // namespace stiffmap::mesh
