#pragma once
// The `stiffmap point` report: the pose, its joints and the results of every model computed,
// as a JSON document (SI) and as a table for people (units on every number).
#include <nlohmann/json.hpp>
#include <string>

#include "compare/evaluate.hpp"
#include "io/config.hpp"

namespace stiffmap::io {

// {"pose", "reachable", "joints", "lumped": {"passive", "no_passive"}, "fe": {...}} when
// reachable; {"pose", "reachable": false, "reason": "<sentence>"} otherwise. Each FE variant
// carries "certified" and its "certificate"; a variant that failed is {"error": "..."} (FE:
// and "certified": false). Variants not asked for are left out.
nlohmann::ordered_json point_json(const compare::Settings& settings,
                                  const compare::PoseRecord& result);

// Every FE variant of a reachable pose computed and certified (none failed).
bool fe_certified(const compare::PoseRecord& result);

// The same as a readable table; unreachable poses give one sentence with the reason.
std::string point_text(const compare::Settings& settings, const compare::PoseRecord& result);

}  // namespace stiffmap::io
