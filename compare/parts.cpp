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

namespace {

bool comparable_shapes(const VariantResult& a, const VariantResult& b) {
  const auto ok = [](const VariantResult& r) {
    return r.mode_shapes.rows() > 0 && r.mode_shapes.cols() >= 1 &&
           r.mass_mode_shapes.rows() == r.mode_shapes.rows() &&
           r.mass_mode_shapes.cols() == r.mode_shapes.cols();
  };
  return ok(a) && ok(b) && a.mode_shapes.rows() == b.mode_shapes.rows() &&
         a.elements == b.elements && a.dofs == b.dofs;
}

}  // namespace

double shape_mac(const VariantResult& a, int i, const VariantResult& b, int j) {
  if (!comparable_shapes(a, b) || i < 0 || j < 0 || i >= a.mode_shapes.cols() ||
      j >= b.mode_shapes.cols())
    return std::numeric_limits<double>::quiet_NaN();
  const auto pa = a.mode_shapes.col(i), ma = a.mass_mode_shapes.col(i);
  const auto pb = b.mode_shapes.col(j), mb = b.mass_mode_shapes.col(j);
  const double cross = 0.5 * (pa.dot(mb) + ma.dot(pb));
  return cross * cross / (pa.dot(ma) * pb.dot(mb));
}

void track_lowest_mode(const PoseRecord& previous, PoseRecord& current) {
  for (int v = 0; v < 2; ++v) {
    const VariantResult& b = previous.r[1][v];
    VariantResult& a = current.r[1][v];
    a.lowest_changed = std::numeric_limits<double>::quiet_NaN();
    if (!a.computed || !b.computed || a.frequencies_hz.empty() || b.frequencies_hz.empty())
      continue;
    if (comparable_shapes(a, b)) {
      int best = -1;
      double best_mac = kMinFollowMac;
      for (int i = 0; i < static_cast<int>(a.mode_shapes.cols()); ++i) {
        const double m = shape_mac(b, 0, a, i);
        if (m >= best_mac) best_mac = m, best = i;
      }
      a.lowest_changed = best == 0 ? 0.0 : 1.0;
      continue;
    }
    const auto m =
        match_modes(a.member_energy, a.frequencies_hz, b.member_energy, b.frequencies_hz);
    a.lowest_changed = m.empty() || m[0] != 0 ? 1.0 : 0.0;
  }
}

void drop_mode_shapes(PoseRecord& record) {
  for (auto& model : record.r)
    for (auto& r : model) {
      r.mode_shapes.resize(0, 0);
      r.mass_mode_shapes.resize(0, 0);
    }
}

int dominant_part(const std::array<double, kPartCount>& shares) {
  return static_cast<int>(std::max_element(shares.begin(), shares.end()) - shares.begin());
}

}  // namespace stiffmap::compare
