#pragma once
// The user-facing configuration: keys carry their units (links.l1.length_mm, material.E_GPa);
// values are kept exactly as the user gave them, and converted to SI once by settings().
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include "compare/settings.hpp"

namespace stiffmap::io {

using compare::Settings;

// A rejected configuration: the message names the key, the value given and what is allowed.
struct ConfigError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

using Value = std::variant<double, std::int64_t, std::string>;

class Config {
 public:
  // The built-in defaults: Table 1 plus MODEL.md's assumed values.
  static Config defaults();

  // Overrides from a TOML file / from "key=value"; throw ConfigError.
  void load_file(const std::string& path);
  void load_string(const std::string& toml_text, const std::string& source = "<string>");
  void set(const std::string& assignment);
  void set(const std::string& key, const std::string& value);

  const Value& get(const std::string& key) const;
  double number(const std::string& key) const;
  std::int64_t integer(const std::string& key) const;
  const std::string& text(const std::string& key) const;

  // The full configuration as TOML, one commented key a line: load_string(to_toml()) gives
  // back an identical Config.
  std::string to_toml() const;

  static const std::vector<std::string>& keys();

  bool operator==(const Config&) const = default;

 private:
  std::map<std::string, Value> values_;
};

// Converts to SI and checks what single keys cannot: throws ConfigError (e.g. a geometry
// that cannot close anywhere).
Settings settings(const Config& config);

}  // namespace stiffmap::io
