#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "io/config.hpp"

using stiffmap::io::Config;
using stiffmap::io::ConfigError;
using stiffmap::io::settings;

namespace {

// Message of the ConfigError thrown by f, or "" when none is thrown.
template <class F>
std::string error_of(F f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

void expect_close(double a, double b, const std::string& what) {
  // mm -> m and GPa -> Pa conversions cost at most one rounding each.
  EXPECT_NEAR(a, b, 4 * std::numeric_limits<double>::epsilon() * std::abs(b)) << what;
}

}  // namespace

TEST(Config, DefaultsAreTable1InSI) {
  const auto s = settings(Config::defaults());
  const auto t = stiffmap::mechanism::table1();
  expect_close(s.mech.L0, 0.180, "L0");
  expect_close(s.mech.link[1].length, 0.350, "L1");
  expect_close(s.mech.link[2].length, 0.422, "L2");
  expect_close(s.mech.link[5].length, 0.160, "L5");
  expect_close(s.mech.link[6].length, 0.100, "L6");
  expect_close(s.mech.link[7].length, 0.385, "L7");
  expect_close(s.mech.link[1].area, 220.0e-6, "A1");
  expect_close(s.mech.link[2].inertia, 2.05e3 * 1e-12, "I_A2");
  expect_close(s.mech.link[6].inertia, 1.47e4 * 1e-12, "I_A6");
  expect_close(s.mech.E, 69e9, "E");
  EXPECT_EQ(s.mech.link[5].mass, 0.650);
  EXPECT_EQ(s.mech.link[6].mass, 0.143);
  for (int i = 1; i <= 8; ++i) {
    const std::string n = "link " + std::to_string(i);
    expect_close(s.mech.link[i].length, t.link[i].length, n + " length");
    expect_close(s.mech.link[i].mass, t.link[i].mass, n + " mass");
    expect_close(s.mech.link[i].area, t.link[i].area, n + " area");
    expect_close(s.mech.link[i].inertia, t.link[i].inertia, n + " inertia");
  }
  expect_close(s.mech.cursor.area, t.cursor.area, "cursor area");
  expect_close(s.mech.cursor.inertia, t.cursor.inertia, "cursor inertia");
  EXPECT_EQ(s.mech.poisson, t.poisson);
  EXPECT_EQ(s.mech.shear_coefficient, t.shear_coefficient);
  EXPECT_EQ(s.mech.yP, t.yP);
  expect_close(s.mech.cursor_min, t.cursor_min, "cursor_min");
  expect_close(s.mech.cursor_max, t.cursor_max, "cursor_max");
  EXPECT_TRUE(std::isinf(s.mech.actuator_stiffness));
  EXPECT_EQ(s.mech.singular_sin_min, t.singular_sin_min);
  EXPECT_EQ(s.mech.load_fx, 0.0);
  EXPECT_EQ(s.mech.load_fy, 1.0);
  EXPECT_EQ(s.mech.load_mz, 0.0);
  EXPECT_EQ(s.lumped.passive_inertia, stiffmap::lumped::PassiveInertia::Paper);
  EXPECT_EQ(s.fe.elements_per_link, 8);
  EXPECT_TRUE(s.fe_modes_auto);
  EXPECT_EQ(s.fe.modes_max, 12);
  EXPECT_EQ(stiffmap::compare::fe_mode_columns(s), 12);
  EXPECT_EQ(s.fe.cursor, stiffmap::mesh::MemberModel::Rigid);
  EXPECT_EQ(s.fe.platform, stiffmap::mesh::MemberModel::Rigid);
}

TEST(Config, PrintThenLoadGivesTheSameConfig) {
  Config c = Config::defaults();
  c.set("material.E_GPa", "70.123456789012345");
  c.set("links.l2.area_mm2", "1e-3");
  c.set("actuators.stiffness_Nm_per_rad", "2.5e4");
  c.set("lumped.passive_inertia", "consistent");
  c.set("fe.elements_per_link", "3");
  c.set("geometry.passive_base_y_mm", "-12.5");
  Config back = Config::defaults();
  back.load_string(c.to_toml());
  EXPECT_EQ(back, c);
  EXPECT_NE(back, Config::defaults());

  Config d;
  d = Config::defaults();
  Config d2 = Config::defaults();
  d2.load_string(d.to_toml());
  EXPECT_EQ(d2, d);
  EXPECT_TRUE(std::isinf(d2.number("actuators.stiffness_Nm_per_rad")));
}

// fe.modes is "auto" or a count; both print and load back identically, and an integer turns
// "auto" off.
TEST(Config, FeModesIsAutoOrACount) {
  Config c = Config::defaults();
  EXPECT_EQ(c.text("fe.modes"), "auto");
  EXPECT_NE(c.to_toml().find("modes = \"auto\""), std::string::npos);
  c.set("fe.modes", "8");
  EXPECT_EQ(c.integer("fe.modes"), 8);
  auto s = settings(c);
  EXPECT_FALSE(s.fe_modes_auto);
  EXPECT_EQ(s.fe.modes, 8);
  EXPECT_EQ(stiffmap::compare::fe_mode_columns(s), 8);
  Config back = Config::defaults();
  back.load_string(c.to_toml());
  EXPECT_EQ(back, c);
  c.set("fe.modes", "\"auto\"");
  c.set("fe.modes_max", "9");
  s = settings(c);
  EXPECT_TRUE(s.fe_modes_auto);
  EXPECT_EQ(stiffmap::compare::fe_mode_columns(s), 9);
  back = Config::defaults();
  back.load_string(c.to_toml());
  EXPECT_EQ(back, c);
  c.load_string("fe.modes = 5\n");
  EXPECT_EQ(c.integer("fe.modes"), 5);
  c.load_string("fe.modes = \"auto\"\n");
  EXPECT_EQ(c.text("fe.modes"), "auto");

  auto msg = error_of([&] { c.set("fe.modes", "all"); });
  EXPECT_NE(msg.find("fe.modes"), std::string::npos) << msg;
  EXPECT_NE(msg.find("all"), std::string::npos) << msg;
  EXPECT_NE(msg.find("\"auto\" or an integer"), std::string::npos) << msg;
  msg = error_of([&] { c.load_string("fe.modes = \"many\"\n"); });
  EXPECT_NE(msg.find("\"auto\" or an integer"), std::string::npos) << msg;
  msg = error_of([&] { c.load_string("fe.modes = 2.5\n"); });
  EXPECT_NE(msg.find("wrong type"), std::string::npos) << msg;
  EXPECT_THROW(c.set("fe.modes", "0"), ConfigError);
  EXPECT_THROW(c.set("fe.modes_max", "0"), ConfigError);
}

TEST(Config, FileAndSetOverride) {
  Config c = Config::defaults();
  c.load_string("[links.l1]\nlength_mm = 360\n[material]\nE_GPa = 70.5\n");
  EXPECT_EQ(c.number("links.l1.length_mm"), 360.0);
  EXPECT_EQ(c.number("material.E_GPa"), 70.5);
  c.load_string("links.l2.mass_kg = 0.3\n");  // dotted keys work as well as tables
  EXPECT_EQ(c.number("links.l2.mass_kg"), 0.3);
  c.set("links.l1.length_mm=355");
  EXPECT_EQ(c.number("links.l1.length_mm"), 355.0);
  const auto s = settings(c);
  EXPECT_NEAR(s.mech.link[1].length, 0.355, 1e-16);
  EXPECT_NEAR(s.mech.E, 70.5e9, 1e-3);
}

TEST(Config, UnknownKeySuggestsTheNearest) {
  Config c = Config::defaults();
  const auto msg = error_of([&] { c.load_string("[links.l1]\nlenght_mm = 350\n", "my.toml"); });
  EXPECT_NE(msg.find("my.toml"), std::string::npos) << msg;
  EXPECT_NE(msg.find("links.l1.lenght_mm"), std::string::npos) << msg;
  EXPECT_NE(msg.find("did you mean \"links.l1.length_mm\""), std::string::npos) << msg;
  const auto msg2 = error_of([&] { c.set("material.E_Gpa=69"); });
  EXPECT_NE(msg2.find("did you mean \"material.E_GPa\""), std::string::npos) << msg2;
  EXPECT_EQ(c, Config::defaults()) << "a rejected file must leave the configuration unchanged";
}

TEST(Config, WrongTypeNamesKeyValueAndExpectation) {
  Config c = Config::defaults();
  auto msg = error_of([&] { c.load_string("material.E_GPa = \"stiff\"\n"); });
  EXPECT_NE(msg.find("material.E_GPa"), std::string::npos) << msg;
  EXPECT_NE(msg.find("stiff"), std::string::npos) << msg;
  EXPECT_NE(msg.find("a number"), std::string::npos) << msg;
  msg = error_of([&] { c.load_string("fe.elements_per_link = 2.5\n"); });
  EXPECT_NE(msg.find("fe.elements_per_link"), std::string::npos) << msg;
  EXPECT_NE(msg.find("integer"), std::string::npos) << msg;
  msg = error_of([&] { c.load_string("fe.cursor = 3\n"); });
  EXPECT_NE(msg.find("fe.cursor"), std::string::npos) << msg;
  msg = error_of([&] { c.set("links.l1.length_mm", "abc"); });
  EXPECT_NE(msg.find("links.l1.length_mm"), std::string::npos) << msg;
  EXPECT_NE(msg.find("abc"), std::string::npos) << msg;
  msg = error_of([&] { c.load_string("links = [1, 2]\n"); });
  EXPECT_NE(msg.find("links"), std::string::npos) << msg;
  msg = error_of([&] { c.load_string("this is not toml\n"); });
  EXPECT_NE(msg.find("not valid TOML"), std::string::npos) << msg;
  msg = error_of([&] { c.set("novalue"); });
  EXPECT_NE(msg.find("KEY=VALUE"), std::string::npos) << msg;
}

TEST(Config, NonPositivePhysicalQuantitiesRejected) {
  const char* keys[] = {"links.l1.length_mm", "links.l5.half_length_mm", "links.l2.mass_kg",
                        "links.l4.area_mm2",  "links.l6.I_mm4",          "material.E_GPa",
                        "geometry.L0_mm",     "links.l7.length_mm",      "links.cursor.area_mm2"};
  for (const char* key : keys) {
    for (const char* bad : {"-5", "0", "nan", "inf"}) {
      Config c = Config::defaults();
      const auto msg = error_of([&] { c.set(key, bad); });
      EXPECT_NE(msg.find(key), std::string::npos) << key << "=" << bad << ": " << msg;
      EXPECT_NE(msg.find("positive"), std::string::npos) << msg;
    }
  }
  Config c = Config::defaults();
  EXPECT_NE(error_of([&] { c.set("material.poisson", "0.5"); }), "");
  EXPECT_NE(error_of([&] { c.set("fe.elements_per_link", "0"); }), "");
  EXPECT_NE(error_of([&] { c.set("fe.mass", "diagonal"); }).find("\"consistent\""),
            std::string::npos);
  EXPECT_NE(error_of([&] { c.set("actuators.stiffness_Nm_per_rad", "0"); }), "");
  EXPECT_EQ(error_of([&] { c.set("actuators.stiffness_Nm_per_rad", "inf"); }), "");
}

TEST(Config, InconsistentCursorLimitsRejected) {
  Config c = Config::defaults();
  c.set("workspace.cursor_min_mm", "500");
  const auto msg = error_of([&] { settings(c); });
  EXPECT_NE(msg.find("workspace.cursor_min_mm"), std::string::npos) << msg;
}

TEST(Config, GeometryThatCannotCloseAnywhereRejected) {
  Config c = Config::defaults();
  c.set("links.l2.length_mm", "20");  // distal links far too short to reach the platform
  c.set("links.l4.length_mm", "20");
  c.set("links.l1.length_mm", "20");
  c.set("links.l3.length_mm", "20");
  const auto msg = error_of([&] { settings(c); });
  EXPECT_NE(msg.find("cannot close anywhere"), std::string::npos) << msg;
  EXPECT_NE(msg.find("links.l2.length_mm = 20.0"), std::string::npos) << msg;

  Config d = Config::defaults();
  d.set("links.l7.length_mm", "300");
  const auto msg2 = error_of([&] { settings(d); });
  EXPECT_NE(msg2.find("links.l8.length_mm"), std::string::npos) << msg2;
}

TEST(Config, OnlyARegularReadableFileIsLoaded) {
  Config c = Config::defaults();
  const auto msg = [&](const std::string& path) {
    try {
      c.load_file(path);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(msg("").find("no file named"), std::string::npos);
  EXPECT_NE(msg("/").find("is a folder"), std::string::npos);
  EXPECT_NE(msg("/dev/null/x").find("no such file"), std::string::npos);
  EXPECT_NE(msg("/proc/self/mem").find("cannot read"), std::string::npos);
  EXPECT_NE(msg("/dev/zero").find("not a regular file"), std::string::npos);
  EXPECT_EQ(c, Config::defaults()) << "a refused file changes nothing";
}

TEST(Config, CountsBeyondAnIntAreRefused) {
  Config c = Config::defaults();
  EXPECT_THROW(c.set("fe.elements_per_link", "4294967297"), ConfigError);
  EXPECT_THROW(c.set("fe.modes", "4294967302"), ConfigError);
  EXPECT_NO_THROW(c.set("fe.modes", "12"));
}

// A mesh finer than mesh::kMaxElementsPerMember on any member is refused: by count, and by an
// element length that would split the longest member into more (1e-300 mm once overflowed the
// int count into a single element).
TEST(Config, MeshesAboveTheElementLimitAreRefused) {
  Config c = Config::defaults();
  EXPECT_THROW(c.set("fe.elements_per_link", "10001"), ConfigError);
  EXPECT_NO_THROW(c.set("fe.elements_per_link", "10000"));
  for (const char* length : {"1e-300", "1e-6", "0.001"}) {
    Config e = Config::defaults();
    e.set("fe.element_length_mm", length);
    try {
      (void)settings(e);
      ADD_FAILURE() << "accepted fe.element_length_mm = " << length;
    } catch (const ConfigError& err) {
      EXPECT_NE(std::string(err.what()).find("fe.element_length_mm"), std::string::npos);
    }
  }
  Config ok = Config::defaults();
  ok.set("fe.element_length_mm", "0.5");
  EXPECT_NO_THROW((void)settings(ok));
}

TEST(Config, BudgetStepsIsAListOfRungsEachOnce) {
  Config c = Config::defaults();
  EXPECT_EQ(settings(c).budget_steps.size(), 7u);
  c.set("budget.steps", "lumped_paper, fe_shear");
  EXPECT_EQ(settings(c).budget_steps, (std::vector<std::string>{"lumped_paper", "fe_shear"}));
  Config back = Config::defaults();
  back.load_string(c.to_toml());
  EXPECT_EQ(back, c);
  for (const std::string bad : {"fe", "fe,fe", "fe,bogus", ""}) {
    Config d = Config::defaults();
    try {
      d.set("budget.steps", bad);
      ADD_FAILURE() << "accepted budget.steps = " << bad;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("budget.steps"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("each once"), std::string::npos) << e.what();
    }
  }
}
