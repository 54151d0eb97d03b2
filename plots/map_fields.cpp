#include "plots/map_fields.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "compare/errors.hpp"

namespace stiffmap::plots {
namespace {

using compare::ModelKind;
using compare::Variant;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();

}  // namespace

std::vector<int> MapFields::plotted(const compare::Selection& s) {
  std::vector<int> ids;
  for (auto m : compare::kModels)
    for (auto v : compare::kVariants)
      if (s.has(m, v))
        for (int q = 0; q < 3; ++q) ids.push_back(field::result(m, v, q));
  for (auto v : compare::kVariants)
    if (s.has(ModelKind::Fe, v)) ids.push_back(field::lowest_local(v));
  if (s.fe && s.fe_error)
    for (auto v : compare::kVariants)
      if (s.has(v))
        for (int j = 0; j < 2; ++j) ids.push_back(field::fe_error(v, j));
  if (s.lumped && s.fe)
    for (auto v : compare::kVariants)
      if (s.has(v)) {
        for (int c = 0; c < 2; ++c) ids.push_back(field::deflection_error(v, c));
        for (bool lowest : {false, true}) ids.push_back(field::frequency_error(v, lowest));
        if (v == Variant::Passive) ids.push_back(field::f3_error());
      }
  return ids;
}

std::uint64_t MapFields::bytes_for(const compare::Selection& s, std::uint64_t poses) {
  return plotted(s).size() * poses * sizeof(float);
}

MapFields::MapFields(const compare::Settings& settings, const compare::Selection& s,
                     const compare::Grid& grid)
    : settings_(settings), grid_(grid) {
  for (const int id : plotted(s)) values_[id].assign(grid.size(), kNaNf);
}

void MapFields::add(std::size_t k, const compare::PoseRecord& p) {
  const double L = settings_.mech.link[5].length;
  auto put = [&](int id, double v) {
    if (values_[id].empty()) return;
    values_[id][k] = static_cast<float>(v);
    finite_[id] = finite_[id] || std::isfinite(v);
  };
  for (auto m : compare::kModels)
    for (auto v : compare::kVariants) {
      if (values_[field::result(m, v, 0)].empty()) continue;
      const auto& r = p.at(m, v);
      put(field::result(m, v, 0), r.computed ? r.deflection(0) : kNaN);
      put(field::result(m, v, 1), r.computed ? r.deflection(1) : kNaN);
      put(field::result(m, v, 2),
          r.computed && !r.frequencies_hz.empty() ? r.frequencies_hz[0] : kNaN);
    }
  for (auto v : compare::kVariants) {
    if (values_[field::deflection_error(v, 0)].empty()) continue;
    const auto e = compare::deflection_errors(p, v, L);
    put(field::deflection_error(v, 0), e.dx);
    put(field::deflection_error(v, 1), e.dy);
    put(field::frequency_error(v, false), compare::frequency_error(p, v, 0));
    put(field::frequency_error(v, true), compare::lowest_frequency_error(p, v));
    if (v == Variant::Passive) put(field::f3_error(), compare::frequency_error(p, v, 2));
  }
  for (auto v : compare::kVariants) {
    if (values_[field::fe_error(v, 0)].empty()) continue;
    const auto& r = p.at(ModelKind::Fe, v);
    for (int j = 0; j < 2; ++j)
      put(field::fe_error(v, j), r.computed && j < static_cast<int>(r.frequency_disc_rel.size())
                                     ? r.frequency_disc_rel[j]
                                     : kNaN);
  }
  for (auto v : compare::kVariants) {
    if (values_[field::lowest_local(v)].empty()) continue;
    const auto& r = p.at(ModelKind::Fe, v);
    const auto& m = r.matched_to_lumped;
    const bool global = std::find(m.begin(), m.end(), 0) != m.end();
    put(field::lowest_local(v),
        r.computed && !r.frequencies_hz.empty() ? (global ? 0.0 : 1.0) : kNaN);
  }
  bool bad = false;
  for (auto v : compare::kVariants) {
    const auto& r = p.at(ModelKind::Fe, v);
    bad = bad || (r.computed && !r.certified) || (!r.computed && !r.error.empty());
  }
  not_certified_ += bad;
  if (k == centre()) centre_record_ = p;
}

MapFields fields_of(const compare::MapResult& map) {
  MapFields f(map.settings, map.selection, map.grid);
  const std::size_t nx = map.grid.x_mm.size();
  for (std::size_t iy = 0; iy < map.line_done.size(); ++iy)
    if (map.line_done[iy])
      for (std::size_t ix = 0; ix < nx; ++ix) f.add(iy * nx + ix, map.poses[iy * nx + ix]);
  f.centre_shape = map.centre_shape;
  return f;
}

}  // namespace stiffmap::plots
