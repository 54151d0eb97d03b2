#pragma once
// The error budget of one pose for `stiffmap point X Y --budget`: the ladder as a table, and as
// JSON ("budget": one object a rung, in ladder order, each variant with the keys of point's
// lumped variant objects).
#include <nlohmann/json.hpp>
#include <string>

#include "compare/budget.hpp"

namespace stiffmap::io {

nlohmann::ordered_json budget_json(const compare::BudgetRecord& b);
std::string budget_text(const compare::BudgetRecord& b);

}  // namespace stiffmap::io
