#pragma once
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace stiffmap::plots {

struct StudyAxis {
  std::string key;             // the configuration key swept
  std::vector<double> values;  // its values, NaN where not numeric (then the axis numbers them)
  bool scaled = false;         // --scale: logarithmic x axis
  std::size_t poses = 0;       // per map
};

// study.png from the study's rows (one JSON object of metrics per value); returns the files.
std::vector<std::string> write_study_figure(const std::string& dir, const StudyAxis& axis,
                                            const nlohmann::json& rows);

// A study over one or more keys, for write_study_figures.
struct StudyDesignAxes {
  std::vector<std::string> keys;  // the varied keys, then the tied ones
  std::size_t varied = 1;
  bool factorial = true;                    // every combination of levels (else sampled points)
  std::vector<std::size_t> levels;          // factorial: levels per varied key
  bool scaled = false;                      // single key with --scale: logarithmic x axis
  std::size_t poses = 0;                    // per map
  std::vector<std::vector<double>> values;  // per row of `rows`, per key; NaN if not numeric
};

// The study's figures: one varied key, study.png as write_study_figure draws it (sampled values
// sorted along x); two keys of a factorial, study.png with the metrics over key 1, one line per
// level of key 2; otherwise (more keys, or a sampled design of two or more) study_pairs.png, a
// scatter matrix of each metric against each varied key. Returns the files written.
std::vector<std::string> write_study_figures(const std::string& dir, const StudyDesignAxes& axes,
                                             const nlohmann::json& rows);

}  // namespace stiffmap::plots
