#pragma once

#include <cstdint>
#include <string>

namespace stiffmap::fem {

// Bounds of the residual checks, chosen from measured values (docs/fem.md, "Certificate").
// Static: ||K_r q - f_r|| / ||f_r|| per load case. Modes: ||K x - lambda M x|| / ||K x||.
inline constexpr double kStaticResidualBound = 1e-6;
inline constexpr double kModeResidualBound = 1e-6;

enum class Certification : std::uint8_t {
  NotChecked,     // EigenOptions::certify was off
  Certified,      // Sturm count = modes returned, every residual within its bound
  CountMismatch,  // after every retry, the Sturm count still differs from the modes returned
  Residual,       // a residual above its bound
  CountFailed,    // K - sigma M met a zero or non-finite pivot at every sigma tried
};

const char* to_string(Certification c);

// What was checked and found. `expected` modes were returned, `found` eigenvalues lie below
// `sigma` (the Sturm count; -1 when not counted), `retries` solves were redone.
struct Certificate {
  Certification status = Certification::NotChecked;
  int expected = 0;
  int found = -1;
  double sigma = 0;
  double mode_residual = 0;    // max over the modes returned
  double static_residual = 0;  // max over the load cases (filled by the caller of the statics)
  int retries = 0;

  bool certified() const { return status == Certification::Certified; }
  // Empty when certified; otherwise what failed with its numbers and bound.
  std::string reason() const;
};

}  // namespace stiffmap::fem
