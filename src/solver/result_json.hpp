#pragma once
// SolveResult ⇄ JSON: the result file of `motopt solve` and the message a study worker sends back.
#include <nlohmann/json.hpp>

#include "solver/solve.hpp"

namespace motopt::solver {

/// Everything of a result, including the optimal variables and multipliers (for warm starts) and
/// the iteration log. `model` names the joints of the parameter table.
nlohmann::ordered_json result_to_json(const SolveResult& r, const Model& model, bool with_multipliers = true);
/// Inverse of result_to_json. Throws std::runtime_error on a malformed document.
SolveResult result_from_json(const nlohmann::json& j);

}  // namespace motopt::solver
