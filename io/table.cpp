#include "io/table.hpp"

#include <charconv>
#include <cmath>
#include <limits>

namespace stiffmap::io {
using namespace stiffmap::compare;
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const ModelKind kModels[] = {ModelKind::Lumped, ModelKind::Fe};
const VariantKind kVariants[] = {VariantKind::Passive, VariantKind::NoPassive};

// Compliance entries in the upper triangle, with their units.
struct Entry {
  int i, j;
  const char* name;
};
const Entry kEntries[] = {{0, 0, "cxx_m_per_N"}, {0, 1, "cxy_m_per_N"}, {1, 1, "cyy_m_per_N"},
                          {0, 2, "cxt_per_N"},   {1, 2, "cyt_per_N"},   {2, 2, "ctt_rad_per_Nm"}};

int lumped_modes(VariantKind v) { return pose_dofs(v); }

bool both(const Selection& s) { return s.model[0] && s.model[1]; }

// Lumped-minus-FE deflection errors, normalised by the FE deflection's size |(dx, dy, L dtheta)|:
// a component that vanishes by symmetry would make a per-component ratio meaningless.
struct DeflectionErrors {
  double dx = kNaN, dy = kNaN, dtheta = kNaN, norm = kNaN;
};

DeflectionErrors deflection_errors(const VariantResult& l, const VariantResult& f, VariantKind v,
                                   double L) {
  DeflectionErrors e;
  if (!l.computed || !f.computed) return e;
  Eigen::Vector3d a = l.deflection, b = f.deflection;
  a(2) *= L;
  b(2) *= L;
  if (v == VariantKind::NoPassive) a(2) = b(2) = 0;
  const double ref = b.norm();
  if (!(ref > 0)) return e;
  e.dx = (a(0) - b(0)) / ref;
  e.dy = (a(1) - b(1)) / ref;
  if (v == VariantKind::Passive) e.dtheta = (a(2) - b(2)) / ref;
  e.norm = (a - b).norm() / ref;
  return e;
}

void cell(std::string& row, double v) {
  row += ',';
  row += format_double(v);
}

}  // namespace

std::string format_double(double v) {
  if (std::isnan(v)) return "";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[32];
  auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

std::vector<std::string> result_columns(const TableLayout& t) {
  std::vector<std::string> c = {"x_mm", "y_mm", "reachable", "reason"};
  for (auto m : kModels) {
    if (!t.selection.model[static_cast<int>(m)]) continue;
    for (auto v : kVariants) {
      if (!t.selection.variant[static_cast<int>(v)]) continue;
      const std::string p = std::string(name(m)) + "_" + name(v) + "_";
      c.push_back(p + "dx_m");
      c.push_back(p + "dy_m");
      if (v == VariantKind::Passive) c.push_back(p + "dtheta_rad");
      for (const auto& e : kEntries)
        if (e.j < pose_dofs(v)) c.push_back(p + e.name);
      const int nf = m == ModelKind::Lumped ? lumped_modes(v) : t.fe_modes;
      for (int i = 1; i <= nf; ++i) c.push_back(p + "f" + std::to_string(i) + "_hz");
      if (m == ModelKind::Lumped && v == VariantKind::Passive) c.push_back(p + "k7_Nm_per_rad");
      if (m == ModelKind::Fe) {
        for (int i = 1; i <= lumped_modes(v); ++i) {
          c.push_back(p + "match" + std::to_string(i));
          c.push_back(p + "mac" + std::to_string(i));
        }
        for (int i = 1; i <= t.fe_modes; ++i) c.push_back(p + "share" + std::to_string(i));
        c.push_back(p + "dofs");
        c.push_back(p + "elements");
      }
    }
  }
  if (both(t.selection)) {
    for (auto v : kVariants) {
      if (!t.selection.variant[static_cast<int>(v)]) continue;
      const std::string p = std::string("err_") + name(v) + "_";
      c.push_back(p + "dx_rel");
      c.push_back(p + "dy_rel");
      if (v == VariantKind::Passive) c.push_back(p + "dtheta_rel");
      c.push_back(p + "deflection_rel");
      for (int i = 1; i <= lumped_modes(v); ++i) c.push_back(p + "f" + std::to_string(i) + "_rel");
      c.push_back(p + "f1_lowest_rel");
    }
  }
  c.push_back("note");
  return c;
}

std::string result_row(const TableLayout& t, const PoseResult& p) {
  std::string row = format_double(p.x_mm) + "," + format_double(p.y_mm);
  const bool reachable = p.reason == mechanism::Reason::Reachable;
  row += reachable ? ",1," : ",0,";
  row += mechanism::to_key(p.reason);
  std::string note;
  for (auto m : kModels) {
    if (!t.selection.model[static_cast<int>(m)]) continue;
    for (auto v : kVariants) {
      if (!t.selection.variant[static_cast<int>(v)]) continue;
      const VariantResult& r = p.at(m, v);
      const bool ok = r.computed;
      if (!r.error.empty())
        note += std::string(note.empty() ? "" : "; ") + name(m) + " " + name(v) + ": " + r.error;
      auto val = [&](double x) { cell(row, ok ? x : kNaN); };
      val(r.deflection(0));
      val(r.deflection(1));
      if (v == VariantKind::Passive) val(r.deflection(2));
      for (const auto& e : kEntries)
        if (e.j < pose_dofs(v)) val(r.compliance(e.i, e.j));
      const int nf = m == ModelKind::Lumped ? lumped_modes(v) : t.fe_modes;
      for (int i = 0; i < nf; ++i)
        val(i < static_cast<int>(r.frequencies_hz.size()) ? r.frequencies_hz[i] : kNaN);
      if (m == ModelKind::Lumped && v == VariantKind::Passive) val(r.k7);
      if (m == ModelKind::Fe) {
        for (int i = 0; i < lumped_modes(v); ++i) {
          const bool has =
              i < static_cast<int>(r.matched_to_lumped.size()) && r.matched_to_lumped[i] >= 0;
          val(has ? r.matched_to_lumped[i] + 1 : kNaN);
          val(has ? r.mac[i] : kNaN);
        }
        for (int i = 0; i < t.fe_modes; ++i)
          val(i < static_cast<int>(r.platform_share.size()) ? r.platform_share[i] : kNaN);
        val(r.dofs);
        val(r.elements);
      }
    }
  }
  if (both(t.selection)) {
    for (auto v : kVariants) {
      if (!t.selection.variant[static_cast<int>(v)]) continue;
      const auto& l = p.at(ModelKind::Lumped, v);
      const auto& f = p.at(ModelKind::Fe, v);
      const auto e = deflection_errors(l, f, v, t.error_length);
      cell(row, e.dx);
      cell(row, e.dy);
      if (v == VariantKind::Passive) cell(row, e.dtheta);
      cell(row, e.norm);
      const bool ok = l.computed && f.computed;
      for (int i = 0; i < lumped_modes(v); ++i) {
        double err = kNaN;
        if (ok && i < static_cast<int>(f.matched_to_lumped.size())) {
          const int j = f.matched_to_lumped[i];
          if (j >= 0 && j < static_cast<int>(f.frequencies_hz.size()))
            err = relative(l.frequencies_hz[i], f.frequencies_hz[j]);
        }
        cell(row, err);
      }
      cell(row, ok && !f.frequencies_hz.empty() ? relative(l.frequencies_hz[0], f.frequencies_hz[0])
                                                : kNaN);
    }
  }
  for (char& ch : note)
    if (ch == ',' || ch == '\n' || ch == '"') ch = ch == ',' ? ';' : ' ';
  row += ',';
  row += note;
  return row;
}

std::vector<std::string> timing_columns(const TableLayout& t) {
  std::vector<std::string> c = {"x_mm", "y_mm", "ik_us"};
  for (auto v : kVariants) {
    if (!t.selection.variant[static_cast<int>(v)]) continue;
    const std::string vn = name(v);
    if (t.selection.model[0]) c.push_back("lumped_" + vn + "_us");
    if (t.selection.model[1]) {
      c.push_back("fe_" + vn + "_us");
      for (const char* s : {"mesh", "assemble", "factor", "static", "eigen"})
        c.push_back("fe_" + vn + "_" + s + "_us");
    }
  }
  return c;
}

std::string timing_row(const TableLayout& t, const PoseResult& p, double ik_seconds) {
  std::string row = format_double(p.x_mm) + "," + format_double(p.y_mm);
  const bool reachable = p.reason == mechanism::Reason::Reachable;
  cell(row, ik_seconds * 1e6);
  for (auto v : kVariants) {
    if (!t.selection.variant[static_cast<int>(v)]) continue;
    if (t.selection.model[0]) {
      const auto& r = p.at(ModelKind::Lumped, v);
      cell(row, reachable && r.computed ? r.seconds * 1e6 : kNaN);
    }
    if (t.selection.model[1]) {
      const auto& r = p.at(ModelKind::Fe, v);
      const bool ok = reachable && r.computed;
      cell(row, ok ? r.seconds * 1e6 : kNaN);
      for (double s :
           {r.stages.mesh, r.stages.assemble, r.stages.factor, r.stages.statics, r.stages.eigen})
        cell(row, ok ? s * 1e6 : kNaN);
    }
  }
  return row;
}

std::string csv_header(const std::vector<std::string>& columns) {
  std::string h;
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (i) h += ',';
    h += columns[i];
  }
  return h;
}

int CsvTable::column(const std::string& name) const {
  for (std::size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == name) return static_cast<int>(i);
  return -1;
}

double CsvTable::number(std::size_t row, int col) const {
  if (col < 0 || row >= rows.size() || col >= static_cast<int>(rows[row].size())) return kNaN;
  const std::string& s = rows[row][col];
  if (s.empty()) return kNaN;
  if (s == "inf") return std::numeric_limits<double>::infinity();
  if (s == "-inf") return -std::numeric_limits<double>::infinity();
  double v = kNaN;
  auto res = std::from_chars(s.data(), s.data() + s.size(), v);
  return res.ec == std::errc() && res.ptr == s.data() + s.size() ? v : kNaN;
}

CsvTable parse_csv(const std::string& text) {
  CsvTable t;
  std::size_t pos = 0;
  bool header = true;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    const std::string line = text.substr(pos, end - pos);
    pos = end + 1;
    if (line.empty()) continue;
    std::vector<std::string> cells;
    std::size_t a = 0;
    while (true) {
      const std::size_t b = line.find(',', a);
      cells.push_back(line.substr(a, b == std::string::npos ? std::string::npos : b - a));
      if (b == std::string::npos) break;
      a = b + 1;
    }
    if (header) {
      t.columns = std::move(cells);
      header = false;
    } else {
      t.rows.push_back(std::move(cells));
    }
  }
  return t;
}

}  // namespace stiffmap::io
