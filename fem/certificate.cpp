#include "fem/certificate.hpp"

#include <cstdio>

namespace stiffmap::fem {

const char* to_string(Certification c) {
  switch (c) {
    case Certification::NotChecked:
      return "not checked";
    case Certification::Certified:
      return "certified";
    case Certification::CountMismatch:
      return "Sturm count mismatch";
    case Certification::Residual:
      return "residual above bound";
    case Certification::CountFailed:
      return "Sturm count failed";
  }
  return "?";
}

std::string Certificate::reason() const {
  char buf[320];
  switch (status) {
    case Certification::Certified:
      return {};
    case Certification::NotChecked:
      return "not checked";
    case Certification::CountMismatch:
      std::snprintf(buf, sizeof buf,
                    "Sturm count: %d eigenvalues below sigma = %.9g, %d modes returned (after %d "
                    "retries)",
                    found, sigma, expected, retries);
      return buf;
    case Certification::CountFailed:
      std::snprintf(buf, sizeof buf,
                    "Sturm count: L D L^T of K - sigma M met a zero or non-finite pivot near "
                    "sigma = %.9g",
                    sigma);
      return buf;
    case Certification::Residual:
      if (static_residual > kStaticResidualBound)
        std::snprintf(buf, sizeof buf,
                      "static residual ||K u - f|| / ||f|| = %.3g above the bound %.0e (round-off "
                      "in K: use a coarser mesh)",
                      static_residual, kStaticResidualBound);
      else
        std::snprintf(buf, sizeof buf,
                      "mode residual ||K x - lambda M x|| / ||K x|| = %.3g above the bound %.0e",
                      mode_residual, kModeResidualBound);
      return buf;
  }
  return {};
}

}  // namespace stiffmap::fem
