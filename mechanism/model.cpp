#include "mechanism/model.hpp"

#include <cmath>
#include <stdexcept>

namespace stiffmap::mechanism {
namespace {

const Params& checked(const Params& p) {
  validate(p);
  if (std::abs(p.link[7].length - p.link[8].length) > 1e-12 * p.link[7].length)
    throw std::invalid_argument("links 7 and 8 must have the same length (a parallelogram)");
  return p;
}

// The whole length of link i: the platform and the coupler are 2 L5 and 2 L6 long.
double whole_length(const Params& p, int i) {
  return (i == 5 || i == 6) ? 2 * p.link[i].length : p.link[i].length;
}

std::array<double, 9> masses(const Params& p) {
  std::array<double, 9> m{};
  for (int i = 1; i <= 8; ++i) m[i] = p.link[i].mass;
  return m;
}

std::array<double, 9> com_distances(const Params& p) {
  std::array<double, 9> r{};
  for (int i = 1; i <= 8; ++i) r[i] = (i == 5 || i == 6) ? 0.0 : 0.5 * p.link[i].length;
  return r;
}

std::array<double, 9> rotary_inertias(const Params& p) {
  std::array<double, 9> I{};
  for (int i = 1; i <= 8; ++i) {
    const double l = whole_length(p, i);
    I[i] = p.link[i].mass * l * l / 12;
  }
  return I;
}

std::array<double, 6> actuator_springs(const Params& p) {
  const auto series = [&](double k) {
    return std::isinf(p.actuator_stiffness) ? k : 1 / (1 / k + 1 / p.actuator_stiffness);
  };
  const auto& l = p.link;
  return {series(3 * p.E * l[1].inertia / l[1].length),
          series(3 * p.E * l[3].inertia / l[3].length),
          p.E * l[1].area / l[1].length,
          p.E * l[3].area / l[3].length,
          p.E * l[2].area / l[2].length,
          p.E * l[4].area / l[4].length};
}

}  // namespace

Model::Model(const Params& p)
    : params(checked(p)),
      L0(p.L0),
      L1(p.link[1].length),
      L2(p.link[2].length),
      L3(p.link[3].length),
      L4(p.link[4].length),
      L5(p.link[5].length),
      L6(p.link[6].length),
      L7(p.link[7].length),
      L8(p.link[8].length),
      yP(p.yP),
      O1(p.L0, 0),
      O2(-p.L0, 0),
      P7(-p.link[6].length, p.yP),
      P8(p.link[6].length, p.yP),
      mass(masses(p)),
      r(com_distances(p)),
      Iz(rotary_inertias(p)),
      k(actuator_springs(p)),
      k7_a(1 / (2 * L6 * p.E * p.link[6].area)),
      k7_b((L7 / (p.E * p.link[7].area) + L8 / (p.E * p.link[8].area)) / (4 * L6 * L6)),
      k7_c(L6 / (6 * p.E * p.link[6].inertia)),
      sin_min(p.singular_sin_min) {}

double Model::k7(double phi) const { return k7(std::sin(phi), std::cos(phi)); }

double Model::k7(double s, double c) const { return s * s / (k7_a * c * c + k7_b + k7_c * s * s); }

}  // namespace stiffmap::mechanism
