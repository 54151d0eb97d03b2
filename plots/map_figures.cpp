#include "plots/map_figures.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <exception>
#include <filesystem>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <system_error>
#include <thread>

#include "compare/errors.hpp"
#include "compare/evaluate.hpp"
#include "mechanism/kinematics.hpp"
#include "output/field.hpp"
#include "output/figure.hpp"

namespace stiffmap::plots {
namespace {

namespace fs = std::filesystem;
using output::FieldGrid;
using output::HeatMapPanel;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

using compare::ModelKind;
using compare::PoseRecord;
using compare::Variant;

struct MapData {
  const MapFields& f;
  const std::vector<double>& x_mm;
  const std::vector<double>& y_mm;
  const compare::Settings& settings;
  std::string load_text;         // "load at B: Fx = 0 N, ..."
  std::string certificate_text;  // " — N poses not certified" (FE failed or not certified), or ""
  // The grid indices drawn: all of them, unless the grid has more points along an axis than a
  // quarter of the figure's pixels; then every stride-th (and the last): a pixel shows no more.
  std::vector<std::size_t> ix, iy;
  std::size_t stride = 1;
};

std::vector<std::size_t> sampled(std::size_t n, std::size_t stride) {
  std::vector<std::size_t> v;
  for (std::size_t i = 0; i < n; i += stride) v.push_back(i);
  if (v.back() != n - 1) v.push_back(n - 1);
  return v;
}

MapData view(const MapFields& f, const FigureOptions& o) {
  MapData d{f, f.grid().x_mm, f.grid().y_mm, f.settings(), "", "", {}, {}, 1};
  // A panel is at most about a third of the figure along each axis: a quarter of its pixels
  // keeps about one grid cell a pixel, and the renderer's memory bounded (~300 B a cell).
  const std::size_t cap_x = std::max(2, o.width / 4), cap_y = std::max(2, o.height / 4);
  d.stride = std::max((d.x_mm.size() + cap_x - 1) / cap_x, (d.y_mm.size() + cap_y - 1) / cap_y);
  d.stride = std::max<std::size_t>(1, d.stride);
  d.ix = sampled(d.x_mm.size(), d.stride);
  d.iy = sampled(d.y_mm.size(), d.stride);
  const auto& m = f.settings().mech;
  char buf[160];
  std::snprintf(buf, sizeof buf, "load at B: Fx = %g N, Fy = %g N, Mz = %g N·m", m.load_fx,
                m.load_fy, m.load_mz);
  d.load_text = buf;
  const std::size_t uncertified = f.fe_not_certified();
  if (uncertified > 0)
    d.certificate_text = " — " + std::to_string(uncertified) +
                         (uncertified == 1 ? " pose" : " poses") + " not certified";
  return d;
}

// A quantity that exists at one pose at least (an FE quantity of a lumped-only map does not).
bool has(const MapData& d, int id) { return d.f.has(id); }

output::Rgb reason_color(mechanism::Reason r) {
  using R = mechanism::Reason;
  switch (r) {
    case R::Reachable:
      return {0, 158, 115};
    case R::RightLimbOpen:
      return {213, 94, 0};
    case R::LeftLimbOpen:
      return {230, 159, 0};
    case R::BranchOutside:
      return {204, 121, 167};
    case R::CrankOutOfReach:
      return {240, 228, 66};
    case R::CursorTooShort:
      return {86, 180, 233};
    case R::CursorTooLong:
      return {0, 114, 178};
    case R::SingularLimb:
      return {0, 0, 0};
    case R::SingularDistal:
      return {110, 110, 110};
    case R::SingularCrank:
      return {140, 81, 10};
  }
  return {0, 0, 0};
}

FieldGrid field(const MapData& d, int id, double scale) {
  FieldGrid f;
  for (std::size_t i : d.ix) f.x_mm.push_back(d.x_mm[i]);
  for (std::size_t j : d.iy) f.y_mm.push_back(d.y_mm[j]);
  const std::vector<float>& v = d.f.values(id);
  const std::size_t nx = d.x_mm.size();
  f.values.reserve(d.ix.size() * d.iy.size());
  for (std::size_t j : d.iy)
    for (std::size_t i : d.ix) f.values.push_back(v[j * nx + i] * scale);
  return f;
}

// Says so in a figure's title when not every pose is drawn.
std::string sampling_note(const MapData& d) {
  if (d.stride == 1) return "";
  return " [1 in " + std::to_string(d.stride) + " grid points drawn along x and y]";
}

output::ColorScale magnitude_scale(const FigureOptions& o,
                                   const std::optional<std::pair<double, double>>& range) {
  output::ColorScale s;
  s.map = o.cool_warm_magnitudes ? output::ColorMapKind::cool_warm : output::ColorMapKind::viridis;
  if (range) {
    s.min = range->first;
    s.max = range->second;
  }
  return s;
}

// Relative errors span from round-off (1e-13) to tens of percent: pick a readable unit.
std::pair<double, std::string> error_unit(const std::vector<FieldGrid*>& fields) {
  double mx = 0;
  for (const auto* f : fields)
    for (double v : f->values)
      if (std::isfinite(v)) mx = std::max(mx, std::abs(v));
  if (mx >= 1e-4 || mx == 0) return {100.0, "%"};
  const int k = static_cast<int>(std::floor(std::log10(mx)));
  static const char* sup[] = {"⁰", "¹", "²", "³", "⁴", "⁵", "⁶", "⁷", "⁸", "⁹"};
  std::string e = "×10⁻";
  for (char ch : std::to_string(-k)) e += sup[ch - '0'];
  return {std::pow(10.0, -k), e};
}

output::Figure figure(const FigureOptions& o, std::string title, int columns) {
  output::Figure f;
  f.width = o.width;
  f.height = o.height;
  f.title = std::move(title);
  f.columns = columns;
  return f;
}

HeatMapPanel heat(std::string title, FieldGrid f, std::string quantity, std::string unit,
                  output::ColorScale scale, int contours = 6) {
  HeatMapPanel p;
  p.title = std::move(title);
  p.field = std::move(f);
  p.quantity = std::move(quantity);
  p.unit = std::move(unit);
  p.scale = scale;
  p.auto_contours = contours;
  return p;
}

const char* model_title(ModelKind m) {
  return m == ModelKind::Lumped ? "lumped model" : "finite elements";
}

// The variants a map holds for a model, in panel order, with their titles.
std::vector<std::pair<Variant, std::string>> variants_in(const MapData& d, ModelKind m) {
  std::vector<std::pair<Variant, std::string>> v;
  if (has(d, field::result(m, Variant::Passive, 2)))
    v.emplace_back(Variant::Passive, "with passive chain");
  if (has(d, field::result(m, Variant::NoPassive, 2)))
    v.emplace_back(Variant::NoPassive, "without passive chain");
  return v;
}

std::string panel_letter(std::size_t i) { return std::string("(") + char('a' + i) + ") "; }

// Fig. 4: x deflection on the first row, y deflection on the second, one column a variant.
void deflection_figure(const MapData& d, const FigureOptions& o, ModelKind model,
                       const fs::path& path, std::vector<std::string>& written) {
  const auto vs = variants_in(d, model);
  if (vs.empty()) return;
  auto f = figure(o,
                  std::string("Deflection of B, ") + model_title(model) + " (" + d.load_text + ")" +
                      (model == ModelKind::Fe ? d.certificate_text : "") + sampling_note(d),
                  static_cast<int>(vs.size()));
  f.height = o.height * 3 / 4;
  const auto scale = magnitude_scale(o, o.deflection_range_um);
  std::size_t i = 0;
  for (int c = 0; c < 2; ++c)
    for (const auto& [v, title] : vs) {
      const std::string q = c == 0 ? "δx" : "δy";
      f.panels.push_back(heat(panel_letter(i++) + q + ", " + title,
                              field(d, field::result(model, v, c), 1e6), q, "µm", scale));
    }
  output::save_figure(f, path);
  written.push_back(path.string());
}

// Fig. 5: the first natural frequency, one panel a variant.
void frequency_figure(const MapData& d, const FigureOptions& o, ModelKind model,
                      const fs::path& path, std::vector<std::string>& written) {
  const auto vs = variants_in(d, model);
  if (vs.empty()) return;
  auto f = figure(o,
                  std::string("First natural frequency, ") + model_title(model) +
                      (model == ModelKind::Fe ? d.certificate_text : "") + sampling_note(d),
                  static_cast<int>(vs.size()));
  f.height = o.height * 9 / 20;
  const auto scale = magnitude_scale(o, o.frequency_range_hz);
  std::size_t i = 0;
  for (const auto& [v, title] : vs) {
    HeatMapPanel panel = heat(panel_letter(i++) + "f₁, " + title,
                              field(d, field::result(model, v, 2), 1), "f₁", "Hz", scale);
    // Where the lowest FE mode is a link's own vibration, f₁ is not the mechanism's: outline it.
    if (model == ModelKind::Fe && has(d, field::lowest_local(v))) {
      const FieldGrid local = field(d, field::lowest_local(v), 1);
      bool first = true;
      for (auto& line : output::contour_lines(local, 0.5)) {
        output::Overlay o;
        o.points_mm = std::move(line);
        o.color = {255, 255, 255};
        o.width_px = 2.5;
        o.dashed = true;
        if (first) o.label = "lowest FE mode local (a link's, no lumped counterpart) inside";
        first = false;
        panel.overlays.push_back(std::move(o));
      }
      if (!first) panel.title += " (dashed: lowest mode local)";
    }
    f.panels.push_back(std::move(panel));
  }
  output::save_figure(f, path);
  written.push_back(path.string());
}

void error_figure(const MapData& d, const FigureOptions& o, const std::vector<int>& cols,
                  const std::vector<std::string>& titles, const std::string& quantity,
                  const std::string& title, const fs::path& path, std::vector<std::string>& written,
                  const std::string& missing = "unreachable", bool small_is_round_off = true) {
  std::vector<FieldGrid> fields;
  std::vector<std::string> shown;
  for (std::size_t i = 0; i < cols.size(); ++i)
    if (has(d, cols[i])) {
      fields.push_back(field(d, cols[i], 1));
      shown.push_back(titles[i]);
    }
  if (fields.empty()) return;
  std::vector<FieldGrid*> ptrs;
  for (auto& f : fields) ptrs.push_back(&f);
  const auto [factor, unit] = error_unit(ptrs);
  // Below 1e-4 a difference between the models is round-off (the static identity of MODEL.md):
  // say so. The FE's discretisation error is small because the mesh is fine, not round-off.
  const bool round_off = small_is_round_off && unit != "%";
  auto fig = figure(
      o, (round_off ? title + " (round-off level)" : title) + d.certificate_text + sampling_note(d),
      2);
  fig.height = fields.size() <= 2   ? o.height * 5 / 8
               : fields.size() <= 4 ? o.height * 3 / 4
                                    : o.height;
  output::ColorScale scale;
  scale.map = output::ColorMapKind::cool_warm;
  if (o.error_range_percent && unit == "%") {
    scale.min = -*o.error_range_percent;
    scale.max = *o.error_range_percent;
  }
  for (std::size_t i = 0; i < fields.size(); ++i) {
    for (double& v : fields[i].values) v *= factor;
    HeatMapPanel panel = heat(shown[i], fields[i], quantity, unit, scale, 0);
    panel.missing_label = missing;
    fig.panels.push_back(std::move(panel));
  }
  output::save_figure(fig, path);
  written.push_back(path.string());
}

void workspace_figure(const MapData& d, const FigureOptions& o, const fs::path& path,
                      std::vector<std::string>& written) {
  const auto& p = d.settings.mech;
  const mechanism::Model model(p);
  mechanism::Data data;
  // Frame the region where the limbs close (plus a margin), found on a coarse scan.
  const double reach = (p.L0 + p.link[1].length + p.link[2].length + p.link[5].length) * 1e3;
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (int iy = 0; iy <= 120; ++iy)
    for (int ix = 0; ix <= 120; ++ix) {
      const double x = -reach + 2 * reach * ix / 120, y = p.yP * 1e3 + reach * iy / 120;
      const auto r = mechanism::workspace_check(model, data, {x * 1e-3, y * 1e-3, 0});
      if (r == mechanism::Reason::RightLimbOpen || r == mechanism::Reason::LeftLimbOpen) continue;
      x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
    }
  x0 = std::min(x0, d.x_mm.front()), x1 = std::max(x1, d.x_mm.back());
  y0 = std::min(y0, d.y_mm.front()), y1 = std::max(y1, d.y_mm.back());
  const double margin = 0.08 * std::max(x1 - x0, y1 - y0);
  x0 -= margin, x1 += margin, y0 = std::max(0.0, y0 - margin), y1 += margin;
  constexpr int n = 241;
  output::CategoryMapPanel panel;
  for (int i = 0; i < n; ++i) panel.x_mm.push_back(x0 + (x1 - x0) * i / (n - 1));
  for (int i = 0; i < n; ++i) panel.y_mm.push_back(y0 + (y1 - y0) * i / (n - 1));
  std::vector<int> seen(mechanism::kReasonCount, 0);
  for (double y : panel.y_mm)
    for (double x : panel.x_mm) {
      const auto r = mechanism::workspace_check(model, data, {x * 1e-3, y * 1e-3, 0});
      panel.codes.push_back(static_cast<int>(r));
      seen[static_cast<int>(r)] = 1;
    }
  for (int r = 0; r < mechanism::kReasonCount; ++r) {
    if (!seen[r]) continue;
    const auto reason = static_cast<mechanism::Reason>(r);
    std::string label(mechanism::to_key(reason));
    for (char& ch : label)
      if (ch == '_') ch = ' ';
    panel.categories.push_back({r, label, reason_color(reason)});
  }
  output::Overlay rect;
  rect.points_mm = {{d.x_mm.front(), d.y_mm.front()},
                    {d.x_mm.back(), d.y_mm.front()},
                    {d.x_mm.back(), d.y_mm.back()},
                    {d.x_mm.front(), d.y_mm.back()}};
  rect.closed = true;
  rect.width_px = 3;
  rect.label = "mapped region";
  panel.overlays.push_back(rect);
  auto f = figure(o, "Workspace (θ_B = 0), coloured by reason", 1);
  f.panels.push_back(std::move(panel));
  output::save_figure(f, path);
  written.push_back(path.string());
}

output::MechanismDrawing drawing(const mechanism::Joints& j) {
  auto mm = [](const mechanism::Vec2& v) { return Eigen::Vector2d(v * 1e3); };
  output::MechanismDrawing d;
  d.links = {{mm(j.O1), mm(j.A1)}, {mm(j.A1), mm(j.B1)}, {mm(j.O2), mm(j.A2)},
             {mm(j.A2), mm(j.B2)}, {mm(j.B2), mm(j.B1)}, {mm(j.B), mm(j.C6)},
             {mm(j.P7), mm(j.C7)}, {mm(j.P8), mm(j.C8)}, {mm(j.C7), mm(j.C8)}};
  d.joints = {mm(j.A1), mm(j.A2), mm(j.B1), mm(j.B2), mm(j.C7), mm(j.C8), mm(j.C6), mm(j.B)};
  d.ground = {mm(j.O1), mm(j.O2), mm(j.P7), mm(j.P8)};
  return d;
}

// The lowest FE modes of the full mechanism at the grid's centre pose, each beside the lumped
// mode it is paired with (MAC on the platform coordinates).
void modes_figure(const MapData& d, const FigureOptions& o, const fs::path& path,
                  std::vector<std::string>& written) {
  const std::size_t centre = d.f.centre();
  const double xc = d.f.grid().x(centre), yc = d.f.grid().y(centre);
  // The map keeps the centre pose's FE shape; a folder read back cannot, so solve it again.
  PoseRecord p = d.f.centre_record().value_or(PoseRecord{});
  std::optional<compare::Evaluator::FeShape> shape = d.f.centre_shape;
  if (!shape || !p.at(ModelKind::Lumped, Variant::Passive).computed) {
    compare::Evaluator ev(d.settings, compare::Selection{});
    p = ev.record(xc, yc);
    shape = ev.fe_shape(Variant::Passive);
  }
  const auto& fe = p.at(ModelKind::Fe, Variant::Passive);
  const auto& lu = p.at(ModelKind::Lumped, Variant::Passive);
  if (!fe.computed || !lu.computed || shape->nodes.empty()) return;
  const mechanism::Model model(d.settings.mech);
  const auto base = drawing(p.joints.points);

  std::vector<output::Polyline> mesh;
  for (const auto& [a, b] : shape->elements)
    mesh.push_back({shape->nodes[a] * 1e3, shape->nodes[b] * 1e3});
  Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
  for (const auto& n : shape->nodes) lo = lo.cwiseMin(n * 1e3), hi = hi.cwiseMax(n * 1e3);
  const double size = (hi - lo).maxCoeff(), amplitude = 0.08 * size;
  const Eigen::Vector2d margin = Eigen::Vector2d::Constant(amplitude * 1.6);

  const int nmodes = std::min<int>(6, static_cast<int>(fe.frequencies_hz.size()));
  auto fig = figure(o, "", 4);
  char buf[200];
  std::snprintf(buf, sizeof buf,
                "Lowest FE modes at x_B = %g mm, y_B = %g mm, with the paired lumped modes "
                "(with passive chain; shapes scaled to be seen)",
                xc, yc);
  fig.title = buf;
  fig.height = o.height;
  for (int j = 0; j < nmodes; ++j) {
    output::MechanismPanel fp;
    fp.view_min_mm = lo - margin;
    fp.view_max_mm = hi + margin;
    fp.pose = base;
    fp.mesh_mm = mesh;
    const Eigen::VectorXd u = shape->modes.col(j);
    double umax = 0;
    for (std::size_t n = 0; n < shape->nodes.size(); ++n)
      umax = std::max(umax, u.segment<2>(3 * static_cast<Eigen::Index>(n)).norm());
    const double s = umax > 0 ? amplitude * 1e-3 / umax : 0;  // amplitude is in mm, u in m
    for (const auto& [a, b] : shape->elements)
      fp.deformed_mm.push_back({(shape->nodes[a] + s * u.segment<2>(3 * a)) * 1e3,
                                (shape->nodes[b] + s * u.segment<2>(3 * b)) * 1e3});
    fp.pose_label = "mechanism at rest";
    std::snprintf(buf, sizeof buf, "FE mode %d: %.1f Hz (share at B %.2f)", j + 1,
                  fe.frequencies_hz[j],
                  j < static_cast<int>(fe.platform_share.size()) ? fe.platform_share[j] : 0.0);
    fp.title = buf;
    fp.deformed_label = "FE mode";
    fig.panels.push_back(fp);

    output::MechanismPanel lp;
    lp.view_min_mm = fp.view_min_mm;
    lp.view_max_mm = fp.view_max_mm;
    lp.pose = base;
    lp.pose_label = "mechanism at rest";
    int i = -1;
    for (std::size_t k = 0; k < fe.matched_to_lumped.size(); ++k)
      if (fe.matched_to_lumped[k] == j) i = static_cast<int>(k);
    if (i < 0) {
      lp.title = "no lumped counterpart (local link mode)";
      fig.panels.push_back(lp);
      continue;
    }
    // Same platform motion as the FE mode, up to the scale: align the sign, then displace the
    // rigid-link mechanism through its inverse kinematics.
    Eigen::Vector3d phi = lu.platform_modes.col(i);
    const Eigen::Vector3d fb = fe.platform_modes.col(j);
    if (phi.dot(fb) < 0) phi = -phi;
    const double L5 = d.settings.mech.link[5].length;
    const double pmax = std::max(phi.head<2>().norm(), L5 * std::abs(phi(2)));
    double t = pmax > 0 ? amplitude * 1e-3 / pmax : 0;
    mechanism::Data dd;
    for (int tries = 0; tries < 8; ++tries, t *= 0.5) {
      const mechanism::Pose q{xc * 1e-3 + t * phi(0), yc * 1e-3 + t * phi(1), t * phi(2)};
      if (mechanism::inverse_kinematics(model, dd, q) == mechanism::Reason::Reachable) {
        lp.deformed_pose = drawing(dd.joints);
        break;
      }
    }
    std::snprintf(buf, sizeof buf, "lumped mode %d: %.1f Hz (MAC %.3f)", i + 1,
                  lu.frequencies_hz[i], fe.mac[i]);
    lp.title = buf;
    lp.deformed_label = "lumped mode";
    fig.panels.push_back(lp);
  }
  output::save_figure(fig, path);
  written.push_back(path.string());
}

}  // namespace

std::vector<std::string> map_figure_files() {
  return {"workspace.png",       "deflection_lumped.png", "frequency_lumped.png",
          "deflection_fe.png",   "frequency_fe.png",      "error_deflection.png",
          "error_frequency.png", "error_fe.png",          "modes.png"};
}

std::vector<std::string> write_map_figures(const std::string& dir, const compare::MapResult& map,
                                           const FigureOptions& o) {
  return write_map_figures(dir, fields_of(map), o);
}

std::vector<std::string> write_map_figures(const std::string& dir, const MapFields& fields,
                                           const FigureOptions& o) {
  const MapData d = view(fields, o);
  const fs::path p(dir);
  const auto defl = [](Variant v, int c) { return field::deflection_error(v, c); };
  const auto freq = [](Variant v, bool lowest) { return field::frequency_error(v, lowest); };
  const Variant P = Variant::Passive, N = Variant::NoPassive;
  const auto stop = [&] { return o.stop && o.stop(); };
  using Written = std::vector<std::string>;
  const std::function<void(Written&)> steps[] = {
      [&](Written& written) { workspace_figure(d, o, p / "workspace.png", written); },
      [&](Written& written) {
        deflection_figure(d, o, ModelKind::Lumped, p / "deflection_lumped.png", written);
      },
      [&](Written& written) {
        frequency_figure(d, o, ModelKind::Lumped, p / "frequency_lumped.png", written);
      },
      [&](Written& written) {
        deflection_figure(d, o, ModelKind::Fe, p / "deflection_fe.png", written);
      },
      [&](Written& written) {
        frequency_figure(d, o, ModelKind::Fe, p / "frequency_fe.png", written);
      },
      [&](Written& written) {
        error_figure(d, o, {defl(P, 0), defl(N, 0), defl(P, 1), defl(N, 1)},
                     {"(a) δx, with passive chain", "(b) δx, without passive chain",
                      "(c) δy, with passive chain", "(d) δy, without passive chain"},
                     "(lumped − FE) / |δ_FE|",
                     "Deflection error of the lumped model against finite elements",
                     p / "error_deflection.png", written);
      },
      [&](Written& written) {
        error_figure(
            d, o, {freq(P, false), freq(N, false), freq(P, true), freq(N, true), field::f3_error()},
            {"(a) f₁ vs its MAC-paired FE mode, with passive chain",
             "(b) f₁ vs its MAC-paired FE mode, without passive chain",
             "(c) f₁ vs the lowest FE mode, with passive chain",
             "(d) f₁ vs the lowest FE mode, without passive chain",
             "(e) f₃ (platform rotation) vs its MAC-paired FE mode, with passive chain"},
            "(lumped − FE) / FE",
            has(d, field::f3_error()) ? "Frequency error of the lumped model (f₁, f₃)"
                                      : "First-frequency error of the lumped model",
            p / "error_frequency.png", written, "unreachable or unpaired");
      },
      [&](Written& written) {
        error_figure(d, o,
                     {field::fe_error(P, 0), field::fe_error(N, 0), field::fe_error(P, 1),
                      field::fe_error(N, 1)},
                     {"(a) FE mode 1, with passive chain", "(b) FE mode 1, without passive chain",
                      "(c) FE mode 2, with passive chain", "(d) FE mode 2, without passive chain"},
                     "(f_n − f_exact) / f_n",
                     "Estimated discretisation error of the FE frequencies (Richardson from n, n/2 "
                     "and n/4 elements a link)",
                     p / "error_fe.png", written, "unreachable", false);
      },
      [&](Written& written) {
        if (o.modes && has(d, field::result(ModelKind::Fe, P, 2)))
          modes_figure(d, o, p / "modes.png", written);
      }};
  // The figures are independent: o.threads draw them at once, each into its own list, joined in
  // this order.
  constexpr std::size_t count = std::size(steps);
  std::array<Written, count> lists;
  std::array<std::exception_ptr, count> errors;
  std::atomic<std::size_t> next{0};
  std::atomic<bool> stopped{false};
  const auto work = [&] {
    for (std::size_t i; (i = next++) < count;) {
      if (stopped || stop()) {
        stopped = true;
        return;
      }
      try {
        steps[i](lists[i]);
      } catch (...) {
        errors[i] = std::current_exception();
        stopped = true;
      }
    }
  };
  std::vector<std::thread> helpers;
  for (int t = 1; t < std::min<int>(o.threads, static_cast<int>(count)); ++t) {
    try {
      helpers.emplace_back(work);
    } catch (const std::system_error&) {
      break;  // no thread to be had: the threads started (at least this one) draw them all
    }
  }
  work();
  for (auto& h : helpers) h.join();
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);
  std::vector<std::string> written;
  for (auto& l : lists) written.insert(written.end(), l.begin(), l.end());
  if (stopped) return written;
  // A figure of an earlier map in this folder (another selection) would not match this one.
  for (const auto& f : map_figure_files())
    if (std::none_of(written.begin(), written.end(),
                     [&](const std::string& w) { return fs::path(w).filename() == f; }))
      fs::remove(p / f);
  return written;
}

}  // namespace stiffmap::plots
