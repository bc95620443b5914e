#include "solver/solve.hpp"

#include <chrono>
#include <cmath>
#include <limits>

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>

#include "model/errors.hpp"
#include "solver/ipopt_adapter.hpp"

namespace motopt::solver {
namespace {

const char* status_name(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded: return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level: return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected: return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small: return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates: return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop: return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found: return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded: return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed: return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation: return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded: return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom: return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition: return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option: return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected: return "Invalid_Number_Detected";
    case Ipopt::Unrecoverable_Exception: return "Unrecoverable_Exception";
    case Ipopt::NonIpopt_Exception_Thrown: return "NonIpopt_Exception_Thrown";
    case Ipopt::Insufficient_Memory: return "Insufficient_Memory";
    case Ipopt::Internal_Error: return "Internal_Error";
  }
  return "Unknown_Status";
}

/// An option value from the case file: integer, number or string, by what it parses as.
bool set_option(Ipopt::OptionsList& opts, const std::string& key, const std::string& value) {
  try {
    size_t used = 0;
    const long long i = std::stoll(value, &used);
    if (used == value.size()) return opts.SetIntegerValue(key, static_cast<Ipopt::Index>(i));
  } catch (const std::exception&) {
  }
  try {
    size_t used = 0;
    const double d = std::stod(value, &used);
    if (used == value.size()) return opts.SetNumericValue(key, d);
  } catch (const std::exception&) {
  }
  return opts.SetStringValue(key, value);
}

}  // namespace

Model load_case_model(const problem::Case& c) {
  return load_model(c.urdf, c.support_link, c.actuators.empty() ? std::nullopt : std::optional<std::string>(c.actuators));
}

SolveResult solve(const problem::Case& c, const Model& model, const SolveOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  problem::MotionProblem problem(c, model);
  SolveResult result;
  result.n = problem.num_variables();
  result.m = problem.num_constraints();
  result.nnz_jacobian = problem.num_jacobian_nonzeros();

  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  Ipopt::OptionsList& o = *app->Options();
  o.SetIntegerValue("print_level", 0);
  o.SetStringValue("sb", "yes");
  o.SetStringValue("hessian_approximation", "limited-memory");
  o.SetIntegerValue("limited_memory_max_history", c.lbfgs_history);
  // ../shared/IPOPT.md: these four made a kick-shaped problem 4–6× faster on Debian's MUMPS.
  o.SetStringValue("limited_memory_aug_solver", "extended");
  o.SetIntegerValue("mumps_permuting_scaling", 1);
  o.SetNumericValue("mumps_pivtol", 1e-10);
  o.SetIntegerValue("mumps_scaling", 0);
  o.SetNumericValue("tol", c.tol);
  o.SetNumericValue("constr_viol_tol", c.constr_viol_tol);
  o.SetNumericValue("acceptable_tol", c.acceptable_tol);
  o.SetIntegerValue("max_iter", c.max_iter);
  o.SetNumericValue("max_cpu_time", c.max_cpu_time);
  if (options.warm_start) {
    o.SetStringValue("warm_start_init_point", "yes");
    o.SetNumericValue("mu_init", 1e-4);
  }
  for (const auto& [k, v] : c.ipopt_options)
    if (!set_option(o, k, v))
      throw InputError(c.file + ": key 'solver.ipopt." + k + "': Ipopt rejects the option or its value '" + v + "'");
  if (app->Initialize() != Ipopt::Solve_Succeeded) throw std::runtime_error("Ipopt failed to initialize");

  Ipopt::SmartPtr<IpoptAdapter> nlp = new IpoptAdapter(problem, options, result);
  const Ipopt::ApplicationReturnStatus status = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(nlp)));
  result.status = status_name(status);
  result.status_code = static_cast<int>(status);
  result.optimal = status == Ipopt::Solve_Succeeded;
  if (Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app->Statistics(); IsValid(stats))
    result.iterations = stats->IterationCount();
  else
    result.iterations = result.log.empty() ? 0 : result.log.back().iter;

  result.time_evaluations = problem.evaluation_seconds();
  result.evaluations = problem.evaluation_count();
  const auto t1 = std::chrono::steady_clock::now();
  result.time_total = std::chrono::duration<double>(t1 - t0).count();
  result.time_ipopt = result.time_total - result.time_evaluations;

  if (static_cast<int>(result.x.size()) != result.n) {  // Ipopt stopped before any iterate
    result.x.assign(result.n, 0.0);
    problem.initial_point(result.x.data());
    result.objective = problem.objective(result.x.data());
  }
  result.tf = problem.tf(result.x.data());
  result.energy = problem.energy(result.x.data());
  result.violations = problem.violations(result.x.data(), c.dense_check_rate);
  return result;
}

}  // namespace motopt::solver
