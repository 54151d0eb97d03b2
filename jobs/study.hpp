#pragma once
// `stiffmap study`: one configuration key swept; the map of both models at every value, reduced
// to error statistics, local-mode indicators and costs per value.
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "compare/grid.hpp"
#include "compare/map_result.hpp"
#include "io/config.hpp"

namespace stiffmap::jobs {

struct StudyValue {
  std::string text;       // as given to Config::set
  double number = 0;      // NaN for a non-numeric key
  double multiplier = 0;  // of the key's current value (--scale); NaN for --values
};

// The values of `key` from "--values a,b,c" or "--scale A:B:N" (exactly one non-empty). Every
// value is applied and checked here, so that a bad one fails before anything runs. Throws
// ConfigError (unknown key, with the nearest valid one; a value the key rejects) or
// std::invalid_argument (malformed --values/--scale), naming the option and the fix.
std::vector<StudyValue> study_values(const io::Config& config, const std::string& key,
                                     const std::string& values, const std::string& scale);

struct StudyOptions {
  std::string key;
  std::vector<StudyValue> values;
  bool scaled = false;  // --scale: the figure's x axis is logarithmic
  compare::Grid grid;
  std::string grid_spec;
  int threads = 0;  // 0 = all cores
  std::string out_dir = "results/study";
  bool progress = true;
  bool figures = true;
  // Asked between values and between poses, besides SIGINT/SIGTERM: true stops the run.
  std::function<bool(std::size_t values_done)> stop;
};

struct StudyOutcome {
  bool complete = false;
  bool interrupted = false;
  std::size_t values = 0;
  std::size_t values_done = 0;  // rows of study.csv
  double seconds = 0;
  nlohmann::json summary;
  std::vector<std::string> files;
};

StudyOutcome run_study(const io::Config& config, const StudyOptions& options);

// One value's metrics from its map's records and the map summary's timing medians (see
// docs/studies.md).
nlohmann::json study_metrics(const compare::MapResult& map, const nlohmann::json& timing_us);

}  // namespace stiffmap::jobs
