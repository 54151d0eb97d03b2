#pragma once
// `stiffmap study`: configuration keys swept (one key, or a design over several: full
// factorial, Latin hypercube, Sobol; tied keys); the map of both models at every design point,
// reduced to error statistics, local-mode indicators and costs per point.
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "compare/grid.hpp"
#include "compare/map_result.hpp"
#include "io/config.hpp"
#include "jobs/ranks.hpp"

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

// One --param KEY with exactly one of --values a,b,c, --scale A:B:N or --range A:B.
struct StudyParamSpec {
  std::string key, values, scale, range;
};

// The design as the options gave it.
struct StudyDesignSpec {
  std::vector<StudyParamSpec> params;
  std::vector<std::string> ties;  // "A=B" or "A=F*B": A = F times B at every design point
  long long samples = -1;         // --samples; -1: not given
  std::string design;             // --design: "lhs" (default with --range) or "sobol"
  std::uint64_t seed = 1;         // --seed (lhs)
  bool seed_given = false;
};

struct StudyPoint {
  std::vector<std::string> text;  // per StudyDesign::keys, as given to Config::set
  std::vector<double> number;     // NaN for a non-numeric key
  double multiplier = 0;          // single-key --scale only; NaN otherwise
};

struct StudyTie {
  std::string key, source;
  double factor = 1;
};

struct StudyDesign {
  // "values" / "scale": one key, today's study.csv layout (index,key,value,multiplier,folder);
  // "factorial", "lhs", "sobol": one column per key (index,folder,KEY...).
  std::string kind;
  std::vector<std::string> keys;  // the varied keys, then the tied ones
  std::size_t varied = 0;         // keys[0, varied) are varied
  std::vector<StudyTie> ties;
  std::vector<std::string> tie_text;        // as given to --tie
  std::vector<std::size_t> levels;          // factorial: the number of levels of each varied key
  std::vector<std::vector<double>> ranges;  // lhs/sobol: {a, b} per varied key
  long long samples = 0;
  std::uint64_t seed = 0;
  std::vector<StudyPoint> points;
  bool single_key() const { return kind == "values" || kind == "scale"; }
};

// The design points. Every point is applied (its ties too) and the whole configuration checked
// here, so that a bad one fails before anything runs. Throws ConfigError or
// std::invalid_argument naming the option, the value and the fix.
StudyDesign study_design(const io::Config& config, const StudyDesignSpec& spec);

// The design of a single-key study from study_values.
StudyDesign single_key_design(const std::string& key, const std::vector<StudyValue>& values,
                              bool scaled);

struct StudyOptions {
  // Either a design, or (kept for callers of the single-key form) key and values.
  StudyDesign design;
  std::string key;
  std::vector<StudyValue> values;
  bool scaled = false;  // --scale: the figure's x axis is logarithmic
  compare::Grid grid;
  std::string grid_spec;
  int threads = 0;  // 0 = all cores
  std::string out_dir = "results/study";
  bool progress = true;
  bool figures = true;
  // Keep the design points whose map folder is complete and reads back checked, finish the
  // interrupted one (map --resume) and run the rest. The folder must hold the same study.
  bool resume = false;
  // Asked between values and between poses, besides SIGINT/SIGTERM: true stops the run.
  std::function<bool(std::size_t values_done)> stop;
  // An MPI run (cluster/): design points handed out to every rank, each mapped whole on one rank
  // with its threads; rank 0 writes every file. Null: one process.
  Ranks* ranks = nullptr;
};

struct StudyOutcome {
  bool complete = false;
  bool interrupted = false;
  std::size_t values = 0;
  std::size_t values_done = 0;  // rows of study.csv
  // Design points whose map has an FE result not certified or failed.
  std::size_t fe_uncertified_points = 0;
  double seconds = 0;
  nlohmann::json summary;
  std::vector<std::string> files;
};

StudyOutcome run_study(const io::Config& config, const StudyOptions& options);

// One value's metrics from its map's records and the map summary's timing medians (see
// docs/studies.md).
nlohmann::json study_metrics(const compare::MapResult& map, const nlohmann::json& timing_us);

}  // namespace stiffmap::jobs
