#include "io/record_bytes.hpp"

#include <type_traits>

namespace stiffmap::io {
namespace {

using compare::PoseRecord;
using compare::VariantResult;

// A field added to the record must be added here too: these sizes say when one was (g++ 12,
// libstdc++, x86-64; tests/io/test_record_bytes.cpp compares every field after a round trip).
static_assert(sizeof(VariantResult) == 552, "VariantResult changed: update record_bytes.cpp");
static_assert(sizeof(PoseRecord) == 2480, "PoseRecord changed: update record_bytes.cpp");

constexpr std::uint64_t kLayout = 0x73746d7032ULL;  // "stmp2"

template <class T>
void pod(ByteWriter& w, const T& v) {
  static_assert(std::is_trivially_copyable_v<T>);
  w.raw(&v, sizeof v);
}
template <class T>
void pod(ByteReader& r, T& v) {
  static_assert(std::is_trivially_copyable_v<T>);
  r.raw(&v, sizeof v);
}

template <class T>
void vec(ByteWriter& w, const std::vector<T>& v) {
  w.u64(v.size());
  w.raw(v.data(), v.size() * sizeof(T));
}
template <class T>
void vec(ByteReader& r, std::vector<T>& v) {
  const std::uint64_t n = r.u64();
  if (n > (std::uint64_t{1} << 32))
    throw std::runtime_error("a record's vector of " + std::to_string(n));
  v.resize(n);
  r.raw(v.data(), v.size() * sizeof(T));
}

// Fixed-size Eigen objects are not trivially copyable by the standard's rule; their doubles are.
template <class M>
void fixed(ByteWriter& w, const M& m) {
  w.raw(m.data(), sizeof(double) * M::SizeAtCompileTime);
}
template <class M>
void fixed(ByteReader& r, M& m) {
  r.raw(m.data(), sizeof(double) * M::SizeAtCompileTime);
}

void mat(ByteWriter& w, const Eigen::MatrixXd& m) {
  w.u64(static_cast<std::uint64_t>(m.rows()));
  w.u64(static_cast<std::uint64_t>(m.cols()));
  w.raw(m.data(), static_cast<std::size_t>(m.size()) * sizeof(double));
}
void mat(ByteReader& r, Eigen::MatrixXd& m) {
  const std::uint64_t rows = r.u64(), cols = r.u64();
  if (rows > (1u << 20) || cols > (1u << 20)) throw std::runtime_error("a record's matrix");
  m.resize(static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(cols));
  r.raw(m.data(), static_cast<std::size_t>(m.size()) * sizeof(double));
}

template <class IO, class V>
void variant(IO& io, V& v) {
  pod(io, v.computed);
  fixed(io, v.deflection);
  fixed(io, v.compliance);
  vec(io, v.frequencies_hz);
  mat(io, v.platform_modes);
  vec(io, v.matched_to_lumped);
  vec(io, v.mac);
  vec(io, v.platform_share);
  mat(io, v.member_energy);
  vec(io, v.mode_part);
  vec(io, v.mode_part_share);
  pod(io, v.lowest_changed);
  mat(io, v.mode_shapes);  // empty once a map's line is computed (drop_mode_shapes)
  mat(io, v.mass_mode_shapes);
  vec(io, v.frequency_disc_rel);
  pod(io, v.deflection_disc_rel);
  pod(io, v.disc_seconds);
  pod(io, v.certified);
  pod(io, v.certificate);
  pod(io, v.modes_below);
  pod(io, v.dofs);
  pod(io, v.elements);
  pod(io, v.nodes);
  pod(io, v.k7);
  pod(io, v.seconds);
  pod(io, v.stages);
}

template <class IO, class P>
void record(IO& io, P& p) {
  pod(io, p.x_mm);
  pod(io, p.y_mm);
  pod(io, p.reason);
  pod(io, p.joints.q1);
  pod(io, p.joints.q2);
  pod(io, p.joints.phi);
  pod(io, p.joints.cursor_length);
  auto& j = p.joints.points;
  for (auto* point :
       {&j.O1, &j.O2, &j.A1, &j.A2, &j.B, &j.B1, &j.B2, &j.P7, &j.P8, &j.C7, &j.C8, &j.C6})
    fixed(io, *point);
  pod(io, p.ik_seconds);
  for (auto& model : p.r)
    for (auto& v : model) variant(io, v);
}

}  // namespace

void write_record(ByteWriter& w, const PoseRecord& p) {
  w.u64(kLayout);
  record(w, p);
  for (const auto& model : p.r)
    for (const auto& v : model) w.text(v.error);
}

PoseRecord read_record(ByteReader& r) {
  if (r.u64() != kLayout) throw std::runtime_error("a pose record of another layout");
  PoseRecord p;
  record(r, p);
  for (auto& model : p.r)
    for (auto& v : model) v.error = r.text();
  return p;
}

}  // namespace stiffmap::io
