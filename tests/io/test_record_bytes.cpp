#include <gtest/gtest.h>

#include <cstring>

#include "io/columns.hpp"
#include "io/config.hpp"
#include "io/record_bytes.hpp"

using namespace stiffmap;
using namespace stiffmap::compare;
using namespace stiffmap::io;

namespace {

void expect_same(const VariantResult& a, const VariantResult& b) {
  EXPECT_EQ(a.computed, b.computed);
  EXPECT_EQ(a.error, b.error);
  EXPECT_EQ(a.deflection, b.deflection);
  EXPECT_EQ(a.compliance, b.compliance);
  EXPECT_EQ(a.frequencies_hz, b.frequencies_hz);
  EXPECT_EQ(a.platform_modes, b.platform_modes);
  EXPECT_EQ(a.matched_to_lumped, b.matched_to_lumped);
  EXPECT_EQ(a.mac, b.mac);
  EXPECT_EQ(a.platform_share, b.platform_share);
  EXPECT_EQ(a.member_energy, b.member_energy);
  EXPECT_EQ(a.mode_shapes, b.mode_shapes);
  EXPECT_EQ(a.mass_mode_shapes, b.mass_mode_shapes);
  EXPECT_EQ(a.mode_part, b.mode_part);
  EXPECT_EQ(a.mode_part_share, b.mode_part_share);
  EXPECT_EQ(std::isnan(a.lowest_changed), std::isnan(b.lowest_changed));
  if (!std::isnan(a.lowest_changed)) {
    EXPECT_EQ(a.lowest_changed, b.lowest_changed);
  }
  ASSERT_EQ(a.frequency_disc_rel.size(), b.frequency_disc_rel.size());
  for (std::size_t k = 0; k < a.frequency_disc_rel.size(); ++k) {
    if (!std::isnan(a.frequency_disc_rel[k])) {
      EXPECT_EQ(a.frequency_disc_rel[k], b.frequency_disc_rel[k]);
    }
  }
  EXPECT_EQ(a.certified, b.certified);
  EXPECT_EQ(a.certificate.status, b.certificate.status);
  EXPECT_EQ(a.certificate.found, b.certificate.found);
  EXPECT_EQ(a.certificate.sigma, b.certificate.sigma);
  EXPECT_EQ(a.certificate.mode_residual, b.certificate.mode_residual);
  EXPECT_EQ(a.certificate.retries, b.certificate.retries);
  EXPECT_EQ(a.modes_below, b.modes_below);
  EXPECT_EQ(a.dofs, b.dofs);
  EXPECT_EQ(a.nodes, b.nodes);
  EXPECT_EQ(a.k7, b.k7);
  EXPECT_EQ(a.seconds, b.seconds);
  EXPECT_EQ(a.stages.eigen, b.stages.eigen);
  EXPECT_EQ(a.disc_seconds, b.disc_seconds);
}

}  // namespace

// What another rank sends arrives whole: every field of reachable, unreachable and failed
// records, and the map.csv row rank 0 would write from it is the sender's.
TEST(RecordBytes, EveryFieldRoundTripsExactly) {
  const Settings st = settings(Config::defaults());
  Selection s;
  s.fe_error = true;
  Evaluator ev(st, s);
  const MapTable t(s, compare::fe_mode_columns(st), st.mech.link[5].length);
  std::vector<PoseRecord> poses = {ev.record(0, 550), ev.record(-200, 470, true),
                                   ev.record(0, 100)};
  PoseRecord failed = poses[0];
  failed.r[1][0].computed = false;
  failed.r[1][0].error = "K_r singular, at node 3 (u_y)";
  poses.push_back(failed);
  ByteWriter w;
  for (const auto& p : poses) write_record(w, p);
  const std::string bytes = w.bytes();
  ByteReader r(bytes);
  for (const auto& p : poses) {
    const PoseRecord back = read_record(r);
    EXPECT_EQ(t.row(back), t.row(p));
    EXPECT_EQ(back.reason, p.reason);
    EXPECT_EQ(back.joints.q1, p.joints.q1);
    // Bit for bit: an unreachable pose's joint positions are whatever the solver left.
    EXPECT_EQ(std::memcmp(back.joints.points.C6.data(), p.joints.points.C6.data(), 16), 0);
    EXPECT_EQ(std::memcmp(back.joints.points.O1.data(), p.joints.points.O1.data(), 16), 0);
    EXPECT_EQ(back.ik_seconds, p.ik_seconds);
    for (int m = 0; m < 2; ++m)
      for (int v = 0; v < 2; ++v) expect_same(back.r[m][v], p.r[m][v]);
  }
  EXPECT_GT(poses[0].at(ModelKind::Fe, Variant::Passive).member_energy.size(), 0);
}

TEST(RecordBytes, BytesCutShortOrOfAnotherLayoutAreRefused) {
  Evaluator ev(settings(Config::defaults()), Selection{});
  ByteWriter w;
  write_record(w, ev.record(0, 550));
  const std::string bytes = w.bytes();
  for (std::size_t cut : {std::size_t{4}, bytes.size() / 2, bytes.size() - 1}) {
    const std::string part = bytes.substr(0, cut);
    ByteReader r(part);
    EXPECT_THROW(read_record(r), std::runtime_error) << cut;
  }
  std::string other = bytes;
  other[0] ^= 1;
  ByteReader r(other);
  EXPECT_THROW(read_record(r), std::runtime_error);
}
