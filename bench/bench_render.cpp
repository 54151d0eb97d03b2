// Cost of drawing the default map's figure set, by stage. Figures are shaped like those of
// compare/figures.cpp (sizes, panel counts, grids) from synthetic data, so the renderer can be
// measured without running a map. Run one-core:
//   taskset -c 1 build/bench/bench_render --benchmark_repetitions=5
//     --benchmark_report_aggregates_only=true
// Set STIFFMAP_BENCH_DIR=<folder> to also keep the PNGs of the full set.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "output/colormap.hpp"
#include "output/field.hpp"
#include "output/figure.hpp"
#include "output/image.hpp"
#include "output/raster.hpp"
#include "output/render_target.hpp"

namespace {

namespace so = stiffmap::output;

constexpr int kWidth = 1600, kHeight = 1200;

bool reachable(double x, double y) {
  const double u = x / 70.0, v = (y - 135.0) / 62.0;
  return u * u + v * v <= 1.0 && !(y < 95 && std::abs(x) > 25);
}

// The default map's grid: 101 x 41 nodes.
so::FieldGrid field(double scale, double phase, bool signed_values) {
  so::FieldGrid g;
  for (int i = 0; i < 101; ++i) g.x_mm.push_back(-80.0 + 160.0 * i / 100);
  for (int j = 0; j < 41; ++j) g.y_mm.push_back(70.0 + 130.0 * j / 40);
  for (double y : g.y_mm) {
    for (double x : g.x_mm) {
      const double v = signed_values
                           ? scale * (std::sin(x / 30.0 + phase) * std::cos((y - 130.0) / 40.0))
                           : scale * (2.0 + 6.0 * ((x * x) + (y - 140.0) * (y - 140.0)) / 3600.0 +
                                      phase * x / 60.0);
      g.values.push_back(reachable(x, y) ? v : std::numeric_limits<double>::quiet_NaN());
    }
  }
  return g;
}

so::HeatMapPanel heat(std::string title, so::FieldGrid f, std::string quantity, std::string unit,
                      so::ColorScale scale, int contours) {
  so::HeatMapPanel p;
  p.title = std::move(title);
  p.field = std::move(f);
  p.quantity = std::move(quantity);
  p.unit = std::move(unit);
  p.scale = scale;
  p.auto_contours = contours;
  p.overlays.push_back(
      {{{-40, 100}, {40, 100}, {40, 170}, {-40, 170}}, true, {255, 255, 255}, 0, true, ""});
  return p;
}

so::Figure workspace() {
  so::CategoryMapPanel p;
  p.title = "";
  constexpr int n = 241;
  for (int i = 0; i < n; ++i) p.x_mm.push_back(-150.0 + 300.0 * i / (n - 1));
  for (int i = 0; i < n; ++i) p.y_mm.push_back(0.0 + 250.0 * i / (n - 1));
  for (double y : p.y_mm) {
    for (double x : p.x_mm) {
      const double r = std::hypot(x, y - 120.0);
      p.codes.push_back(r > 120 ? 1 : (y < 40 && std::abs(x) > 30) ? 2 : std::abs(x) > 90 ? 3 : 0);
    }
  }
  p.categories = {{0, "reachable", so::qualitative_color(2)},
                  {1, "right limb open", so::qualitative_color(5)},
                  {2, "link collision", so::qualitative_color(1)},
                  {3, "singular", so::qualitative_color(3)}};
  p.overlays.push_back(
      {{{-80, 70}, {80, 70}, {80, 200}, {-80, 200}}, true, {0, 0, 0}, 3, false, "mapped region"});
  so::Figure f;
  f.title = "Workspace (θ_B = 0), coloured by reason";
  f.panels.push_back(std::move(p));
  return f;
}

so::Figure deflection(double scale) {
  so::Figure f;
  f.title = "Deflection of B, lumped model (F = 10 N)";
  f.columns = 2;
  f.height = kHeight * 3 / 4;
  const char* titles[] = {"(a) δx, with passive chain", "(b) δx, without passive chain",
                          "(c) δy, with passive chain", "(d) δy, without passive chain"};
  for (int i = 0; i < 4; ++i) {
    f.panels.push_back(heat(titles[i], field(scale * (1 + 0.3 * i), 0.5 * i, false),
                            i < 2 ? "δx" : "δy", "µm", {}, 6));
  }
  return f;
}

so::Figure frequency(double scale) {
  so::Figure f;
  f.title = "First natural frequency, lumped model";
  f.columns = 2;
  f.height = kHeight * 9 / 20;
  f.panels.push_back(
      heat("(a) f₁, with passive chain", field(scale, 0.2, false), "f₁", "Hz", {}, 6));
  f.panels.push_back(
      heat("(b) f₁, without passive chain", field(scale * 0.8, -0.2, false), "f₁", "Hz", {}, 6));
  return f;
}

so::Figure error(const std::string& title) {
  so::Figure f;
  f.title = title;
  f.columns = 2;
  f.height = kHeight * 3 / 4;
  so::ColorScale scale;
  scale.map = so::ColorMapKind::cool_warm;
  for (int i = 0; i < 4; ++i) {
    f.panels.push_back(heat("(" + std::string(1, char('a' + i)) + ") error, variant",
                            field(4.0 + i, 0.7 * i, true), "(lumped − FE) / FE", "%", scale, 0));
  }
  return f;
}

so::MechanismDrawing pose(double dx, double dy) {
  const Eigen::Vector2d a(-60, 0), b(60, 0), ka(-55 + dx, 75 + dy), kb(55 + dx, 75 + dy);
  const Eigen::Vector2d c(dx, 140 + dy), pl(-20, 0);
  so::MechanismDrawing d;
  d.links = {{a, ka}, {ka, c + pl}, {b, kb}, {kb, c - pl}, {c + pl, c - pl}, {{0, 0}, c}};
  d.joints = {ka, kb, c + pl, c - pl, c};
  d.ground = {a, b, {0, 0}};
  return d;
}

// 12 panels: 6 FE modes (a beam mesh of ~600 edges, deformed) beside 6 lumped modes.
so::Figure modes() {
  so::Figure f;
  f.title = "Lowest FE modes at x_B = 0 mm, y_B = 135 mm, with the paired lumped modes";
  f.columns = 4;
  const so::MechanismDrawing base = pose(0, 0);
  for (int j = 0; j < 6; ++j) {
    so::MechanismPanel fp;
    fp.view_min_mm = Eigen::Vector2d(-85, -20);
    fp.view_max_mm = Eigen::Vector2d(85, 170);
    fp.pose = base;
    for (const auto& [a, b] : base.links) {
      const int n = 24;
      const Eigen::Vector2d d = (b - a) / n;
      const Eigen::Vector2d nrm = Eigen::Vector2d(-d.y(), d.x()).normalized() * 3.0;
      for (int i = 0; i < n; ++i) {
        const Eigen::Vector2d p = a + d * i, q = p + d;
        const double s0 = static_cast<double>(i) / n, s1 = static_cast<double>(i + 1) / n;
        auto u = [&](double s) {
          return Eigen::Vector2d(6 * std::sin(std::numbers::pi * (j + 1) * s), 0);
        };
        using Edge = std::pair<Eigen::Vector2d, Eigen::Vector2d>;
        const Edge edges[] = {
            {p + nrm, q + nrm}, {p - nrm, q - nrm}, {p + nrm, p - nrm}, {p + nrm, q - nrm}};
        for (const auto& [e0, e1] : edges) {
          fp.mesh_mm.push_back({e0, e1});
          const double s = (e0 - p).dot(d) > 0.5 * d.squaredNorm() ? s1 : s0;
          fp.deformed_mm.push_back({e0 + u(s), e1 + u(s1)});
        }
      }
    }
    fp.pose_label = "mechanism at rest";
    fp.deformed_label = "FE mode";
    fp.title = "FE mode " + std::to_string(j + 1) + ": 182.4 Hz (share at B 0.83)";
    f.panels.push_back(fp);
    so::MechanismPanel lp;
    lp.view_min_mm = fp.view_min_mm;
    lp.view_max_mm = fp.view_max_mm;
    lp.pose = base;
    lp.pose_label = "mechanism at rest";
    lp.deformed_pose = pose(6.0 * (j % 2 ? 1 : -1), 3.0 * (j % 3));
    lp.deformed_label = "lumped mode";
    lp.title = "lumped mode " + std::to_string(j + 1) + ": 176.9 Hz (MAC 0.981)";
    f.panels.push_back(lp);
  }
  return f;
}

// The default map's eight figures, in the order compare::write_map_figures writes them.
const std::vector<std::pair<std::string, so::Figure>>& figure_set() {
  static const std::vector<std::pair<std::string, so::Figure>> set = {
      {"workspace", workspace()},
      {"deflection_lumped", deflection(20)},
      {"frequency_lumped", frequency(30)},
      {"deflection_fe", deflection(22)},
      {"frequency_fe", frequency(28)},
      {"error_deflection", error("Deflection error of the lumped model against finite elements")},
      {"error_frequency", error("First-frequency error of the lumped model")},
      {"modes", modes()},
  };
  return set;
}

const so::Figure& figure_at(int i) { return figure_set()[static_cast<std::size_t>(i)].second; }

void name_figure(benchmark::State& state, int i) {
  state.SetLabel(figure_set()[static_cast<std::size_t>(i)].first);
}

// Creating (and destroying) one OSMesa context; figures reuse one per thread.
void BM_Context(benchmark::State& state) {
  for (auto _ : state) {
    auto target = so::make_osmesa_target();
    benchmark::DoNotOptimize(target.get());
  }
}
BENCHMARK(BM_Context)->Unit(benchmark::kMillisecond);

// Layout into a scene: text measurement and rasterisation (cached after the first call),
// contour extraction, triangle generation.
void BM_Draw(benchmark::State& state) {
  const so::Figure& fig = figure_at(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(so::draw_figure(fig));
  name_figure(state, static_cast<int>(state.range(0)));
}
BENCHMARK(BM_Draw)->DenseRange(0, 7)->Unit(benchmark::kMillisecond);

// Contour lines alone (6 levels of a 101 x 41 field with an unreachable border).
void BM_Contours(benchmark::State& state) {
  const so::FieldGrid f = field(20, 0, false);
  const std::vector<double> levels = so::nice_ticks(45, 150, 6);
  for (auto _ : state) {
    for (double level : levels) benchmark::DoNotOptimize(so::contour_lines_to_boundary(f, level));
  }
}
BENCHMARK(BM_Contours)->Unit(benchmark::kMillisecond);

// GL: texture upload, rasterisation, MSAA resolve and read-back of a prepared scene.
void BM_Raster(benchmark::State& state) {
  const so::Scene scene = so::draw_figure(figure_at(static_cast<int>(state.range(0)))).scene;
  so::RenderTarget& target = so::thread_render_target();
  for (auto _ : state) benchmark::DoNotOptimize(so::render_scene(scene, target));
  name_figure(state, static_cast<int>(state.range(0)));
}
BENCHMARK(BM_Raster)->DenseRange(0, 7)->Unit(benchmark::kMillisecond);

// The CPU rasteriser (raster.hpp) on the same prepared scene: the pixels BM_Raster's GL path
// gives, up to anti-aliasing rounding.
void BM_CpuRaster(benchmark::State& state) {
  const so::Scene scene = so::draw_figure(figure_at(static_cast<int>(state.range(0)))).scene;
  so::Image image;
  for (auto _ : state) {
    so::raster_scene(scene, image);
    benchmark::DoNotOptimize(image.rgba.data());
  }
  name_figure(state, static_cast<int>(state.range(0)));
}
BENCHMARK(BM_CpuRaster)->DenseRange(0, 7)->Unit(benchmark::kMillisecond);

// Read-back alone: resolve + glReadPixels + flip of an already drawn 1600 x 1200 framebuffer.
void BM_ReadPixels(benchmark::State& state) {
  so::RenderTarget& target = so::thread_render_target();
  (void)so::render_figure(figure_at(0), target);
  for (auto _ : state) benchmark::DoNotOptimize(target.read_rgba());
}
BENCHMARK(BM_ReadPixels)->Unit(benchmark::kMillisecond);

// PNG encoding (libpng + zlib) of a rendered figure.
void BM_Encode(benchmark::State& state) {
  const so::Image image = so::render_figure(figure_at(static_cast<int>(state.range(0))));
  std::size_t bytes = 0;
  for (auto _ : state) {
    const auto png = so::encode_png(image);
    bytes = png.size();
    benchmark::DoNotOptimize(png.data());
  }
  state.counters["png_kB"] = static_cast<double>(bytes) / 1024.0;
  name_figure(state, static_cast<int>(state.range(0)));
}
BENCHMARK(BM_Encode)->DenseRange(0, 7)->Unit(benchmark::kMillisecond);

// The whole set as the map writes it: save_figure for each of the eight figures, in a fresh
// process's order, one set per repetition (run alone, the first pays the glyph cache's warm-up and,
// with GL, context creation). Argument 0: the CPU rasteriser (the default), 1: GL.
void BM_SaveSet(benchmark::State& state) {
  const auto renderer = state.range(0) == 0 ? so::Renderer::cpu : so::Renderer::gl;
  state.SetLabel(state.range(0) == 0 ? "cpu" : "gl");
  const char* env = std::getenv("STIFFMAP_BENCH_DIR");
  const std::filesystem::path dir = env != nullptr && *env != '\0'
                                        ? std::filesystem::path(env)
                                        : std::filesystem::temp_directory_path() / "stiffmap_bench";
  std::filesystem::create_directories(dir);
  for (auto _ : state) {
    for (const auto& [name, fig] : figure_set())
      so::save_figure(fig, dir / (name + ".png"), renderer);
  }
}
BENCHMARK(BM_SaveSet)->Arg(0)->Arg(1)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
