#include "io/config.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>

#include "fem/element.hpp"
#include "io/files.hpp"
#include "mechanism/kinematics.hpp"
#include "mechanism/model.hpp"
#include "mechanism/table1.hpp"
#include "mesh/memory.hpp"
#include "mesh/options.hpp"

namespace stiffmap::io {
using namespace stiffmap::compare;
namespace {

enum class Check {
  Positive,     // > 0, finite unless inf is allowed
  PositiveInf,  // > 0, inf allowed (a locked actuator)
  NonNegative,  // >= 0
  Finite,       // any finite number
  Fraction,     // in (0, 1)
  Poisson,      // in (-1, 0.5)
  Count,        // integer >= 1
  CountOrAuto,  // integer >= 1, or the string "auto"
  Choice,       // one of `choices`
  List,         // comma-separated, two or more of `choices`, each once
};

// Counts (elements, modes) above this are typing mistakes, and would overflow an int.
constexpr std::int64_t kMaxCount = 1000000;

struct KeyDef {
  std::string key;
  Value value;
  std::string doc;
  Check check;
  std::function<void(Settings&, const Value&)> apply;
  std::vector<std::string> choices{};
  std::int64_t max_count = kMaxCount;  // Check::Count
};

// "a, b,c" -> {"a", "b", "c"}
std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> out;
  std::size_t a = 0;
  while (a <= text.size()) {
    const std::size_t b = std::min(text.find(',', a), text.size());
    std::string item = text.substr(a, b - a);
    const auto f = item.find_first_not_of(" \t"), l = item.find_last_not_of(" \t");
    out.push_back(f == std::string::npos ? std::string() : item.substr(f, l - f + 1));
    a = b + 1;
  }
  return out;
}

double as_number(const Value& v) {
  if (auto d = std::get_if<double>(&v)) return *d;
  return static_cast<double>(std::get<std::int64_t>(v));
}

std::vector<KeyDef> make_registry() {
  using mechanism::Link;
  namespace t = mechanism::table1_data;
  constexpr double mm = 1e-3, mm2 = 1e-6, mm4 = 1e-12;
  std::vector<KeyDef> r;
  auto num = [&](std::string key, double def, std::string doc, Check check, auto apply) {
    r.push_back({std::move(key), Value{def}, std::move(doc), check,
                 [apply](Settings& s, const Value& v) { apply(s, as_number(v)); }});
  };
  auto count = [&](std::string key, std::int64_t def, std::string doc, std::int64_t max,
                   auto apply) {
    r.push_back({std::move(key), Value{def}, std::move(doc), Check::Count,
                 [apply](Settings& s, const Value& v) { apply(s, std::get<std::int64_t>(v)); }});
    r.back().max_count = max;
  };
  auto choice = [&](std::string key, std::string def, std::vector<std::string> choices,
                    std::string doc, auto apply) {
    r.push_back({std::move(key), Value{def}, std::move(doc), Check::Choice,
                 [apply](Settings& s, const Value& v) { apply(s, std::get<std::string>(v)); },
                 std::move(choices)});
  };

  num("geometry.L0_mm", t::L0_mm, "half the distance between the actuated base joints O1 and O2",
      Check::Positive, [=](Settings& s, double v) { s.mech.L0 = v * mm; });
  num("geometry.passive_base_y_mm", t::passive_base_y_mm,
      "height y_P of the passive parallelogram's fixed side", Check::Finite,
      [=](Settings& s, double v) { s.mech.yP = v * mm; });

  struct LinkKey {
    const char* length_key;
    const char* what;
  };
  const LinkKey links[9] = {
      {"", ""},
      {"length_mm", "right proximal link O1-A1"},
      {"length_mm", "right distal link A1-B1"},
      {"length_mm", "left proximal link O2-A2"},
      {"length_mm", "left distal link A2-B2"},
      {"half_length_mm",
       "platform B2-B1 (L5 is half its length; area and I used only by fe.platform = beam)"},
      {"half_length_mm", "coupler C7-C8 (L6 is half its length; A6 assumed = A1)"},
      {"length_mm", "crank P7-C7 (I7 assumed = I_A2)"},
      {"length_mm", "crank P8-C8 (I8 assumed = I_A2)"},
  };
  for (int i = 1; i <= 8; ++i) {
    const std::string base = "links.l" + std::to_string(i) + ".";
    const auto& l = t::links[i];
    num(base + links[i].length_key, l.length_mm, std::string(links[i].what) + ": length",
        Check::Positive, [=](Settings& s, double v) { s.mech.link[i].length = v * mm; });
    num(base + "mass_kg", l.mass_kg, "mass", Check::Positive,
        [=](Settings& s, double v) { s.mech.link[i].mass = v; });
    num(base + "area_mm2", l.area_mm2, "cross-section area", Check::Positive,
        [=](Settings& s, double v) { s.mech.link[i].area = v * mm2; });
    num(base + "I_mm4", l.I_mm4, "second moment of area", Check::Positive,
        [=](Settings& s, double v) { s.mech.link[i].inertia = v * mm4; });
  }
  num("links.cursor.area_mm2", t::cursor_area_mm2,
      "cursor section area (used only by fe.cursor = beam)", Check::Positive,
      [=](Settings& s, double v) { s.mech.cursor.area = v * mm2; });
  num("links.cursor.I_mm4", t::cursor_I_mm4, "cursor second moment of area (fe.cursor = beam)",
      Check::Positive, [=](Settings& s, double v) { s.mech.cursor.inertia = v * mm4; });

  num("material.E_GPa", t::E_GPa, "Young's modulus of every link", Check::Positive,
      [](Settings& s, double v) { s.mech.E = v * 1e9; });
  num("material.poisson", t::poisson,
      "Poisson's ratio (Timoshenko shear modulus G = E / 2(1 + nu))", Check::Poisson,
      [](Settings& s, double v) { s.mech.poisson = v; });
  num("material.shear_coefficient", t::shear_coefficient,
      "Timoshenko shear coefficient (5/6: rectangle)", Check::Positive,
      [](Settings& s, double v) { s.mech.shear_coefficient = v; });

  num("actuators.stiffness_Nm_per_rad", std::numeric_limits<double>::infinity(),
      "torsional stiffness of each actuator, in series with links 1 and 3 (inf = locked)",
      Check::PositiveInf, [](Settings& s, double v) { s.mech.actuator_stiffness = v; });

  num("workspace.cursor_min_mm", t::cursor_min_mm, "shortest cursor length L_c accepted",
      Check::Positive, [=](Settings& s, double v) { s.mech.cursor_min = v * mm; });
  num("workspace.cursor_max_mm", t::cursor_max_mm, "longest cursor length L_c accepted",
      Check::Positive, [=](Settings& s, double v) { s.mech.cursor_max = v * mm; });
  num("workspace.singularity_sin_min", t::singularity_sin_min,
      "poses whose transmission angles have |sin| below this are reported singular",
      Check::Fraction, [](Settings& s, double v) { s.mech.singular_sin_min = v; });

  num("load.Fx_N", t::load_Fx_N, "force at B along x", Check::Finite,
      [](Settings& s, double v) { s.mech.load_fx = v; });
  num("load.Fy_N", t::load_Fy_N, "force at B along y (+y points away from the base)", Check::Finite,
      [](Settings& s, double v) { s.mech.load_fy = v; });
  num("load.Mz_Nm", t::load_Mz_Nm, "moment at B about z", Check::Finite,
      [](Settings& s, double v) { s.mech.load_mz = v; });

  choice("lumped.passive_inertia", "paper", {"paper", "consistent"},
         "passive-chain inertia: paper = Eqs. 37-39 as printed, consistent = with the cursor's "
         "lever term",
         [](Settings& s, const std::string& v) {
           s.lumped.passive_inertia =
               v == "paper" ? lumped::PassiveInertia::Paper : lumped::PassiveInertia::Consistent;
         });

  count("fe.elements_per_link", 8, "beam elements per link (unless fe.element_length_mm > 0)",
        mesh::kMaxElementsPerMember,
        [](Settings& s, std::int64_t v) { s.fe.elements_per_link = static_cast<int>(v); });
  num("fe.element_length_mm", 0, "target element length; 0 = use fe.elements_per_link",
      Check::NonNegative, [=](Settings& s, double v) { s.fe.element_length = v * mm; });
  choice("fe.element", "euler-bernoulli", {"euler-bernoulli", "timoshenko"}, "beam theory",
         [](Settings& s, const std::string& v) {
           s.fe.element =
               v == "timoshenko" ? fem::BeamTheory::Timoshenko : fem::BeamTheory::EulerBernoulli;
         });
  choice("fe.mass", "consistent", {"consistent", "lumped"}, "element mass matrix",
         [](Settings& s, const std::string& v) {
           s.fe.mass = v == "lumped" ? fem::MassKind::Lumped : fem::MassKind::Consistent;
         });
  choice("fe.cursor", "rigid", {"rigid", "beam"}, "cursor model (beam: links.cursor section)",
         [](Settings& s, const std::string& v) {
           s.fe.cursor = v == "beam" ? mesh::MemberModel::Beam : mesh::MemberModel::Rigid;
         });
  choice("fe.platform", "rigid", {"rigid", "beam"}, "platform model (beam: links.l5 section)",
         [](Settings& s, const std::string& v) {
           s.fe.platform = v == "beam" ? mesh::MemberModel::Beam : mesh::MemberModel::Rigid;
         });
  r.push_back({"fe.modes", Value{std::string("auto")},
               "FE modes computed: \"auto\" = every mode below 1.3 x the variant's highest lumped "
               "frequency at each pose (at least 3, at most fe.modes_max), or a fixed number",
               Check::CountOrAuto, [](Settings& s, const Value& v) {
                 s.fe_modes_auto = std::holds_alternative<std::string>(v);
                 if (!s.fe_modes_auto) s.fe.modes = static_cast<int>(std::get<std::int64_t>(v));
               }});
  r.back().max_count = kMaxCount;
  count("fe.modes_max", 12,
        "with fe.modes = \"auto\": the most FE modes a pose computes (map.csv's columns per mode; "
        "fe_*_modes_below says where the count was above)",
        kMaxCount, [](Settings& s, std::int64_t v) { s.fe.modes_max = static_cast<int>(v); });
  r.push_back(
      {"budget.steps",
       Value{std::string("lumped_paper,lumped_consistent,guyan,fe,fe_cursor,fe_platform,fe_shear")},
       "the error budget's rungs in order (stiffmap budget, point --budget; each FE rung "
       "relaxes its assumption on top of those above it)",
       Check::List,
       [](Settings& s, const Value& v) { s.budget_steps = split_list(std::get<std::string>(v)); },
       {"lumped_paper", "lumped_consistent", "guyan", "fe", "fe_cursor", "fe_platform",
        "fe_shear"}});
  return r;
}

const std::vector<KeyDef>& registry() {
  static const std::vector<KeyDef> r = make_registry();
  return r;
}

const KeyDef* find_def(const std::string& key) {
  for (const auto& d : registry())
    if (d.key == key) return &d;
  return nullptr;
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] != b[j - 1])});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string format_number(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, res.ptr);
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}

std::string format_value(const Value& v) {
  if (auto d = std::get_if<double>(&v)) return format_number(*d);
  if (auto i = std::get_if<std::int64_t>(&v)) return std::to_string(*i);
  return "\"" + std::get<std::string>(v) + "\"";
}

const char* type_name(const KeyDef& d) {
  switch (d.check) {
    case Check::Count:
      return "an integer >= 1";
    case Check::CountOrAuto:
      return "an integer >= 1 or \"auto\"";
    case Check::Choice:
    case Check::List:
      return "a string";
    default:
      return "a number";
  }
}

std::string allowed(const KeyDef& d) {
  switch (d.check) {
    case Check::Positive:
      return "a positive finite number";
    case Check::PositiveInf:
      return "a positive number, or inf";
    case Check::NonNegative:
      return "a finite number >= 0";
    case Check::Finite:
      return "a finite number";
    case Check::Fraction:
      return "a number strictly between 0 and 1";
    case Check::Poisson:
      return "a number strictly between -1 and 0.5";
    case Check::Count:
      return "an integer from 1 to " + std::to_string(d.max_count);
    case Check::CountOrAuto:
      return "\"auto\" or an integer from 1 to " + std::to_string(d.max_count);
    case Check::Choice: {
      std::string s = "one of";
      for (const auto& c : d.choices) s += " \"" + c + "\"";
      return s;
    }
    case Check::List: {
      std::string s = "two or more of";
      for (const auto& c : d.choices) s += " " + c;
      s += ", comma-separated, each once";
      return s;
    }
  }
  return "";
}

std::string bytes_text(double bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", bytes);
  return buf;
}

[[noreturn]] void reject(const std::string& source, const KeyDef& d, const std::string& given) {
  std::string memory;
  if (d.key == "fe.elements_per_link") {
    const double n = std::strtod(given.c_str(), nullptr);
    memory = "; at " + std::to_string(mesh::kMaxElementsPerMember) +
             " elements a link an FE evaluator takes about " +
             bytes_text(mesh::evaluator_bytes(mesh::kMaxElementsPerMember)) + " bytes";
    if (n > mesh::kMaxElementsPerMember)
      memory += ", at " + given + " about " + bytes_text(mesh::evaluator_bytes(n));
  }
  throw ConfigError(source + ": " + d.key + " = " + given + " is not allowed: expected " +
                    allowed(d) + " (" + d.doc + ")" + memory);
}

void check_value(const std::string& source, const KeyDef& d, const Value& v) {
  const std::string given = format_value(v);
  if (d.check == Check::CountOrAuto && std::holds_alternative<std::string>(v)) {
    if (std::get<std::string>(v) != "auto") reject(source, d, given);
    return;
  }
  if (d.check == Check::Count || d.check == Check::CountOrAuto) {
    const std::int64_t n = std::get<std::int64_t>(v);
    if (n < 1 || n > d.max_count) reject(source, d, given);
    return;
  }
  if (d.check == Check::Choice) {
    const auto& s = std::get<std::string>(v);
    if (std::find(d.choices.begin(), d.choices.end(), s) == d.choices.end())
      reject(source, d, given);
    return;
  }
  if (d.check == Check::List) {
    const auto items = split_list(std::get<std::string>(v));
    std::vector<std::string> seen;
    for (const auto& item : items) {
      if (std::find(d.choices.begin(), d.choices.end(), item) == d.choices.end() ||
          std::find(seen.begin(), seen.end(), item) != seen.end())
        reject(source, d, given);
      seen.push_back(item);
    }
    if (seen.size() < 2) reject(source, d, given);
    return;
  }
  const double x = as_number(v);
  bool ok = false;
  switch (d.check) {
    case Check::Positive:
      ok = std::isfinite(x) && x > 0;
      break;
    case Check::PositiveInf:
      ok = x > 0;
      break;
    case Check::NonNegative:
      ok = std::isfinite(x) && x >= 0;
      break;
    case Check::Finite:
      ok = std::isfinite(x);
      break;
    case Check::Fraction:
      ok = x > 0 && x < 1;
      break;
    case Check::Poisson:
      ok = x > -1 && x < 0.5;
      break;
    default:
      break;
  }
  if (!ok) reject(source, d, given);
}

[[noreturn]] void unknown_key(const std::string& source, const std::string& key) {
  const KeyDef* best = nullptr;
  std::size_t best_d = std::numeric_limits<std::size_t>::max();
  for (const auto& d : registry()) {
    const std::size_t dist = edit_distance(key, d.key);
    if (dist < best_d) best_d = dist, best = &d;
  }
  std::string msg = source + ": unknown key \"" + key + "\"";
  if (best) msg += "; did you mean \"" + best->key + "\"?";
  msg += " (`stiffmap config` lists every key)";
  throw ConfigError(msg);
}

[[noreturn]] void wrong_type(const std::string& source, const KeyDef& d, const std::string& given) {
  throw ConfigError(source + ": " + d.key + " = " + given + " has the wrong type: expected " +
                    type_name(d) + ", " + allowed(d) + " (" + d.doc + ")");
}

Value from_toml(const std::string& source, const KeyDef& d, const toml::node& node) {
  const bool wants_number = d.check != Check::Count && d.check != Check::CountOrAuto &&
                            d.check != Check::Choice && d.check != Check::List;
  std::ostringstream shown;
  node.visit([&](const auto& n) {
    if constexpr (toml::is_table<decltype(n)> || toml::is_array<decltype(n)>)
      shown << (toml::is_array<decltype(n)> ? "an array" : "a table");
    else
      shown << n;
  });
  if (wants_number) {
    if (auto f = node.as_floating_point()) return f->get();
    if (auto i = node.as_integer()) return static_cast<double>(i->get());
  } else if (d.check == Check::Count) {
    if (auto i = node.as_integer()) return i->get();
  } else if (d.check == Check::CountOrAuto) {
    if (auto i = node.as_integer()) return i->get();
    if (auto s = node.as_string()) return s->get();
  } else if (auto s = node.as_string()) {
    return s->get();
  }
  wrong_type(source, d, shown.str());
}

Value from_text(const std::string& source, const KeyDef& d, std::string text) {
  auto trim = [](std::string s) {
    const auto b = s.find_first_not_of(" \t");
    const auto e = s.find_last_not_of(" \t");
    return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
  };
  text = trim(text);
  const auto unquoted = [](std::string t) {
    if (t.size() >= 2 && (t.front() == '"' || t.front() == '\'') && t.back() == t.front())
      t = t.substr(1, t.size() - 2);
    return t;
  };
  if (d.check == Check::Choice || d.check == Check::List) return unquoted(text);
  if (d.check == Check::CountOrAuto && unquoted(text) == "auto") return std::string("auto");
  if (d.check == Check::Count || d.check == Check::CountOrAuto) {
    std::int64_t i = 0;
    auto res = std::from_chars(text.data(), text.data() + text.size(), i);
    if (res.ec != std::errc() || res.ptr != text.data() + text.size())
      wrong_type(source, d, "\"" + text + "\"");
    return i;
  }
  std::string t = text;
  if (t == "inf" || t == "+inf") return std::numeric_limits<double>::infinity();
  if (t == "-inf") return -std::numeric_limits<double>::infinity();
  double x = 0;
  auto res = std::from_chars(t.data(), t.data() + t.size(), x);
  if (res.ec != std::errc() || res.ptr != t.data() + t.size() || t.empty())
    wrong_type(source, d, "\"" + text + "\"");
  return x;
}

void flatten(const toml::table& table, const std::string& prefix,
             std::vector<std::pair<std::string, const toml::node*>>& out) {
  for (const auto& [k, node] : table) {
    const std::string key =
        prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (const auto* sub = node.as_table())
      flatten(*sub, key, out);
    else
      out.emplace_back(key, &node);
  }
}

// fe.element_length_mm may not split the longest member (the cursor at its longest, or a link)
// into more elements than a mesh allows.
void check_element_length(const Config& config, const Settings& s) {
  if (!(s.fe.element_length > 0)) return;
  double longest = s.mech.cursor_max;
  for (int i = 1; i <= 8; ++i) longest = std::max(longest, s.mech.link[i].length);
  const double n = std::ceil(longest / s.fe.element_length);
  if (n <= mesh::kMaxElementsPerMember) return;
  throw ConfigError("fe.element_length_mm = " + format_value(config.get("fe.element_length_mm")) +
                    " splits the longest member (" + format_number(longest * 1e3) +
                    " mm) into more than " + std::to_string(mesh::kMaxElementsPerMember) +
                    " elements (a mesh that would take about " +
                    bytes_text(mesh::evaluator_bytes(n)) + " bytes an FE evaluator, " +
                    bytes_text(mesh::evaluator_bytes(mesh::kMaxElementsPerMember)) +
                    " at the limit): give at least " +
                    format_number(longest * 1e3 / mesh::kMaxElementsPerMember) +
                    " mm, or 0 to use fe.elements_per_link");
}

// A geometry under which no horizontal platform pose closes is rejected up front: every
// command would otherwise report each pose unreachable.
void check_closes_somewhere(const Config& config, const mechanism::Params& p) {
  const mechanism::Model model(p);
  mechanism::Data data;
  const double reach = p.L0 + p.link[1].length + p.link[2].length + p.link[5].length;
  constexpr int n = 80;
  for (int iy = 1; iy <= n; ++iy)
    for (int ix = 0; ix <= n; ++ix) {
      const double x = -reach + 2 * reach * ix / n, y = p.yP + reach * iy / n;
      if (mechanism::workspace_check(model, data, {x, y, 0}) == mechanism::Reason::Reachable)
        return;
    }
  std::string msg =
      "the geometry cannot close anywhere: no pose with the platform horizontal is reachable "
      "with";
  for (const char* k : {"geometry.L0_mm", "links.l1.length_mm", "links.l2.length_mm",
                        "links.l3.length_mm", "links.l4.length_mm", "links.l5.half_length_mm",
                        "links.l7.length_mm", "workspace.cursor_min_mm", "workspace.cursor_max_mm"})
    msg += std::string(" ") + k + " = " + format_value(config.get(k)) + ",";
  msg.back() = ';';
  msg +=
      " lengthen the links (each limb needs |L1 - L2| <= |B1 - O1| <= L1 + L2) or widen the "
      "cursor range";
  throw ConfigError(msg);
}

}  // namespace

Config Config::defaults() {
  Config c;
  for (const auto& d : registry()) c.values_[d.key] = d.value;
  return c;
}

const std::vector<std::string>& Config::keys() {
  static const std::vector<std::string> k = [] {
    std::vector<std::string> v;
    for (const auto& d : registry()) v.push_back(d.key);
    return v;
  }();
  return k;
}

void Config::load_string(const std::string& text, const std::string& source) {
  toml::table table;
  try {
    table = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    std::ostringstream msg;
    msg << source << ":" << e.source().begin.line << ":" << e.source().begin.column
        << ": not valid TOML: " << e.description();
    throw ConfigError(msg.str());
  }
  std::vector<std::pair<std::string, const toml::node*>> entries;
  flatten(table, "", entries);
  std::map<std::string, Value> staged = values_;
  for (const auto& [key, node] : entries) {
    const KeyDef* d = find_def(key);
    if (!d) unknown_key(source, key);
    Value v = from_toml(source, *d, *node);
    check_value(source, *d, v);
    staged[key] = std::move(v);
  }
  values_ = std::move(staged);
}

void Config::load_file(const std::string& path) {
  constexpr std::uint64_t kMaxConfigBytes = 16u << 20;  // far beyond any configuration
  const std::string what = "--config \"" + path + "\": ";
  if (path.empty()) throw ConfigError(what + "no file named; give the path of a TOML file");
  std::string text;
  try {
    text = read_regular_file(path, kMaxConfigBytes);
  } catch (const FileError& e) {
    throw ConfigError(what + e.what() + "; give the path of a TOML file");
  }
  load_string(text, path);
}

void Config::set(const std::string& key, const std::string& value) {
  const std::string source = "--set " + key + "=" + value;
  const KeyDef* d = find_def(key);
  if (!d) unknown_key(source, key);
  Value v = from_text(source, *d, value);
  check_value(source, *d, v);
  values_[key] = std::move(v);
}

void Config::set(const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ConfigError("--set " + assignment + ": expected KEY=VALUE, e.g. --set material.E_GPa=70");
  set(assignment.substr(0, eq), assignment.substr(eq + 1));
}

const Value& Config::get(const std::string& key) const {
  auto it = values_.find(key);
  if (it == values_.end()) throw std::out_of_range("no configuration key " + key);
  return it->second;
}

double Config::number(const std::string& key) const { return as_number(get(key)); }
std::int64_t Config::integer(const std::string& key) const {
  return std::get<std::int64_t>(get(key));
}
const std::string& Config::text(const std::string& key) const {
  return std::get<std::string>(get(key));
}

std::string Config::to_toml() const {
  std::ostringstream out;
  out << "# stiffmap configuration: every key with its effective value.\n"
         "# Units are in the key names; load this file back with --config FILE.\n";
  std::string table;
  for (const auto& d : registry()) {
    const auto dot = d.key.rfind('.');
    const std::string t = d.key.substr(0, dot);
    if (t != table) {
      out << "\n[" << t << "]\n";
      table = t;
    }
    out << d.key.substr(dot + 1) << " = " << format_value(values_.at(d.key)) << "  # " << d.doc
        << "\n";
  }
  return out.str();
}

Settings settings(const Config& config) {
  Settings s;
  s.mech.link[0] = {};
  for (const auto& d : registry()) d.apply(s, config.get(d.key));
  s.mech.cursor.length = 0;
  s.mech.cursor.mass = 0;
  if (!(s.mech.cursor_min < s.mech.cursor_max))
    throw ConfigError(
        "workspace.cursor_min_mm = " + format_value(config.get("workspace.cursor_min_mm")) +
        " must be below workspace.cursor_max_mm = " +
        format_value(config.get("workspace.cursor_max_mm")));
  try {
    mechanism::validate(s.mech);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(std::string("configuration rejected: ") + e.what());
  }
  if (s.mech.link[7].length != s.mech.link[8].length)
    throw ConfigError(
        "links.l7.length_mm = " + format_value(config.get("links.l7.length_mm")) +
        " and links.l8.length_mm = " + format_value(config.get("links.l8.length_mm")) +
        " must be equal: cranks 7 and 8 form a parallelogram");
  check_element_length(config, s);
  check_closes_somewhere(config, s.mech);
  return s;
}

}  // namespace stiffmap::io
