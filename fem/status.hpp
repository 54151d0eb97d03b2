#pragma once

#include <stdexcept>
#include <string>
#include <utility>

namespace stiffmap::fem {

enum class StatusCode {
  Ok,
  Mechanism,            // K_r singular: the constraints leave a free motion
  NotPositiveDefinite,  // negative pivot that is not a mere rounding of zero
  NoConvergence,        // iterative eigen solver did not converge
  NumericalIssue,       // any other failure reported by CHOLMOD, Spectra or Eigen
  InvalidArgument,
};

const char* to_string(StatusCode code);

// Result of a solve. The message is only filled on failure, so success costs no allocation.
struct [[nodiscard]] Status {
  StatusCode code = StatusCode::Ok;
  std::string message;

  static Status success() { return {}; }
  static Status failure(StatusCode c, std::string msg) { return {c, std::move(msg)}; }
  bool ok() const { return code == StatusCode::Ok; }
  explicit operator bool() const { return ok(); }
};

// Thrown for malformed models (bad indices, conflicting constraints): programming errors, not
// configuration-dependent numerical outcomes.
class ModelError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

}  // namespace stiffmap::fem
