#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "io/columns.hpp"
#include "io/config.hpp"
#include "io/csv.hpp"

using namespace stiffmap;
using namespace stiffmap::compare;
using namespace stiffmap::io;

namespace {

std::vector<Selection> selections() {
  std::vector<Selection> out;
  for (int m = 1; m < 4; ++m)
    for (int v = 1; v < 4; ++v) {
      Selection s;
      s.lumped = m & 1, s.fe = m & 2, s.passive = v & 1, s.no_passive = v & 2;
      out.push_back(s);
    }
  return out;
}

}  // namespace

TEST(Columns, NamesAreUniqueAndEveryNumberHasAUnit) {
  for (const auto& s : selections()) {
    const MapTable t(s, 6, 0.16);
    std::set<std::string> names;
    for (const auto& c : t.columns()) {
      EXPECT_TRUE(names.insert(c.name).second) << c.name;
      if (c.kind != ColumnKind::Text && !c.text) {  // a number (a derived text has no unit)
        EXPECT_FALSE(c.unit.empty()) << c.name;
      }
    }
  }
}

// A row read back and written again is the same text, for every selection and for reachable,
// unreachable and failed poses: what --resume relies on to be byte-exact.
TEST(Columns, RowsReadBackToTheSameText) {
  const Settings st = settings(Config::defaults());
  for (const auto& s : selections()) {
    Evaluator ev(st, s);
    const MapTable t(s, compare::fe_mode_columns(st), st.mech.link[5].length);
    std::vector<PoseRecord> poses = {ev.record(0, 550), ev.record(-200, 470, true),
                                     ev.record(0, 100)};
    PoseRecord failed = poses[0];
    for (auto& r : failed.r[1]) {
      r.computed = false;
      r.error = "K_r singular, at node 3 (u_y)";  // a comma, as a solver message may hold
    }
    if (s.fe) poses.push_back(failed);
    PoseRecord uncertified = poses[0];
    for (auto& r : uncertified.r[1]) r.certified = false;
    if (s.fe) poses.push_back(uncertified);
    for (const auto& p : poses) {
      const std::string row = t.row(p);
      const auto csv = parse_csv(t.header() + "\n" + row + "\n");
      const PoseRecord back = t.read(csv.rows.at(0), "map.csv", 2);
      EXPECT_EQ(t.row(back), row);
    }
  }
}

TEST(Columns, ADamagedRowIsRefusedWithFileLineAndColumn) {
  const Settings st = settings(Config::defaults());
  const Selection s;
  Evaluator ev(st, s);
  const MapTable t(s, compare::fe_mode_columns(st), st.mech.link[5].length);
  const std::string row = t.row(ev.record(0, 550));
  auto cells = parse_csv(t.header() + "\n" + row + "\n").rows.at(0);
  const auto names = t.names();
  const auto at = [&](const std::string& n) {
    return static_cast<std::size_t>(std::find(names.begin(), names.end(), n) - names.begin());
  };
  auto expect_refused = [&](std::vector<std::string> c, const std::string& needle) {
    try {
      t.read(c, "dir/map.csv", 7);
      ADD_FAILURE() << "accepted: " << needle;
    } catch (const ReadError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("dir/map.csv line 7"), std::string::npos) << m;
      EXPECT_NE(m.find(needle), std::string::npos) << m;
    }
  };
  auto c = cells;
  c[at("err_passive_f1_rel")] = "0.25";
  expect_refused(c, "err_passive_f1_rel");
  c = cells;
  c[at("fe_passive_f1_hz")] = "12Hz";
  expect_refused(c, "fe_passive_f1_hz");
  c = cells;
  c[at("reason")] = "somewhere";
  expect_refused(c, "somewhere");
  c = cells;
  c.pop_back();
  expect_refused(c, "cells");
  // Found by tests/fuzz/fuzz_map_csv: a count cell beyond int was converted with undefined
  // behaviour.
  for (const char* bad : {"-inf", "1e300", "2.5", "-1"})
    for (const char* column : {"fe_passive_dofs", "fe_passive_elements", "fe_passive_match1"}) {
      c = cells;
      c[at(column)] = bad;
      expect_refused(c, column);
    }
}

TEST(Columns, TimingRowsReadBackToTheSameText) {
  const Selection s;
  const TimingTable t(s);
  PoseTiming p;
  p.ik_us = 1.0 / 3;
  p.lumped_us[0] = 0.7;
  p.fe_us[1] = std::numeric_limits<double>::quiet_NaN();
  p.stage_us[0][4] = 112.25;
  const std::string row = t.row(-12.5, 450, p);
  const auto csv = parse_csv(t.header() + "\n" + row + "\n");
  EXPECT_EQ(t.row(-12.5, 450, t.read(csv.rows.at(0), "timings.csv", 2)), row);
}

// fe_{variant}_certified: 1 for a certified result, 0 for one computed but not certified, read
// back as such; empty when the FE did not compute.
TEST(Columns, CertifiedColumnReadsBack) {
  const Settings st = settings(Config::defaults());
  Evaluator ev(st, Selection{});
  const MapTable t(Selection{}, compare::fe_mode_columns(st), st.mech.link[5].length);
  const auto names = t.names();
  const auto at = [&](const std::string& n) {
    return static_cast<std::size_t>(std::find(names.begin(), names.end(), n) - names.begin());
  };
  PoseRecord p = ev.record(0, 550);
  ASSERT_TRUE(p.at(ModelKind::Fe, Variant::Passive).certified);
  p.at(ModelKind::Fe, Variant::NoPassive).certified = false;
  const auto cells = parse_csv(t.header() + "\n" + t.row(p) + "\n").rows.at(0);
  EXPECT_EQ(cells.at(at("fe_passive_certified")), "1");
  EXPECT_EQ(cells.at(at("fe_no_passive_certified")), "0");
  const PoseRecord back = t.read(cells, "map.csv", 2);
  EXPECT_TRUE(back.at(ModelKind::Fe, Variant::Passive).certified);
  EXPECT_FALSE(back.at(ModelKind::Fe, Variant::NoPassive).certified);
  const PoseRecord out = ev.record(0, 100);
  const auto empty = parse_csv(t.header() + "\n" + t.row(out) + "\n").rows.at(0);
  EXPECT_EQ(empty.at(at("fe_passive_certified")), "");
}
