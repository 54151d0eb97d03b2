#include <gtest/gtest.h>

#include <numeric>
#include <string>

#include "compare/parts.hpp"
#include "mechanism/params.hpp"

using namespace stiffmap;
using namespace stiffmap::compare;

namespace {

Settings defaults() {
  Settings s;
  s.mech = mechanism::table1();
  return s;
}

}  // namespace

// The parts share each mode's kinetic energy whole, and the local bending modes of the two distal
// links (modes 3 and 4 near x = ±100 mm) are told apart by the link that carries them; the mirror
// pose swaps the links.
TEST(Parts, SharesSumToOneAndNameTheBendingLink) {
  Evaluator ev(defaults(), Selection{});
  int links[2][2];
  for (int side = 0; side < 2; ++side) {
    const PoseRecord p = ev.record(side == 0 ? 100 : -100, 550);
    const auto& fe = p.at(ModelKind::Fe, Variant::Passive);
    ASSERT_TRUE(fe.computed);
    for (int j = 0; j < static_cast<int>(fe.frequencies_hz.size()); ++j) {
      const auto s = part_shares(fe, j);
      EXPECT_NEAR(std::accumulate(s.begin(), s.end(), 0.0), 1.0, 1e-12) << "mode " << j + 1;
    }
    for (int j = 2; j < 4; ++j) {
      const auto s = part_shares(fe, j);
      const int d = dominant_part(s);
      EXPECT_GT(s[d], 0.85) << "mode " << j + 1;
      links[side][j - 2] = d;
    }
    EXPECT_EQ(std::string(part_key(links[side][0])) + std::string(part_key(links[side][1])),
              side == 0 ? "l4l2" : "l2l4");
  }
  EXPECT_EQ(links[0][0], links[1][1]);
}

TEST(Parts, NothingWhenTheFeWasNotComputed) {
  VariantResult r;
  const auto s = part_shares(r, 0);
  EXPECT_EQ(std::accumulate(s.begin(), s.end(), 0.0), 0.0);
}
