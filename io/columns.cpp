#include "io/columns.hpp"

#include <cmath>
#include <limits>

#include "compare/errors.hpp"
#include "compare/parts.hpp"
#include "io/column_io.hpp"
#include "io/csv.hpp"
#include "mechanism/reason.hpp"

namespace stiffmap::io {
namespace {

using compare::kModels;
using compare::kVariants;
using compare::ModelKind;
using compare::PoseRecord;
using compare::PoseTiming;
using compare::Variant;
using compare::VariantResult;
using Col = Column<PoseRecord>;
using TCol = Column<PoseTiming>;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A count or an index read back: an edited cell may hold any number, which must not reach an int.
int whole(double x, const std::string& column) {
  if (!(x >= 0 && x <= std::numeric_limits<int>::max() && x == std::floor(x)))
    throw ReadError("column " + column + ": \"" + format_double(x) +
                    "\" is not a whole number from 0 to " +
                    std::to_string(std::numeric_limits<int>::max()));
  return static_cast<int>(x);
}
const char* const kStages[] = {"mesh", "assemble", "factor", "static", "eigen"};

// Compliance entries in the upper triangle, with their units.
struct Entry {
  int i, j;
  const char* name;
  const char* unit;
};
const Entry kEntries[] = {{0, 0, "cxx_m_per_N", "m/N"}, {0, 1, "cxy_m_per_N", "m/N"},
                          {1, 1, "cyy_m_per_N", "m/N"}, {0, 2, "cxt_per_N", "rad/N"},
                          {1, 2, "cyt_per_N", "rad/N"}, {2, 2, "ctt_rad_per_Nm", "rad/(N m)"}};

template <class T>
void grow(std::vector<T>& v, std::size_t n, T fill) {
  if (v.size() < n) v.resize(n, fill);
}

Col value(std::string name, std::string unit, std::function<double(const PoseRecord&)> get,
          std::function<void(PoseRecord&, double)> set) {
  Col c;
  c.name = std::move(name);
  c.unit = std::move(unit);
  c.get = std::move(get);
  c.set = std::move(set);
  return c;
}

Col derived(std::string name, std::string unit, ColumnKind kind,
            std::function<double(const PoseRecord&)> get) {
  return computed_column<PoseRecord>(std::move(name), std::move(unit), kind, std::move(get));
}

// Lumped and FE results of one variant: the value columns. A result that is not computed
// writes every cell empty.
void result_columns(std::vector<Col>& c, ModelKind m, Variant v, int fe_modes) {
  const std::string p = std::string(compare::name(m)) + "_" + compare::name(v) + "_";
  const int mi = static_cast<int>(m), vi = static_cast<int>(v);
  const int n = compare::pose_dofs(v);
  const auto R = [mi, vi](PoseRecord& r) -> VariantResult& { return r.r[mi][vi]; };
  const auto C = [mi, vi](const PoseRecord& r) -> const VariantResult& { return r.r[mi][vi]; };
  const auto ok = [C](const PoseRecord& r, double x) { return C(r).computed ? x : kNaN; };
  const char* dnames[3] = {"dx_m", "dy_m", "dtheta_rad"};
  const char* dunits[3] = {"m", "m", "rad"};
  for (int k = 0; k < n; ++k)
    c.push_back(value(
        p + dnames[k], dunits[k], [=](const PoseRecord& r) { return ok(r, C(r).deflection(k)); },
        [=](PoseRecord& r, double x) { R(r).deflection(k) = x; }));
  for (const auto& e : kEntries) {
    if (e.j >= n) continue;
    const int i = e.i, j = e.j;
    c.push_back(value(
        p + e.name, e.unit, [=](const PoseRecord& r) { return ok(r, C(r).compliance(i, j)); },
        [=](PoseRecord& r, double x) { R(r).compliance(i, j) = R(r).compliance(j, i) = x; }));
  }
  const int nf = m == ModelKind::Lumped ? n : fe_modes;
  for (int i = 0; i < nf; ++i)
    c.push_back(value(
        p + "f" + std::to_string(i + 1) + "_hz", "Hz",
        [=](const PoseRecord& r) {
          const auto& f = C(r).frequencies_hz;
          return ok(r, i < static_cast<int>(f.size()) ? f[i] : kNaN);
        },
        [=](PoseRecord& r, double x) {
          grow(R(r).frequencies_hz, static_cast<std::size_t>(i) + 1, kNaN);
          R(r).frequencies_hz[i] = x;
        }));
  if (m == ModelKind::Lumped && v == Variant::Passive)
    c.push_back(value(
        p + "k7_Nm_per_rad", "N m/rad", [=](const PoseRecord& r) { return ok(r, C(r).k7); },
        [=](PoseRecord& r, double x) { R(r).k7 = x; }));
  if (m != ModelKind::Fe) return;
  for (int i = 0; i < n; ++i) {
    const auto has = [=](const PoseRecord& r) {
      const auto& mt = C(r).matched_to_lumped;
      return i < static_cast<int>(mt.size()) && mt[i] >= 0;
    };
    c.push_back(value(
        p + "match" + std::to_string(i + 1), "1",
        [=](const PoseRecord& r) { return ok(r, has(r) ? C(r).matched_to_lumped[i] + 1 : kNaN); },
        [=](PoseRecord& r, double x) {
          grow(R(r).matched_to_lumped, static_cast<std::size_t>(n), -1);
          R(r).matched_to_lumped[i] =
              std::isnan(x) ? -1 : whole(x, p + "match" + std::to_string(i + 1)) - 1;
        }));
    c.push_back(value(
        p + "mac" + std::to_string(i + 1), "1",
        [=](const PoseRecord& r) { return ok(r, has(r) ? C(r).mac[i] : kNaN); },
        [=](PoseRecord& r, double x) {
          grow(R(r).mac, static_cast<std::size_t>(n), 0.0);
          R(r).mac[i] = std::isnan(x) ? 0.0 : x;
        }));
  }
  for (int i = 0; i < fe_modes; ++i)
    c.push_back(value(
        p + "share" + std::to_string(i + 1), "1",
        [=](const PoseRecord& r) {
          const auto& s = C(r).platform_share;
          return ok(r, i < static_cast<int>(s.size()) ? s[i] : kNaN);
        },
        [=](PoseRecord& r, double x) {
          grow(R(r).platform_share, static_cast<std::size_t>(i) + 1, kNaN);
          R(r).platform_share[i] = x;
        }));
  c.push_back(value(
      p + "dofs", "1", [=](const PoseRecord& r) { return ok(r, C(r).dofs); },
      [=](PoseRecord& r, double x) { R(r).dofs = std::isnan(x) ? 0 : whole(x, p + "dofs"); }));
  c.push_back(value(
      p + "elements", "1", [=](const PoseRecord& r) { return ok(r, C(r).elements); },
      [=](PoseRecord& r, double x) {
        R(r).elements = std::isnan(x) ? 0 : whole(x, p + "elements");
      }));
  c.push_back(value(
      p + "certified", "1", [=](const PoseRecord& r) { return ok(r, C(r).certified ? 1 : 0); },
      [=](PoseRecord& r, double x) { R(r).certified = x == 1; }));
  c.push_back(value(
      p + "modes_below", "1",
      [=](const PoseRecord& r) { return ok(r, C(r).modes_below >= 0 ? C(r).modes_below : kNaN); },
      [=](PoseRecord& r, double x) {
        R(r).modes_below = std::isnan(x) ? -1 : whole(x, p + "modes_below");
      }));
}

// Which part of the mechanism each FE mode moves (compare/parts.hpp), and the lowest mode's
// identity along a grid line.
void part_columns(std::vector<Col>& c, Variant v, int fe_modes) {
  const std::string p = std::string("fe_") + compare::name(v) + "_";
  const int vi = static_cast<int>(v);
  const auto R = [vi](PoseRecord& r) -> VariantResult& { return r.r[1][vi]; };
  const auto C = [vi](const PoseRecord& r) -> const VariantResult& { return r.r[1][vi]; };
  const auto key = [](int part) { return part >= 0 ? std::string(compare::part_key(part)) : ""; };
  const auto part_of_key = [](const std::string& t) {
    for (int k = 0; k < compare::kPartCount; ++k)
      if (t == compare::part_key(k)) return k;
    if (!t.empty()) throw ReadError("\"" + t + "\" is not a part key");
    return -1;
  };
  for (int i = 0; i < fe_modes; ++i) {
    const std::string m = p + "mode" + std::to_string(i + 1) + "_";
    Col part;
    part.name = m + "part";
    part.kind = ColumnKind::Text;
    part.text = [=](const PoseRecord& r) {
      const auto& mp = C(r).mode_part;
      return C(r).computed && i < static_cast<int>(mp.size()) ? key(mp[i]) : "";
    };
    part.set_text = [=](PoseRecord& r, const std::string& t) {
      grow(R(r).mode_part, static_cast<std::size_t>(i) + 1, -1);
      R(r).mode_part[i] = part_of_key(t);
    };
    c.push_back(std::move(part));
    c.push_back(value(
        m + "part_share", "1",
        [=](const PoseRecord& r) {
          const auto& s = C(r).mode_part_share;
          return C(r).computed && i < static_cast<int>(s.size()) ? s[i] : kNaN;
        },
        [=](PoseRecord& r, double x) {
          grow(R(r).mode_part_share, static_cast<std::size_t>(i) + 1, kNaN);
          R(r).mode_part_share[i] = x;
        }));
  }
  Col lowest;
  lowest.name = p + "lowest_part";
  lowest.kind = ColumnKind::Derived;
  lowest.text = [=](const PoseRecord& r) {
    const auto& mp = C(r).mode_part;
    return C(r).computed && !mp.empty() ? key(mp[0]) : "";
  };
  c.push_back(std::move(lowest));
  c.push_back(value(
      p + "lowest_changed", "1",
      [=](const PoseRecord& r) { return C(r).computed ? C(r).lowest_changed : kNaN; },
      [=](PoseRecord& r, double x) { R(r).lowest_changed = x; }));
}

// The FE's estimated discretisation error (Selection::fe_error), per mode and for the deflection.
void disc_columns(std::vector<Col>& c, Variant v, int fe_modes) {
  const std::string p = std::string("fe_") + compare::name(v) + "_";
  const int vi = static_cast<int>(v);
  const auto R = [vi](PoseRecord& r) -> VariantResult& { return r.r[1][vi]; };
  const auto C = [vi](const PoseRecord& r) -> const VariantResult& { return r.r[1][vi]; };
  for (int i = 0; i < fe_modes; ++i) {
    Col col = value(
        p + "f" + std::to_string(i + 1) + "_disc_rel", "1",
        [=](const PoseRecord& r) {
          const auto& e = C(r).frequency_disc_rel;
          return C(r).computed && i < static_cast<int>(e.size()) ? e[i] : kNaN;
        },
        [=](PoseRecord& r, double x) {
          grow(R(r).frequency_disc_rel, static_cast<std::size_t>(i) + 1, kNaN);
          R(r).frequency_disc_rel[i] = x;
        });
    col.kind = ColumnKind::Estimate;
    c.push_back(std::move(col));
  }
  Col d = value(
      p + "deflection_disc_rel", "1",
      [=](const PoseRecord& r) { return C(r).computed ? C(r).deflection_disc_rel : kNaN; },
      [=](PoseRecord& r, double x) { R(r).deflection_disc_rel = x; });
  d.kind = ColumnKind::Estimate;
  c.push_back(std::move(d));
}

void error_columns(std::vector<Col>& c, Variant v, double L) {
  const std::string p = std::string("err_") + compare::name(v) + "_";
  const int n = compare::pose_dofs(v);
  const auto d = [v, L](const PoseRecord& r) { return compare::deflection_errors(r, v, L); };
  c.push_back(
      derived(p + "dx_rel", "1", ColumnKind::Error, [=](const PoseRecord& r) { return d(r).dx; }));
  c.push_back(
      derived(p + "dy_rel", "1", ColumnKind::Error, [=](const PoseRecord& r) { return d(r).dy; }));
  if (v == Variant::Passive)
    c.push_back(derived(p + "dtheta_rel", "1", ColumnKind::Error,
                        [=](const PoseRecord& r) { return d(r).dtheta; }));
  c.push_back(derived(p + "deflection_rel", "1", ColumnKind::Error,
                      [=](const PoseRecord& r) { return d(r).norm; }));
  for (int i = 0; i < n; ++i)
    c.push_back(derived(p + "f" + std::to_string(i + 1) + "_rel", "1", ColumnKind::Error,
                        [=](const PoseRecord& r) { return compare::frequency_error(r, v, i); }));
  c.push_back(derived(p + "f1_lowest_rel", "1", ColumnKind::Error,
                      [=](const PoseRecord& r) { return compare::lowest_frequency_error(r, v); }));
}

std::string note_of(const compare::Selection& s, const PoseRecord& p) {
  std::string note;
  for (auto m : kModels)
    for (auto v : kVariants) {
      const VariantResult& r = p.at(m, v);
      if (!s.has(m, v) || r.error.empty()) continue;
      note += std::string(note.empty() ? "" : "; ") + compare::name(m) + " " + compare::name(v) +
              ": " + r.error;
    }
  for (char& ch : note)
    if (ch == ',' || ch == '\n' || ch == '"') ch = ch == ',' ? ';' : ' ';
  return note;
}

// The inverse of note_of, up to its character replacements (which a rewrite repeats).
void read_note(PoseRecord& p, const std::string& note) {
  struct Prefix {
    std::string text;
    ModelKind m;
    Variant v;
  };
  std::vector<Prefix> prefixes;
  for (auto m : kModels)
    for (auto v : kVariants)
      prefixes.push_back({std::string(compare::name(m)) + " " + compare::name(v) + ": ", m, v});
  const auto prefix_at = [&](std::size_t pos) -> const Prefix* {
    for (const auto& pr : prefixes)
      if (note.compare(pos, pr.text.size(), pr.text) == 0) return &pr;
    return nullptr;
  };
  std::size_t pos = 0;
  while (pos < note.size()) {
    const Prefix* pr = prefix_at(pos);
    if (!pr) return;
    std::size_t end = pos + pr->text.size();
    while (end < note.size() && !(note.compare(end, 2, "; ") == 0 && prefix_at(end + 2))) ++end;
    p.at(pr->m, pr->v).error = note.substr(pos + pr->text.size(), end - pos - pr->text.size());
    pos = end + 2;
  }
}

}  // namespace

MapTable::MapTable(const compare::Selection& s, int fe_modes, double L) : selection_(s) {
  auto& c = columns_;
  append_pose_columns(c);
  for (auto m : kModels)
    for (auto v : kVariants)
      if (s.has(m, v)) {
        result_columns(c, m, v, fe_modes);
        if (m == ModelKind::Fe) part_columns(c, v, fe_modes);
        if (m == ModelKind::Fe && s.fe_error) disc_columns(c, v, fe_modes);
      }
  if (s.lumped && s.fe)
    for (auto v : kVariants)
      if (s.has(v)) error_columns(c, v, L);
  Col note;
  note.name = "note";
  note.kind = ColumnKind::Text;
  note.text = [s](const PoseRecord& r) { return note_of(s, r); };
  note.set_text = read_note;
  c.push_back(note);
}

std::vector<std::string> MapTable::names() const {
  std::vector<std::string> n;
  for (const auto& c : columns_) n.push_back(c.name);
  return n;
}

std::string MapTable::header() const { return csv_header(names()); }

std::string MapTable::row(const PoseRecord& p) const { return row_text(columns_, p); }

PoseRecord MapTable::read(const std::vector<std::string>& cells, const std::string& file,
                          std::size_t line) const {
  check_cells(file, line, cells.size(), columns_.size());
  PoseRecord r;
  try {
    read_cells(columns_, cells, 0, r, file, line);
  } catch (const ReadError& e) {
    const std::string what = e.what();
    if (what.rfind(file, 0) == 0) throw;
    throw ReadError(file + " line " + std::to_string(line) + ": " + what);
  }
  const bool reachable = r.reason == mechanism::Reason::Reachable;
  for (auto m : kModels)
    for (auto v : kVariants) {
      if (!selection_.has(m, v)) continue;
      VariantResult& res = r.at(m, v);
      res.computed = reachable && res.error.empty() && !std::isnan(res.deflection(0));
      for (auto* f : {&res.frequencies_hz, &res.platform_share})
        while (!f->empty() && std::isnan(f->back())) f->pop_back();
    }
  check_derived(columns_, cells, r, file, line);
  return r;
}

TimingTable::TimingTable(const compare::Selection& s) {
  auto t = [&](std::string name, auto ref) {
    TCol c;
    c.name = std::move(name);
    c.unit = "µs";
    c.kind = ColumnKind::Timing;
    c.get = [ref](const PoseTiming& p) { return ref(const_cast<PoseTiming&>(p)); };
    c.set = [ref](PoseTiming& p, double x) { ref(p) = x; };
    columns_.push_back(std::move(c));
  };
  t("ik_us", [](PoseTiming& p) -> double& { return p.ik_us; });
  for (auto v : kVariants) {
    const int vi = static_cast<int>(v);
    if (!s.has(v)) continue;
    const std::string vn = compare::name(v);
    if (s.lumped)
      t("lumped_" + vn + "_us", [vi](PoseTiming& p) -> double& { return p.lumped_us[vi]; });
    if (s.fe) {
      t("fe_" + vn + "_us", [vi](PoseTiming& p) -> double& { return p.fe_us[vi]; });
      for (int k = 0; k < 5; ++k)
        t("fe_" + vn + "_" + kStages[k] + "_us",
          [vi, k](PoseTiming& p) -> double& { return p.stage_us[vi][k]; });
      if (s.fe_error)
        t("fe_" + vn + "_disc_us", [vi](PoseTiming& p) -> double& { return p.disc_us[vi]; });
    }
  }
}

std::string TimingTable::header() const {
  std::vector<std::string> n = {"x_mm", "y_mm"};
  for (const auto& c : columns_) n.push_back(c.name);
  return csv_header(n);
}

std::string TimingTable::row(double x_mm, double y_mm, const PoseTiming& t) const {
  std::string row = format_double(x_mm);
  row += ',';
  row += format_double(y_mm);
  for (const auto& c : columns_) {
    row += ',';
    row += format_double(c.get(t));
  }
  return row;
}

PoseTiming TimingTable::read(const std::vector<std::string>& cells, const std::string& file,
                             std::size_t line) const {
  check_cells(file, line, cells.size(), columns_.size() + 2);
  PoseTiming t;
  read_cells(columns_, cells, 2, t, file, line);
  return t;
}

}  // namespace stiffmap::io
