// libFuzzer harness: bytes as map.csv read back (`render`, `map --resume`): the CSV parser and
// the column table's row reader. The first byte picks the selection, as summary.json would.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_check.hpp"
#include "io/columns.hpp"
#include "io/csv.hpp"

using namespace stiffmap;

namespace {

double platform_half_length() {
  static const double l5 = io::settings(io::Config::defaults()).mech.link[5].length;
  return l5;
}

std::vector<std::string> cells_of(const std::string& line) {
  const io::CsvTable t = io::parse_csv("header\n" + line + "\n");
  return t.rows.empty() ? std::vector<std::string>{} : t.rows[0];
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  compare::Selection s;
  s.lumped = data[0] & 1 || !(data[0] & 2);
  s.fe = data[0] & 2;
  s.passive = data[0] & 4 || !(data[0] & 8);
  s.no_passive = data[0] & 8;
  const int modes = 1 + (data[0] >> 4) % 8;
  const io::MapTable table(s, modes, platform_half_length());
  const io::CsvTable csv =
      io::parse_csv(std::string(reinterpret_cast<const char*>(data) + 1, size - 1));
  for (std::size_t r = 0; r < csv.rows.size(); ++r) {
    compare::PoseRecord p;
    try {
      p = table.read(csv.rows[r], "map.csv", csv.lines[r]);
    } catch (const io::ReadError&) {
      continue;
    }
    try {
      (void)table.read(cells_of(table.row(p)), "row()", 1);
    } catch (const io::ReadError& e) {
      std::fprintf(stderr, "%s\n", e.what());
      fuzz::broken("a row read back writes out as a row that reads back");
    }
  }
  return 0;
}
