// libFuzzer harness: bytes as a TOML configuration file (`--config FILE`).
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_check.hpp"

using namespace stiffmap;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  io::Config config = io::Config::defaults();
  try {
    config.load_string(text, "fuzz.toml");
  } catch (const io::ConfigError&) {
    if (!(config == io::Config::defaults())) fuzz::broken("a rejected file changes nothing");
    return 0;
  }
  fuzz::check_accepted(config);
  return 0;
}
