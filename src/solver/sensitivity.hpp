#pragma once
// Post-optimal sensitivities (src/problem/README.md §14): for a case field θ, by the envelope
// theorem at a regular optimum, dJ*/dθ = ∂L/∂θ at the optimum's fixed (x*, λ*, z*), with
//   L(θ) = f(x*; θ) + Σ_i λ_i (g_i(x*; θ) − b_i(θ)) + Σ_j z_L,j x_L,j(θ) − Σ_j z_U,j x_U,j(θ)
// (b_i the bound of row i on its multiplier's side), differenced over the case rebuilt with θ
// moved: no re-solve, a few evaluations at x*.
#include <optional>
#include <string>
#include <vector>

#include "model/model.hpp"
#include "problem/case.hpp"
#include "solver/solve.hpp"

namespace motopt::solver {

/// Sensitivity::method of a value: L at θ ± h, or at θ, θ + s, θ + 2s (s = ±h) on the side the
/// case accepts when θ − h or θ + h is refused (a scale at 0, cr at 0).
inline constexpr const char* kCentralDifference = "lagrangian_central_difference";
inline constexpr const char* kOneSidedDifference = "lagrangian_one_sided_difference";

/// A bound (a row's or a variable's, equalities and fixed variables aside) is weakly active when
/// its slack s is at most kWeakSlack (in its own units: rad, m, s, fractions of an envelope or of
/// the weight) and its multiplier at most kWeakMultiplier · max(1, |J*|) per those units: it may
/// change activity as θ moves (dJ*/dθ then has a kink), and Ipopt's multiplier is least accurate
/// there. A bound with both within kUndecidedFactor of those is undecided at the solve's
/// tolerance (s·|λ| ≈ μ at Ipopt's end): noted, not irregular (src/problem/README.md §14).
inline constexpr double kWeakSlack = 1e-4;
inline constexpr double kWeakMultiplier = 1e-4;
inline constexpr double kUndecidedFactor = 100.0;

/// Why `field` can have no sensitivity in case `c` (it is not a dotted path to a floating-point
/// number of the resolved case), or nullopt when it can.
std::optional<std::string> sensitivity_field_problem(const problem::Case& c, const std::string& field);

/// dJ*/dθ at the optimum `r` of case `c` (solved with `model`) for each field, in order, a
/// repeated field once. A field without a value gets NaN and a note; nothing throws for one field.
/// The model is reused unless θ changes the robot (robot.urdf, robot.actuators, robot.support_link).
std::vector<Sensitivity> sensitivities(const problem::Case& c, const Model& model, const SolveResult& r,
                                       const std::vector<std::string>& fields);

}  // namespace motopt::solver
