#include "io/summary.hpp"

#include <Spectra/Util/Version.h>
#include <omp.h>
#include <sys/utsname.h>

#include <Eigen/Core>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>

#include "compare/stats.hpp"
#include "io/columns.hpp"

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

nlohmann::json selection_json(const compare::Selection& s) {
  nlohmann::json j;
  j["models"] = nlohmann::json::array();
  j["variants"] = nlohmann::json::array();
  if (s.lumped) j["models"].push_back("lumped");
  if (s.fe) j["models"].push_back("fe");
  if (s.passive) j["variants"].push_back("passive");
  if (s.no_passive) j["variants"].push_back("no_passive");
  return j;
}

nlohmann::json map_statistics(const compare::MapResult& map) {
  const std::size_t nx = map.grid.x_mm.size();
  std::vector<const compare::PoseRecord*> poses;
  std::vector<const compare::PoseTiming*> timing;
  for (std::size_t iy = 0; iy < map.line_done.size(); ++iy)
    if (map.line_done[iy])
      for (std::size_t ix = 0; ix < nx; ++ix) {
        poses.push_back(&map.poses[iy * nx + ix]);
        timing.push_back(&map.timing[iy * nx + ix]);
      }

  nlohmann::json s;
  std::size_t reachable = 0;
  std::map<std::string, std::size_t> reasons;
  for (const auto* p : poses) {
    reachable += p->reason == mechanism::Reason::Reachable;
    ++reasons[std::string(mechanism::to_key(p->reason))];
  }
  s["counts"] = {{"poses", poses.size()},
                 {"reachable", reachable},
                 {"unreachable", poses.size() - reachable},
                 {"by_reason", reasons}};

  nlohmann::json certificate = nlohmann::json::object();
  for (compare::Variant v : compare::kVariants) {
    if (!map.selection.has(compare::ModelKind::Fe, v)) continue;
    std::size_t certified = 0, not_certified = 0, failed = 0;
    for (const auto* p : poses) {
      const compare::VariantResult& r = p->at(compare::ModelKind::Fe, v);
      certified += r.computed && r.certified;
      not_certified += r.computed && !r.certified;
      failed += !r.computed && !r.error.empty();
    }
    certificate[std::string("fe_") + compare::name(v)] = {
        {"certified", certified}, {"not_certified", not_certified}, {"failed", failed}};
  }
  s["fe_certificate"] = certificate;

  const MapTable table(map.selection, map.settings.fe.modes, map.error_length());
  nlohmann::json errors = nlohmann::json::object();
  for (const auto& c : table.columns()) {
    if (c.kind != ColumnKind::Error) continue;
    compare::Accumulator a;
    for (std::size_t k = 0; k < poses.size(); ++k) a.add(c.get(*poses[k]), k);
    nlohmann::json e = {{"count", a.count}};
    if (a.count) {
      e["max_abs"] = a.max_abs;
      e["max_signed"] = a.max_signed;
      e["max_at_mm"] = {poses[a.max_at]->x_mm, poses[a.max_at]->y_mm};
      e["mean"] = a.mean();
      e["rms"] = a.rms();
    }
    errors[c.name] = e;
  }
  s["errors"] = errors;

  const TimingTable ttable(map.selection);
  nlohmann::json t = nlohmann::json::object();
  for (const auto& c : ttable.columns()) {
    std::vector<double> v;
    v.reserve(timing.size());
    for (const auto* p : timing) v.push_back(c.get(*p));
    t[c.name + "_median"] = json_number(compare::median(std::move(v)));
  }
  s["timing_us"] = t;

  nlohmann::json size = nlohmann::json::object();
  for (int v = 0; v < 2; ++v) {
    if (!map.selection.has(compare::ModelKind::Fe, static_cast<compare::Variant>(v))) continue;
    const std::string p = v == 0 ? "fe_passive_" : "fe_no_passive_";
    double lo[2] = {std::numeric_limits<double>::infinity(),
                    std::numeric_limits<double>::infinity()};
    double hi[2] = {-lo[0], -lo[0]};
    for (const auto* pose : poses) {
      const auto& r = pose->r[1][v];
      if (!r.computed) continue;
      const double x[2] = {static_cast<double>(r.dofs), static_cast<double>(r.elements)};
      for (int k = 0; k < 2; ++k) lo[k] = std::min(lo[k], x[k]), hi[k] = std::max(hi[k], x[k]);
    }
    if (hi[0] >= lo[0]) {
      size[p + "dofs"] = {{"min", lo[0]}, {"max", hi[0]}};
      size[p + "elements"] = {{"min", lo[1]}, {"max", hi[1]}};
    }
  }
  s["fe_size"] = size;
  return s;
}

}  // namespace stiffmap::io
