// libFuzzer harness: bytes as `--set KEY=VALUE` assignments, one a line.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_check.hpp"

using namespace stiffmap;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  io::Config config = io::Config::defaults();
  for (std::size_t a = 0; a <= text.size();) {
    const std::size_t b = std::min(text.find('\n', a), text.size());
    const io::Config before = config;
    try {
      config.set(text.substr(a, b - a));
    } catch (const io::ConfigError&) {
      if (!(config == before)) fuzz::broken("a rejected --set changes nothing");
    }
    a = b + 1;
  }
  fuzz::check_accepted(config);
  return 0;
}
