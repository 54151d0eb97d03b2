#include "compare/parts.hpp"

#include <algorithm>
#include <limits>

#include "compare/fe_error.hpp"
#include "mesh/model.hpp"

namespace stiffmap::compare {
namespace {

const char* const kKeys[kPartCount] = {"l1", "l2",      "l3",     "l4",      "l7",
                                       "l8", "coupler", "cursor", "platform"};
const char* const kNames[kPartCount] = {"link 1",  "link 2",  "link 3", "link 4",  "crank 7",
                                        "crank 8", "coupler", "cursor", "platform"};

int part_of(int row) {
  if (row == mesh::kPointMassRow) return 8;  // the rigid platform's mass
  switch (static_cast<mesh::Member>(row)) {
    case mesh::Member::Link1:
      return 0;
    case mesh::Member::Link2:
      return 1;
    case mesh::Member::Link3:
      return 2;
    case mesh::Member::Link4:
      return 3;
    case mesh::Member::Crank7:
      return 4;
    case mesh::Member::Crank8:
      return 5;
    case mesh::Member::Coupler7:
    case mesh::Member::Coupler8:
      return 6;
    case mesh::Member::Cursor:
      return 7;
    case mesh::Member::Platform:
      return 8;
  }
  return 8;
}

}  // namespace

const char* part_key(int part) { return kKeys[part]; }
const char* part_name(int part) { return kNames[part]; }

std::array<double, kPartCount> part_shares(const VariantResult& fe, int j) {
  std::array<double, kPartCount> s{};
  const Eigen::MatrixXd& e = fe.member_energy;
  if (!fe.computed || j < 0 || j >= e.cols()) return s;
  for (int row = 0; row < e.rows(); ++row) s[part_of(row)] += e(row, j);
  return s;
}

void track_lowest_mode(const PoseRecord& previous, PoseRecord& current) {
  for (int v = 0; v < 2; ++v) {
    const VariantResult& b = previous.r[1][v];
    VariantResult& a = current.r[1][v];
    a.lowest_changed = std::numeric_limits<double>::quiet_NaN();
    if (!a.computed || !b.computed || a.frequencies_hz.empty() || b.frequencies_hz.empty())
      continue;
    const auto m =
        match_modes(a.member_energy, a.frequencies_hz, b.member_energy, b.frequencies_hz);
    a.lowest_changed = m.empty() || m[0] != 0 ? 1.0 : 0.0;
  }
}

int dominant_part(const std::array<double, kPartCount>& shares) {
  return static_cast<int>(std::max_element(shares.begin(), shares.end()) - shares.begin());
}

}  // namespace stiffmap::compare
