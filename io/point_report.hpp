#pragma once
// The `stiffmap point` report: the pose, its joints and the results of every model computed,
// as a JSON document (SI) and as a table for people (units on every number).
#include <nlohmann/json.hpp>
#include <string>

#include "compare/evaluate.hpp"
#include "io/config.hpp"

namespace stiffmap::io {

// Evaluates the pose B = (x, y) m, theta_B = 0, with every model the evaluator computes.
compare::PoseResult evaluate_point(const compare::Settings& settings, double x_m, double y_m);

// {"pose", "reachable", "joints", "lumped": {"passive", "no_passive"}} when reachable;
// {"pose", "reachable": false, "reason": "<sentence>"} otherwise. Models or variants not
// computed are left out.
nlohmann::ordered_json point_json(const compare::Settings& settings,
                                  const compare::PoseResult& result);
nlohmann::ordered_json point_json(const compare::Settings& settings, double x_m, double y_m);

// The same as a readable table; unreachable poses give one sentence with the reason.
std::string point_text(const compare::Settings& settings, const compare::PoseResult& result);

}  // namespace stiffmap::io
