#pragma once
// One case → one Ipopt solve (limited-memory BFGS, exact sparse Jacobian) → a result.
#include <functional>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "model/model.hpp"
#include "problem/case.hpp"
#include "problem/motion_problem.hpp"

namespace motopt::solver {

struct IterationLog {
  int iter = 0;
  bool restoration = false;
  double objective = 0, inf_pr = 0, inf_du = 0, mu = 0, alpha_pr = 0;
  double wall = 0;  // s since the solve started
};

/// A previous solution to start from (warm start), with its bound and constraint multipliers.
struct WarmStart {
  std::vector<double> x, z_L, z_U, lambda;
};

struct SolveOptions {
  std::function<void(const IterationLog&)> on_iteration;  // progress, called from the solve
  /// Polled once per iteration; true ends the solve with status User_Requested_Stop.
  std::function<bool()> should_stop;
  std::optional<WarmStart> warm_start;
};

/// A solve that gives no result: Ipopt ended with one of its error statuses (invalid number,
/// exception, problem definition, memory), or the solution it returned is not finite.
class SolveFailed : public std::runtime_error {
 public:
  explicit SolveFailed(const std::string& what) : std::runtime_error(what) {}
};

/// dJ*/dθ of the optimum for one case field θ (solver/sensitivity.hpp; src/problem/README.md §14).
struct Sensitivity {
  std::string field;   // dotted path into the case, e.g. friction.cr
  double value = std::numeric_limits<double>::quiet_NaN();  // criterion units per unit of θ; NaN: none
  std::string method;  // "lagrangian_central_difference", "lagrangian_one_sided_difference"; "" without a value
  bool regular = false;  // the optimum meets what the envelope formula needs, as far as checked
  std::string note;      // one line: why there is no value, why not regular, or why one-sided ("" otherwise)
};

struct SolveResult {
  std::string status;        // Ipopt's ApplicationReturnStatus name, e.g. "Solve_Succeeded"
  int status_code = 0;
  bool optimal = false;      // Ipopt's "Optimal Solution Found"
  int iterations = 0;
  double objective = 0;      // the criterion at the solution (J for the energy)
  double energy = 0;         // eq. (20) at the solution (NaN without actuator data)
  double tf = 0;
  double primal_infeasibility = 0, dual_infeasibility = 0;  // unscaled, max norm
  int n = 0, m = 0, nnz_jacobian = 0;
  std::vector<double> x, z_L, z_U, lambda;
  problem::Violations violations;
  double time_total = 0, time_ipopt = 0, time_evaluations = 0;  // wall-clock s
  double time_hessian = 0;   // of time_evaluations, in the Lagrangian Hessian (result.json only)
  int hessian_evaluations = 0;
  int evaluations = 0;
  std::vector<IterationLog> log;
  std::vector<Sensitivity> sensitivities;  // filled after the solve when asked (solver::sensitivities)
};

/// Loads the case's robot rooted at its support link.
Model load_case_model(const problem::Case& c);

/// Solves one case. A result that is not Ipopt's success (iteration limit, restoration failure, a
/// stop asked by should_stop, …) is returned with its status. Throws InputError on an invalid
/// Ipopt option or case, SolveFailed when there is no usable result.
SolveResult solve(const problem::Case& c, const Model& model, const SolveOptions& options = {});

}  // namespace motopt::solver
