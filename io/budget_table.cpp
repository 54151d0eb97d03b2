#include "io/budget_table.hpp"

#include <cmath>
#include <limits>

#include "io/column_io.hpp"
#include "io/csv.hpp"
#include "mechanism/reason.hpp"

namespace stiffmap::io {
namespace {

using compare::BudgetRecord;
using compare::RungResult;
using mechanism::Variant;
using Col = Column<BudgetRecord>;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool is_fe(compare::Rung r) {
  return r != compare::Rung::LumpedPaper && r != compare::Rung::LumpedConsistent;
}

Col value(std::string name, std::string unit, std::function<double(const BudgetRecord&)> get,
          std::function<void(BudgetRecord&, double)> set) {
  Col c;
  c.name = std::move(name);
  c.unit = std::move(unit);
  c.get = std::move(get);
  c.set = std::move(set);
  return c;
}

std::string note_of(const BudgetRecord& b) {
  std::string note;
  for (std::size_t k = 0; k < b.rungs.size(); ++k)
    for (Variant v : compare::kVariants) {
      const RungResult& r = b.rungs[k][static_cast<int>(v)];
      if (r.error.empty()) continue;
      note += std::string(note.empty() ? "" : "; ") + compare::rung_key(b.ladder[k]) + " " +
              compare::name(v) + ": " + r.error;
    }
  for (char& ch : note)
    if (ch == ',' || ch == '\n' || ch == '"') ch = ch == ',' ? ';' : ' ';
  return note;
}

}  // namespace

BudgetTable::BudgetTable(std::vector<compare::Rung> ladder) : ladder_(std::move(ladder)) {
  auto& c = columns_;
  append_pose_columns(c);

  for (Variant v : compare::kVariants) {
    const int vi = static_cast<int>(v), n = compare::pose_dofs(v);
    for (std::size_t k = 0; k < ladder_.size(); ++k) {
      const std::string p =
          std::string(compare::rung_key(ladder_[k])) + "_" + compare::name(v) + "_";
      const auto R = [k, vi](BudgetRecord& b) -> RungResult& { return b.rungs[k][vi]; };
      const auto C = [k, vi](const BudgetRecord& b) -> const RungResult& { return b.rungs[k][vi]; };
      const auto ok = [C](const BudgetRecord& b, double x) { return C(b).computed ? x : kNaN; };
      const char* dn[3] = {"dx_m", "dy_m", "dtheta_rad"};
      const char* du[3] = {"m", "m", "rad"};
      for (int i = 0; i < n; ++i)
        c.push_back(value(
            p + dn[i], du[i], [=](const BudgetRecord& b) { return ok(b, C(b).deflection(i)); },
            [=](BudgetRecord& b, double x) { R(b).deflection(i) = x; }));
      const char* cn[3][3] = {{"cxx_m_per_N", "cxy_m_per_N", "cxt_per_N"},
                              {"", "cyy_m_per_N", "cyt_per_N"},
                              {"", "", "ctt_rad_per_Nm"}};
      const char* cu[3][3] = {{"m/N", "m/N", "rad/N"}, {"", "m/N", "rad/N"}, {"", "", "rad/(N m)"}};
      for (int j = 0; j < n; ++j)
        for (int i = 0; i <= j; ++i)
          c.push_back(value(
              p + cn[i][j], cu[i][j],
              [=](const BudgetRecord& b) { return ok(b, C(b).compliance(i, j)); },
              [=](BudgetRecord& b, double x) {
                R(b).compliance(i, j) = R(b).compliance(j, i) = x;
              }));
      for (int i = 0; i < n; ++i)
        c.push_back(value(
            p + "f" + std::to_string(i + 1) + "_hz", "Hz",
            [=](const BudgetRecord& b) {
              const auto& f = C(b).frequencies_hz;
              return C(b).computed && i < static_cast<int>(f.size())
                         ? f[static_cast<std::size_t>(i)]
                         : kNaN;
            },
            [=](BudgetRecord& b, double x) {
              auto& f = R(b).frequencies_hz;
              if (f.size() < static_cast<std::size_t>(n))
                f.resize(static_cast<std::size_t>(n), kNaN);
              f[static_cast<std::size_t>(i)] = x;
            }));
      if (is_fe(ladder_[k]))
        c.push_back(value(
            p + "certified", "1",
            [=](const BudgetRecord& b) {
              return C(b).computed ? (C(b).certified ? 1.0 : 0.0) : kNaN;
            },
            [=](BudgetRecord& b, double x) { R(b).certified = !(x == 0); }));
    }
  }
  for (Variant v : compare::kVariants)
    for (std::size_t k = 1; k < ladder_.size(); ++k)
      for (const auto& q : compare::budget_quantities(v))
        c.push_back(computed_column<BudgetRecord>(
            std::string("delta_") + compare::rung_key(ladder_[k]) + "_" + compare::name(v) + "_" +
                q + "_rel",
            "1", ColumnKind::Error,
            [=](const BudgetRecord& b) { return compare::budget_delta(b, k, v, q); }));
  Col note;
  note.name = "note";
  note.kind = ColumnKind::Text;
  note.text = note_of;
  // Which rung failed is known from its empty cells; the note keeps why.
  note.set_text = [](BudgetRecord&, const std::string&) {};
  c.push_back(note);
}

std::string BudgetTable::header() const {
  std::vector<std::string> names;
  for (const auto& c : columns_) names.push_back(c.name);
  return csv_header(names);
}

std::string BudgetTable::row(const BudgetRecord& b) const { return row_text(columns_, b); }

BudgetRecord BudgetTable::read(const std::vector<std::string>& cells, const std::string& file,
                               std::size_t line) const {
  check_cells(file, line, cells.size(), columns_.size());
  BudgetRecord b;
  b.ladder = ladder_;
  b.rungs.resize(ladder_.size());
  try {
    read_cells(columns_, cells, 0, b, file, line);
  } catch (const ReadError& e) {
    const std::string what = e.what();
    if (what.rfind(file, 0) == 0) throw;
    throw ReadError(file + " line " + std::to_string(line) + ": " + what);
  }
  const bool reachable = b.reason == mechanism::Reason::Reachable;
  const std::string note = cells.back();
  for (std::size_t k = 0; k < ladder_.size(); ++k)
    for (Variant v : compare::kVariants) {
      RungResult& r = b.rungs[k][static_cast<int>(v)];
      r.computed = reachable && !std::isnan(r.deflection(0));
      if (!r.computed) {
        r.frequencies_hz.clear();
        if (reachable) r.error = note.empty() ? "not computed" : note;
      }
    }
  check_derived(columns_, cells, b, file, line);
  return b;
}

}  // namespace stiffmap::io
