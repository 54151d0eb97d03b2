#include "mesh/batch.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <numbers>
#include <vector>

#include "mesh/stages.hpp"

namespace stiffmap::mesh {
namespace {

constexpr int W = fem::kLanes;

bool has(fem::LaneMask mask, int i) { return (mask >> i) & 1u; }

// Column c of lane i of an SoA block of n x cols vectors.
void gather(const double* soa, int n, int c, int i, double* out) {
  const double* s = soa + static_cast<std::size_t>(c) * n * W + i;
  for (int j = 0; j < n; ++j) out[j] = s[static_cast<std::size_t>(j) * W];
}
void scatter(const double* in, int n, int c, int i, double* soa) {
  double* s = soa + static_cast<std::size_t>(c) * n * W + i;
  for (int j = 0; j < n; ++j) s[static_cast<std::size_t>(j) * W] = in[j];
}

}  // namespace

bool batched(const Model& model) {
  return model.options.element_length <= 0 &&
         model.options.elements_per_link <= kBatchMaxElementsPerLink;
}

struct BatchData::Work {
  // One pair a variant: their patterns differ, and each keeps its symbolic analysis.
  std::array<fem::BatchLdlt, 2> factors, sturms;
  std::vector<double> k, m, f, f0, q, x, mx, sigma;
  fem::BatchModes modes;
  fem::PerLane<fem::Certificate> certificates;
  Eigen::MatrixXd fr, qr, uf, ku, rr, full, mxl;
};

BatchData::BatchData() : work(std::make_unique<Work>()) {}
BatchData::~BatchData() = default;
BatchData::BatchData(BatchData&&) noexcept = default;
BatchData& BatchData::operator=(BatchData&&) noexcept = default;

template <int N>
void Stages::solve_batch(const Model& model, BatchData& data, const mechanism::Data* const* poses,
                         int count, Variant v, const double* below_hz) {
  BatchData::Work& w = *data.work;
  data.one_pose = 0;
  for (int i = 0; i < count; ++i)
    prepare<N>(model, data.lanes[i].mesh(v), data.lanes[i].result(v), *poses[i], v);
  const auto mesh_of = [&](int i) -> Mesh& { return data.lanes[i].mesh(v); };
  const auto result_of = [&](int i) -> Result& { return data.lanes[i].result(v); };
  const auto one_pose = [&](int i) {
    data.one_pose |= fem::LaneMask{1} << i;
    mesh_of(i).clear_warm_start();  // cold, as the batch: nothing depends on the lane's past
    (void)solve_prepared<N>(model, mesh_of(i), result_of(i), below_hz[i]);
  };

  fem::BatchLdlt& factor = w.factors[static_cast<std::size_t>(v)];
  fem::BatchLdlt& sturm = w.sturms[static_cast<std::size_t>(v)];
  const fem::SparseMatrix& P = mesh_of(0).system().Kr();
  fem::LaneMask lanes = 0;
  for (int i = 0; i < count; ++i)
    if (fem::same_pattern(mesh_of(i).system().Kr(), P)) lanes |= fem::LaneMask{1} << i;
  // A batch of one pose runs batched too: a pose's numbers must not depend on its block.
  if (!factor.analyze(P)) lanes = 0;
  for (int i = 0; i < count; ++i)
    if (!has(lanes, i)) one_pose(i);
  if (!lanes) return;
  const int first = std::countr_zero(lanes);
  const int batch = std::popcount(lanes);
  const int n = static_cast<int>(P.rows());
  const std::size_t nnz = static_cast<std::size_t>(P.nonZeros());

  Clock::time_point t = Clock::now();
  // Lanes without a pose of this batch repeat the first one: every lane holds a valid system.
  w.k.resize(nnz * W);
  w.m.resize(nnz * W);
  for (int i = 0; i < W; ++i) {
    const int src = has(lanes, i) ? i : first;
    const fem::System& s = mesh_of(src).system();
    const double* kv = s.Kr().valuePtr();
    const double* mv = s.Mr().valuePtr();
    for (std::size_t j = 0; j < nnz; ++j) {
      w.k[j * W + i] = kv[j];
      w.m[j * W + i] = mv[j];
    }
  }
  factor.factorize(w.k.data(), nullptr, nullptr);
  const fem::PerLane<double> ratio = factor.min_pivot_ratio();
  const double pivot_tolerance = fem::CholeskyOptions{}.pivot_tolerance;
  for (int i = 0; i < count; ++i)
    if (has(lanes, i) && !(ratio[i] > pivot_tolerance)) lanes &= ~(fem::LaneMask{1} << i);
  const double factor_s = seconds_since(t) / batch;

  // The unit load cases, with one step of the natural-form refinement (as StaticSolver).
  const bool refine = model.options.refine;
  w.f.assign(static_cast<std::size_t>(n) * N * W, 0.0);
  w.q.assign(static_cast<std::size_t>(n) * N * W, 0.0);
  w.fr.resize(n, N);
  w.qr.resize(n, N);
  w.rr.resize(n, N);
  for (int i = 0; i < count; ++i) {
    if (!has(lanes, i)) continue;
    const Mesh& m = mesh_of(i);
    m.system().reduce(m.F_, w.fr);
    for (int c = 0; c < N; ++c) scatter(w.fr.col(c).data(), n, c, i, w.f.data());
  }
  w.f0 = w.f;
  for (int c = 0; c < N; ++c)
    factor.solve(w.f.data() + static_cast<std::size_t>(c) * n * W,
                 w.q.data() + static_cast<std::size_t>(c) * n * W);
  if (refine) {
    for (int i = 0; i < count; ++i) {
      if (!has(lanes, i)) continue;
      Mesh& m = mesh_of(i);
      const fem::System& sys = m.system();
      for (int c = 0; c < N; ++c) gather(w.q.data(), n, c, i, w.qr.col(c).data());
      sys.expand(w.qr, m.U_);
      w.ku.resize(sys.num_full(), N);
      sys.stiffness_product(m.U_, w.ku);
      w.ku = m.F_ - w.ku;
      sys.reduce(w.ku, w.rr);
      for (int c = 0; c < N; ++c) scatter(w.rr.col(c).data(), n, c, i, w.f.data());
    }
    for (int c = 0; c < N; ++c)
      factor.solve(w.f.data() + static_cast<std::size_t>(c) * n * W,
                   w.f.data() + static_cast<std::size_t>(c) * n * W);
  }
  fem::PerLane<double> static_residual{};
  for (int i = 0; i < count; ++i) {
    if (!has(lanes, i)) continue;
    Mesh& m = mesh_of(i);
    const fem::System& sys = m.system();
    for (int c = 0; c < N; ++c) {
      gather(w.q.data(), n, c, i, w.qr.col(c).data());
      if (refine) {
        gather(w.f.data(), n, c, i, w.rr.col(c).data());
        w.qr.col(c) += w.rr.col(c);
      }
    }
    sys.expand(w.qr, m.U_);
    if (model.options.certify) {
      // StaticSolver::relative_residual of this solution.
      for (int c = 0; c < N; ++c) gather(w.f0.data(), n, c, i, w.fr.col(c).data());
      w.ku.resize(sys.num_full(), N);
      sys.stiffness_product(m.U_, w.ku);
      sys.reduce(w.ku, w.rr);
      double worst = 0;
      for (int c = 0; c < N; ++c) {
        const double f = w.fr.col(c).norm();
        if (f > 0.0) worst = std::max(worst, (w.rr.col(c) - w.fr.col(c)).norm() / f);
      }
      static_residual[i] = worst;
    }
    read_statics<N>(model, m, w.qr, result_of(i));
  }
  const double statics_s = seconds_since(t) / batch;

  // The mode count below each pose's bound: Sturm counts of K - sigma M, all lanes at once.
  fem::PerLane<int> below;
  below.fill(-2);
  w.sigma.assign(W, 0.0);
  sturm.analyze(P);
  fem::LaneMask counting = 0;
  for (int i = 0; i < count; ++i)
    if (has(lanes, i) && below_hz[i] > 0) counting |= fem::LaneMask{1} << i;
  for (int p = 0; p < 4 && counting; ++p) {
    for (int i = 0; i < count; ++i) {
      if (!has(counting, i)) continue;
      const double om = 2 * std::numbers::pi * below_hz[i];
      w.sigma[i] = om * om * (1 + 1e-9 * (1 << p));
    }
    sturm.factorize(w.k.data(), w.m.data(), w.sigma.data(), counting);
    const fem::PerLane<int> neg = sturm.negative_pivots();
    for (int i = 0; i < count; ++i) {
      if (!has(counting, i)) continue;
      below[i] = neg[i];
      if (neg[i] >= 0) counting &= ~(fem::LaneMask{1} << i);
    }
  }
  fem::BatchEigenOptions eo;
  for (int i = 0; i < count; ++i) {
    if (!has(lanes, i)) continue;
    Result& res = result_of(i);
    if (below[i] != -2) res.modes_below = below[i];
    eo.num_modes[i] = mode_count(model, res, below[i]);
  }
  fem::batch_lanczos(factor, P, w.m.data(), eo, w.modes);
  for (int i = 0; i < count; ++i)
    if (has(lanes, i) && !has(w.modes.converged, i)) lanes &= ~(fem::LaneMask{1} << i);
  if (model.options.certify) {
    fem::batch_certify(P, w.k.data(), w.m.data(), w.modes, lanes, fem::EigenOptions{}.sturm_margin,
                       sturm, w.certificates);
    for (int i = 0; i < count; ++i)
      if (has(lanes, i) && w.certificates[i].status == fem::Certification::CountMismatch)
        lanes &= ~(fem::LaneMask{1} << i);
  }
  // M_r times every lane's modes at once, for the Rayleigh quotients.
  int kmax = 0;
  for (int i = 0; i < count; ++i)
    if (has(lanes, i)) kmax = std::max(kmax, static_cast<int>(w.modes.shapes[i].cols()));
  if (refine && kmax > 0) {
    w.x.assign(static_cast<std::size_t>(n) * kmax * W, 0.0);
    w.mx.resize(w.x.size());
    for (int i = 0; i < count; ++i) {
      if (!has(lanes, i)) continue;
      const Eigen::MatrixXd& x = w.modes.shapes[i];
      for (int c = 0; c < x.cols(); ++c) scatter(x.col(c).data(), n, c, i, w.x.data());
    }
    fem::batch_symv(P, w.m.data(), w.x.data(), w.mx.data(), kmax);
  }
  for (int i = 0; i < count; ++i) {
    if (!has(lanes, i)) continue;
    Mesh& m = mesh_of(i);
    Result& res = result_of(i);
    fem::Modes& modes = m.modes_;
    modes.eigenvalues = w.modes.eigenvalues[i];
    modes.shapes = w.modes.shapes[i];
    modes.shift = 0;
    modes.operations = w.modes.operations[i];
    modes.restarts = 0;
    modes.fallback = false;
    const int k = static_cast<int>(modes.shapes.cols());
    if (refine) {
      w.mxl.resize(n, k);
      for (int c = 0; c < k; ++c) gather(w.mx.data(), n, c, i, w.mxl.col(c).data());
    }
    // EigenSolver's sign convention: the largest component positive.
    for (int j = 0; j < k; ++j) {
      Eigen::Index r = 0;
      modes.shapes.col(j).cwiseAbs().maxCoeff(&r);
      if (modes.shapes(r, j) < 0.0) {
        modes.shapes.col(j) *= -1.0;
        if (refine) w.mxl.col(j) *= -1.0;
      }
    }
    modes.certificate = model.options.certify ? w.certificates[i] : fem::Certificate{};
    if (refine) fem::rayleigh_quotients(m.system(), w.mxl, w.full, modes);
    res.certificate = modes.certificate;
    res.certificate.static_residual = static_residual[i];
    if (res.certificate.certified() && static_residual[i] > fem::kStaticResidualBound)
      res.certificate.status = fem::Certification::Residual;
    res.status = fem::Status::success();
    (void)finish_modes<N>(m, res, refine ? &w.full : nullptr);
  }
  const double eigen_s = seconds_since(t) / batch;
  for (int i = 0; i < count; ++i) {
    if (!has(lanes, i)) continue;
    Seconds& s = result_of(i).seconds;
    s.factor = factor_s;
    s.statics = statics_s;
    s.eigen = eigen_s;
  }
  // The lanes dropped on the way (a pivot, no convergence, a Sturm count to retry).
  for (int i = 0; i < count; ++i) {
    const fem::LaneMask bit = fem::LaneMask{1} << i;
    if (!has(lanes, i) && !(data.one_pose & bit)) one_pose(i);
  }
}

template void Stages::solve_batch<2>(const Model&, BatchData&, const mechanism::Data* const*, int,
                                     Variant, const double*);
template void Stages::solve_batch<3>(const Model&, BatchData&, const mechanism::Data* const*, int,
                                     Variant, const double*);

void evaluate_batch(const Model& model, BatchData& data, const mechanism::Data* const* poses,
                    int count, Variant variant, const double* below_hz) {
  count = std::clamp(count, 0, W);
  if (count == 0) return;
  if (variant == Variant::Passive)
    Stages::solve_batch<3>(model, data, poses, count, variant, below_hz);
  else
    Stages::solve_batch<2>(model, data, poses, count, variant, below_hz);
}

}  // namespace stiffmap::mesh
