#pragma once
// What every harness asserts beyond "no crash": a property broken is reported as a crash.
#include <cstdio>
#include <cstdlib>

#include "io/config.hpp"

namespace stiffmap::fuzz {

[[noreturn]] inline void broken(const char* property) {
  std::fprintf(stderr, "fuzz: property broken: %s\n", property);
  std::abort();
}

// An accepted configuration prints as TOML that loads back to the same configuration, and then
// converts to settings or is rejected with a ConfigError (an escaping exception of any other
// type ends the fuzzer as a crash).
inline void check_accepted(const io::Config& config) {
  if (config == io::Config::defaults()) return;
  io::Config again = io::Config::defaults();
  try {
    again.load_string(config.to_toml(), "to_toml()");
  } catch (const io::ConfigError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    broken("to_toml() of an accepted configuration loads back");
  }
  if (!(again == config)) broken("load_string(to_toml()) gives the same configuration");
  try {
    (void)io::settings(config);
  } catch (const io::ConfigError&) {
  }
}

}  // namespace stiffmap::fuzz
