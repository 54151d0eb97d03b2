#include "io/summary.hpp"

#include <Spectra/Util/Version.h>
#include <omp.h>
#include <sys/utsname.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>

#include "compare/stats.hpp"
#include "io/columns.hpp"
#include "io/csv.hpp"
#include "io/csv_reader.hpp"

namespace stiffmap::io {
namespace {

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) {
      const auto c = line.find(':');
      return c == std::string::npos ? line : line.substr(c + 2);
    }
  return "unknown";
}

}  // namespace

nlohmann::json json_number(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

nlohmann::json environment(int threads) {
  nlohmann::json e;
  e["stiffmap"] = "0.1.0";
  e["compiler"] = std::string("g++ ") + __VERSION__;
  e["eigen"] = std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) +
               "." + std::to_string(EIGEN_MINOR_VERSION);
  e["spectra"] = std::to_string(SPECTRA_MAJOR_VERSION) + "." +
                 std::to_string(SPECTRA_MINOR_VERSION) + "." +
                 std::to_string(SPECTRA_PATCH_VERSION);
  e["openmp"] = _OPENMP;
  utsname u{};
  if (::uname(&u) == 0) {
    e["machine"] = {{"system", std::string(u.sysname) + " " + u.release},
                    {"arch", u.machine},
                    {"host", u.nodename}};
  }
  e["cpu"] = cpu_model();
  e["cores"] = omp_get_num_procs();
  e["threads"] = threads;
  return e;
}

nlohmann::json grid_json(const compare::Grid& g, const std::string& spec) {
  return {{"spec", spec},
          {"nx", g.x_mm.size()},
          {"ny", g.y_mm.size()},
          {"x_mm", g.x_mm},
          {"y_mm", g.y_mm}};
}

compare::Grid grid_of_json(const nlohmann::json& j, const std::string& file) {
  compare::Grid g;
  g.x_mm = j.at("x_mm").get<std::vector<double>>();
  g.y_mm = j.at("y_mm").get<std::vector<double>>();
  const auto nx = j.at("nx").get<std::uint64_t>(), ny = j.at("ny").get<std::uint64_t>();
  if (g.x_mm.empty() || g.y_mm.empty())
    throw ReadError(file + ": the grid is empty: the file was damaged");
  if (nx != g.x_mm.size() || ny != g.y_mm.size())
    throw ReadError(file + ": its grid says " + std::to_string(nx) + " x " + std::to_string(ny) +
                    " points but lists " + std::to_string(g.x_mm.size()) + " x values and " +
                    std::to_string(g.y_mm.size()) + " y values: the file was damaged or edited");
  if (nx > 1000000 || ny > 1000000 || static_cast<double>(nx) * static_cast<double>(ny) > 1e8)
    throw ReadError(
        file + ": its grid of " + std::to_string(nx) + " x " + std::to_string(ny) +
        " points is beyond any map's (10^6 an axis, 10^8 in all): the file was damaged");
  for (const auto* axis : {&g.x_mm, &g.y_mm})
    for (std::size_t i = 0; i < axis->size(); ++i)
      if (!std::isfinite((*axis)[i]) || (i > 0 && !((*axis)[i] > (*axis)[i - 1])))
        throw ReadError(file + ": its grid's " + (axis == &g.x_mm ? "x_mm" : "y_mm") +
                        " values are not finite and increasing (value " + std::to_string(i + 1) +
                        "): the file was damaged or edited");
  return g;
}

nlohmann::json selection_json(const compare::Selection& s) {
  nlohmann::json j;
  j["models"] = nlohmann::json::array();
  j["variants"] = nlohmann::json::array();
  if (s.lumped) j["models"].push_back("lumped");
  if (s.fe) j["models"].push_back("fe");
  j["fe_error"] = s.fe && s.fe_error;
  j["fe_batch"] = s.fe && s.fe_batch;
  if (s.passive) j["variants"].push_back("passive");
  if (s.no_passive) j["variants"].push_back("no_passive");
  return j;
}

MapStatistics::MapStatistics(const compare::Selection& s, int fe_modes, double L)
    : selection_(s), table_(s, fe_modes, L) {
  for (std::size_t c = 0; c < table_.columns().size(); ++c)
    if (table_.columns()[c].kind == ColumnKind::Error ||
        table_.columns()[c].kind == ColumnKind::Estimate)
      error_columns_.push_back(c);
  errors_.resize(error_columns_.size());
  for (std::size_t c : error_columns_) {
    const std::string& n = table_.columns()[c].name;
    error_variant_.push_back(n.find("no_passive") != std::string::npos ? 1 : 0);
  }
  max_at_mm_.resize(error_columns_.size());
  for (auto& v : lo_) v[0] = v[1] = std::numeric_limits<double>::infinity();
  for (auto& v : hi_) v[0] = v[1] = -std::numeric_limits<double>::infinity();
}

void MapStatistics::add(const compare::PoseRecord& p) {
  const std::size_t k = poses_++;
  reachable_ += p.reason == mechanism::Reason::Reachable;
  ++reasons_[std::string(mechanism::to_key(p.reason))];
  for (std::size_t e = 0; e < error_columns_.size(); ++e) {
    // An FE result the solver cannot vouch for is counted in fe_certificate, not in the errors.
    const auto& fe = p.r[1][error_variant_[e]];
    if (fe.computed && !fe.certified) continue;
    compare::Accumulator& a = errors_[e];
    a.add(table_.columns()[error_columns_[e]].get(p), k);
    if (a.count && a.max_at == k) max_at_mm_[e] = {p.x_mm, p.y_mm};
  }
  for (int v = 0; v < 2; ++v) {
    const auto& r = p.r[1][v];
    certificate_[v][0] += r.computed && r.certified;
    certificate_[v][1] += r.computed && !r.certified;
    certificate_[v][2] += !r.computed && !r.error.empty();
    if (!r.computed) continue;
    const int k = static_cast<int>(r.frequencies_hz.size());
    modes_lo_[v] = modes_hi_[v] == 0 ? k : std::min(modes_lo_[v], k);
    modes_hi_[v] = std::max(modes_hi_[v], k);
    modes_capped_[v] += r.modes_below > k;
    const double x[2] = {static_cast<double>(r.dofs), static_cast<double>(r.elements)};
    for (int i = 0; i < 2; ++i)
      lo_[v][i] = std::min(lo_[v][i], x[i]), hi_[v][i] = std::max(hi_[v][i], x[i]);
  }
}

nlohmann::json MapStatistics::json() const {
  nlohmann::json s;
  s["counts"] = {{"poses", poses_},
                 {"reachable", reachable_},
                 {"unreachable", poses_ - reachable_},
                 {"by_reason", reasons_}};
  nlohmann::json certificate = nlohmann::json::object();
  for (compare::Variant v : compare::kVariants) {
    if (!selection_.has(compare::ModelKind::Fe, v)) continue;
    const auto& c = certificate_[static_cast<int>(v)];
    certificate[std::string("fe_") + compare::name(v)] = {
        {"certified", c[0]}, {"not_certified", c[1]}, {"failed", c[2]}};
  }
  s["fe_certificate"] = certificate;
  nlohmann::json errors = nlohmann::json::object(), disc = nlohmann::json::object();
  for (std::size_t e = 0; e < error_columns_.size(); ++e) {
    const compare::Accumulator& a = errors_[e];
    nlohmann::json j = {{"count", a.count}};
    if (a.count) {
      j["max_abs"] = a.max_abs;
      j["max_signed"] = a.max_signed;
      j["max_at_mm"] = {max_at_mm_[e][0], max_at_mm_[e][1]};
      j["mean"] = a.mean();
      j["rms"] = a.rms();
    }
    const auto& c = table_.columns()[error_columns_[e]];
    (c.kind == ColumnKind::Error ? errors : disc)[c.name] = j;
  }
  s["errors"] = errors;
  if (selection_.fe && selection_.fe_error) s["fe_discretisation"] = disc;
  nlohmann::json size = nlohmann::json::object();
  for (int v = 0; v < 2; ++v) {
    if (!selection_.has(compare::ModelKind::Fe, static_cast<compare::Variant>(v))) continue;
    if (!(hi_[v][0] >= lo_[v][0])) continue;
    const std::string p = v == 0 ? "fe_passive_" : "fe_no_passive_";
    size[p + "dofs"] = {{"min", lo_[v][0]}, {"max", hi_[v][0]}};
    size[p + "elements"] = {{"min", lo_[v][1]}, {"max", hi_[v][1]}};
  }
  s["fe_size"] = size;
  nlohmann::json modes = nlohmann::json::object();
  for (int v = 0; v < 2; ++v) {
    if (!selection_.has(compare::ModelKind::Fe, static_cast<compare::Variant>(v))) continue;
    if (modes_hi_[v] == 0) continue;
    modes[v == 0 ? "fe_passive" : "fe_no_passive"] = {
        {"min", modes_lo_[v]}, {"max", modes_hi_[v]}, {"capped", modes_capped_[v]}};
  }
  s["fe_modes"] = modes;
  return s;
}

std::optional<nlohmann::json> timing_medians(const std::string& path, const TimingTable& table,
                                             std::size_t rows, const std::function<bool()>& stop,
                                             std::size_t memory_bytes) {
  const std::size_t columns = table.columns().size();
  // Columns a pass: at most memory_bytes of numbers in memory, however long the map.
  const std::size_t per_pass =
      std::max<std::size_t>(1, memory_bytes / (8 * std::max<std::size_t>(rows, 1)));
  nlohmann::json t = nlohmann::json::object();
  std::vector<std::string> cells;
  for (std::size_t first = 0; first < columns; first += per_pass) {
    const std::size_t last = std::min(columns, first + per_pass);
    std::vector<std::vector<double>> values(last - first);
    for (auto& v : values) v.reserve(rows);
    CsvReader in(path);
    if (!in.next(cells)) throw ReadError(path + " is empty: the file was damaged");
    for (std::size_t r = 0; r < rows; ++r) {
      if (r % 65536 == 0 && stop && stop()) return std::nullopt;
      if (!in.next(cells) || cells.size() != columns + 2)
        throw ReadError(path + " line " + std::to_string(in.line()) +
                        ": a row is missing or cut: the file was damaged");
      for (std::size_t c = first; c < last; ++c)
        values[c - first].push_back(parse_double(cells[c + 2]));
    }
    for (std::size_t c = first; c < last; ++c)
      t[table.columns()[c].name + "_median"] =
          json_number(compare::median(std::move(values[c - first])));
  }
  return t;
}

nlohmann::json map_statistics(const compare::MapResult& map) {
  const std::size_t nx = map.grid.x_mm.size();
  MapStatistics stats(map.selection, compare::fe_mode_columns(map.settings), map.error_length());
  const TimingTable ttable(map.selection);
  std::vector<std::vector<double>> timing(ttable.columns().size());
  for (std::size_t iy = 0; iy < map.line_done.size(); ++iy)
    if (map.line_done[iy])
      for (std::size_t ix = 0; ix < nx; ++ix) {
        stats.add(map.poses[iy * nx + ix]);
        for (std::size_t c = 0; c < timing.size(); ++c)
          timing[c].push_back(ttable.columns()[c].get(map.timing[iy * nx + ix]));
      }
  nlohmann::json s = stats.json();
  nlohmann::json t = nlohmann::json::object();
  for (std::size_t c = 0; c < timing.size(); ++c)
    t[ttable.columns()[c].name + "_median"] = json_number(compare::median(std::move(timing[c])));
  s["timing_us"] = t;
  return s;
}

}  // namespace stiffmap::io
