#pragma once
// A map folder read back: summary.json (the manifest: grid, selection, configuration and the
// last checkpoint) and map.csv and timings.csv through the column tables into typed records,
// one grid line at a time, so that a folder of millions of poses is checked in bounded memory.
// `render` and `map --resume` read folders here, and nowhere else.
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "compare/map_result.hpp"

namespace stiffmap::io {

// What `stiffmap map` last made durable: the first `lines` grid lines, ending at these sizes.
struct Checkpoint {
  std::size_t lines = 0;
  std::uint64_t map_bytes = 0, timings_bytes = 0;
};

struct MapManifest {
  compare::Settings settings;
  compare::Selection selection;
  compare::Grid grid;
  std::string configuration_toml;
  nlohmann::json summary;
  bool complete = false;  // summary.json says every line is in the files
  Checkpoint checkpoint;  // complete: every line
};

// The settings of a configuration stored in a summary (`file`, for messages). Throws ReadError
// when it is not a valid configuration.
compare::Settings stored_settings(const std::string& configuration_toml, const std::string& file);

// summary.json of `dir`. Throws ReadError naming the file and the cause.
MapManifest read_map_manifest(const std::string& dir);

struct RowsRead {
  std::size_t lines = 0;  // whole grid lines read and checked, from the first
  Checkpoint end;         // the files' sizes at the end of those lines
  std::string dropped;    // a torn or partial tail past the checkpoint (tolerant reads)
};

using LineSink = std::function<void(std::size_t iy, const std::vector<compare::PoseRecord>&,
                                    const std::vector<compare::PoseTiming>&)>;

// Reads map.csv and timings.csv of a folder in grid order, checking every row (its pose is the
// grid's pose at that index, every cell parses, every derived cell follows from the values,
// both files agree) and handing each whole grid line to `line`. Damage inside the checkpoint
// throws ReadError naming the file and line. With `tolerant`, what follows the checkpoint may be
// cut short by a crash: reading stops at the first row that is torn, missing or unreadable there,
// and `dropped` says what was left out (the caller truncates the files to `end`).
RowsRead read_map_rows(const std::string& dir, const MapManifest& manifest, bool tolerant,
                       const LineSink& line);

struct MapFolder {
  compare::MapResult map;  // the lines found in map.csv marked done
  std::string configuration_toml;
  nlohmann::json summary;
};

// The whole folder in memory (small maps: tests, studies). Throws ReadError.
MapFolder read_map_folder(const std::string& dir);

}  // namespace stiffmap::io
