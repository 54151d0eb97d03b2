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

}  // namespace stiffmap::plots
