#pragma once
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace stiffmap::plots {

// convergence.png and cost_accuracy.png from a convergence summary; returns the files written.
std::vector<std::string> write_convergence_figures(const std::string& dir,
                                                   const nlohmann::json& summary);

}  // namespace stiffmap::plots
