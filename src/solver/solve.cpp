#include "solver/solve.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>  // scotch.h uses the fixed-width integers and FILE without including them
#include <cstdio>
#include <filesystem>
#include <limits>

#include <IpIpoptApplication.hpp>
#include <IpRegOptions.hpp>
#include <IpSolveStatistics.hpp>
#include <scotch.h>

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

/// An option value from the case file, converted to the type Ipopt registered for the option.
bool set_option(Ipopt::IpoptApplication& app, const std::string& key, const std::string& value) {
  Ipopt::OptionsList& opts = *app.Options();
  const Ipopt::SmartPtr<const Ipopt::RegisteredOption> reg = app.RegOptions()->GetOption(key);
  if (!IsValid(reg)) return false;
  try {
    size_t used = 0;
    switch (reg->Type()) {
      case Ipopt::OT_Integer: {
        const long long i = std::stoll(value, &used);
        return used == value.size() && opts.SetIntegerValue(key, static_cast<Ipopt::Index>(i));
      }
      case Ipopt::OT_Number: {
        const double d = std::stod(value, &used);
        return used == value.size() && opts.SetNumericValue(key, d);
      }
      default: return opts.SetStringValue(key, value);
    }
  } catch (const std::exception&) {
    return false;
  }
}

}  // namespace

Model load_case_model(const problem::Case& c) {
  // Errors name the case file and its key, then what the model loader found.
  const std::string sidecar = c.actuators.empty() ? default_actuators_path(c.urdf) : c.actuators;
  try {
    return load_model(c.urdf, c.support_link, c.actuators.empty() ? std::nullopt : std::optional<std::string>(c.actuators));
  } catch (const UnknownRootLink& e) {
    throw InputError(c.file, 0, "robot.support_link", e.what());
  } catch (const InputError& e) {
    const char* key = e.file() == sidecar ? "robot.actuators" : "robot.urdf";
    throw InputError(c.file, 0, key, e.what());
  }
}

namespace {

/// μ0 from a warm start with multipliers: a neighbour's optimum (a study's --warm-start) starts
/// near where its own barrier ended (Ipopt's monotone μ stops at tol/(barrier_tol_factor + 1):
/// 2e-8 after a cold start at the default tol, 9.1e-8 after a warm one), 1e-7: with its x fitted
/// into the case's joint ranges, the warm-started cases of studies/knee.toml took about half the
/// iterations of μ0 = 1e-6, to the same optima (README, "Measured"); the exact phase after L-BFGS
/// starts from an iterate that is not optimal yet, 1e-4.
constexpr double kMuInitNeighbour = 1e-7, kMuInitAfterLbfgs = 1e-4;

/// One Ipopt run on `problem` from `warm` (or the case's initial point). Appends to result.log.
Ipopt::ApplicationReturnStatus run_ipopt(const problem::Case& c, problem::MotionProblem& problem, bool exact_hessian,
                                         int max_iter, double tol, const std::optional<WarmStart>& warm, double warm_mu_init,
                                         const SolveOptions& options, SolveResult& result, double t0) {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  Ipopt::OptionsList& o = *app->Options();
  o.SetIntegerValue("print_level", 0);
  o.SetStringValue("sb", "yes");
  if (exact_hessian) {
    o.SetStringValue("hessian_approximation", "exact");
  } else {
    o.SetStringValue("hessian_approximation", "limited-memory");
    o.SetIntegerValue("limited_memory_max_history", c.solver.lbfgs_history);
    // src/problem/README.md §12: folds the low-rank update into the matrix instead of ≈ 2·history back-solves.
    o.SetStringValue("limited_memory_aug_solver", "extended");
  }
  // src/problem/README.md §12: a cheaper MUMPS ordering and no delayed pivots as μ → 0.
  o.SetIntegerValue("mumps_permuting_scaling", 1);
  o.SetNumericValue("mumps_pivtol", 1e-10);
  o.SetIntegerValue("mumps_scaling", 0);
  // README, "Measured": SCOTCH orders the kick's KKT matrix for the cheapest factorizations, and
  // at most one second-order correction per step keeps the line search from jumping between
  // basins of the barrier problem (fewer iterations over the cold kicks and the sweeps).
  o.SetIntegerValue("mumps_pivot_order", 3);
  o.SetIntegerValue("max_soc", 1);
  // README, "Measured": Ipopt's own inertia correction, once the friction's exact curvature returns
  // (μ < 1e-4), starts large and shrinks by this factor per iteration (Ipopt's 1/3): each iteration
  // it is larger than needed shortens the step.
  o.SetNumericValue("perturb_dec_fact", 0.1);
  o.SetNumericValue("tol", tol);
  o.SetNumericValue("constr_viol_tol", c.solver.constr_viol_tol);
  o.SetNumericValue("acceptable_tol", c.solver.acceptable_tol);
  o.SetIntegerValue("max_iter", max_iter);
  o.SetNumericValue("max_cpu_time", c.solver.max_cpu_time);
  bool cold_exact = false;
  if (warm && !warm->z_L.empty()) {
    o.SetStringValue("warm_start_init_point", "yes");
    o.SetNumericValue("mu_init", warm_mu_init);
  } else if (exact_hessian) {
    // A cold start with the exact Hessian: μ0 = 1e-2 rather than Ipopt's 0.1. Measured on the kick
    // and its sweeps (README, "Measured"): 0.1 and 3e-2 wander into higher optima, 3e-3 takes
    // longer; 1e-2 needed 36% fewer iterations than L-BFGS then exact over 38 sweep cases.
    o.SetNumericValue("mu_init", 1e-2);
    // Each barrier problem solved to 50 μ (Ipopt's 10 μ) before μ decreases: fewer iterations over
    // the cold kicks and the sweeps (README, "Measured"); μ then ends at tol/51 instead of tol/11.
    // A warm start begins near the end of a barrier path and keeps Ipopt's 10.
    o.SetNumericValue("barrier_tol_factor", 50.0);
    cold_exact = true;
  }
  for (const auto& [k, v] : c.solver.ipopt_options)
    if (!set_option(*app, k, v))
      throw InputError(c.file + ": key 'solver.ipopt." + k + "': Ipopt rejects the option or its value '" + v + "'");
  if (app->Initialize() != Ipopt::Solve_Succeeded) throw std::runtime_error("Ipopt failed to initialize");
  SolveOptions phase = options;
  phase.warm_start = warm;
  const int offset = result.log.empty() ? 0 : result.log.back().iter + 1;
  Ipopt::SmartPtr<IpoptAdapter> nlp = new IpoptAdapter(problem, phase, result, exact_hessian, offset, t0, c.solver.inertia_carry,
                                                       c.solver.friction_curvature == "convex_early",
                                                       cold_exact && c.solver.initial_curvature == "reflected");
  // SCOTCH's random generator lives as long as the process: restarted, every Ipopt run orders its
  // KKT matrix as a fresh process's first run does, so a solve is the same in any process.
  SCOTCH_randomReset();
  const Ipopt::ApplicationReturnStatus status = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(nlp)));
  if (Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app->Statistics(); IsValid(stats))
    result.iterations += stats->IterationCount();
  return status;
}

/// The part of a warm start this problem can use: all of it when its sizes match; its x alone
/// (multipliers from Ipopt's own initialization, a cold μ0) when only the rows differ, as between
/// neighbours that differ in their constraint instants or families; nothing when the variables
/// differ (another npj or tf_free).
std::optional<WarmStart> usable_warm_start(const std::optional<WarmStart>& ws, int n, int m) {
  if (!ws || static_cast<int>(ws->x.size()) != n) return std::nullopt;
  if (static_cast<int>(ws->z_L.size()) == n && static_cast<int>(ws->z_U.size()) == n &&
      static_cast<int>(ws->lambda.size()) == m)
    return ws;
  return WarmStart{ws->x, {}, {}, {}};
}

/// The case without its deferred family (solver.deferred_family), and where that family's rows
/// sit among the full problem's rows (a family's rows are contiguous, and the others keep their
/// order without it). Nothing when no family is deferred or the case does not use it.
struct Deferral {
  problem::Case reduced;
  int first_row = 0, rows = 0;
};

std::optional<Deferral> deferral(const problem::Case& c, const problem::MotionProblem& full) {
  if (c.solver.deferred_family == "none") return std::nullopt;
  Deferral d{c};
  auto& used = d.reduced.constraints;
  const auto it = std::find_if(used.begin(), used.end(), [&](const problem::Case::UsedFamily& f) {
    return c.solver.deferred_family == problem::constraint_registry()[f.registry_index].name;
  });
  if (it == used.end()) return std::nullopt;
  used.erase(it);
  d.first_row = -1;
  for (int r = 0; r < full.num_constraints(); ++r)
    if (c.solver.deferred_family == full.row_family(r)) {
      if (d.first_row < 0) d.first_row = r;
      else if (r != d.first_row + d.rows) throw std::logic_error("deferral: the family's rows are not contiguous");
      ++d.rows;
    }
  if (d.rows == 0) return std::nullopt;
  return d;
}

/// Multipliers of the full problem from the reduced one's (0 on the deferred rows), and back.
std::vector<double> with_deferred_rows(const std::vector<double>& lambda, const Deferral& d) {
  std::vector<double> full(lambda.begin(), lambda.begin() + d.first_row);
  full.insert(full.end(), d.rows, 0.0);
  full.insert(full.end(), lambda.begin() + d.first_row, lambda.end());
  return full;
}

std::optional<WarmStart> without_deferred_rows(const std::optional<WarmStart>& ws, const Deferral& d, int m_full) {
  if (!ws || static_cast<int>(ws->lambda.size()) != m_full) return ws;
  WarmStart r = *ws;
  r.lambda.erase(r.lambda.begin() + d.first_row, r.lambda.begin() + d.first_row + d.rows);
  return r;
}

}  // namespace

SolveResult solve(const problem::Case& c, const Model& model, const SolveOptions& options_in) {
  const double t0 = steady_seconds();
  problem::MotionProblem problem(c, model);
  SolveResult result;
  result.n = problem.num_variables();
  result.m = problem.num_constraints();
  result.nnz_jacobian = problem.num_jacobian_nonzeros();
  SolveOptions options = options_in;
  options.warm_start = usable_warm_start(options_in.warm_start, result.n, result.m);

  // One solve of case cc on its problem from warm (the Hessian strategy of solver.hessian).
  const auto run_case = [&](const problem::Case& cc, problem::MotionProblem& p, const std::optional<WarmStart>& warm) {
    const std::optional<WarmStart> ws0 = usable_warm_start(warm, p.num_variables(), p.num_constraints());
    if (c.solver.hessian == "lbfgs" || c.solver.hessian == "exact")
      return run_ipopt(cc, p, c.solver.hessian == "exact", c.solver.max_iter - result.iterations, c.solver.tol, ws0,
                       kMuInitNeighbour, options, result, t0);
    // Phase 1: L-BFGS, cheap iterations, to the neighbourhood of a solution; phase 2: the exact
    // Hessian from there (with the multipliers) to meet the optimality conditions.
    Ipopt::ApplicationReturnStatus st = run_ipopt(
        cc, p, false, std::min(c.solver.max_iter - result.iterations, c.solver.lbfgs_iterations), c.solver.tol, ws0,
        kMuInitNeighbour, options, result, t0);
    const bool phase1_done = st == Ipopt::Solve_Succeeded;
    const bool have_iterate = static_cast<int>(result.x.size()) == p.num_variables();
    const bool stop = st == Ipopt::User_Requested_Stop;
    if (!phase1_done && !stop && have_iterate && result.iterations < c.solver.max_iter) {
      WarmStart ws{result.x, result.z_L, result.z_U, result.lambda};
      st = run_ipopt(cc, p, true, c.solver.max_iter - result.iterations, c.solver.tol, ws, kMuInitAfterLbfgs, options,
                     result, t0);
    }
    return st;
  };

  Ipopt::ApplicationReturnStatus status;
  const std::optional<Deferral> deferred = deferral(c, problem);
  std::optional<problem::MotionProblem> reduced;  // the case without the deferred family
  if (!deferred) {
    status = run_case(c, problem, options.warm_start);
  } else {
    // The deferred family's rows are left out; at the reduced optimum they either hold (then it is
    // the full problem's optimum, their multipliers 0) or the full problem is solved from there. A
    // reduced solve that ends otherwise is followed by the full one from the start.
    reduced.emplace(deferred->reduced, model);
    status = run_case(deferred->reduced, *reduced, without_deferred_rows(options.warm_start, *deferred, result.m));
    const bool reduced_optimal = status == Ipopt::Solve_Succeeded && static_cast<int>(result.x.size()) == result.n;
    if (reduced_optimal) {
      result.lambda = with_deferred_rows(result.lambda, *deferred);
      // The deferred rows at x, as the full problem has them.
      std::vector<double> g(result.m), g_lo(result.m), g_hi(result.m);
      problem.constraints(result.x.data(), g.data());
      problem.constraint_bounds(g_lo.data(), g_hi.data());
      double worst = 0.0;
      for (int r = deferred->first_row; r < deferred->first_row + deferred->rows; ++r)
        worst = std::max({worst, g[r] - g_hi[r], g_lo[r] - g[r]});
      if (worst > c.solver.constr_viol_tol && result.iterations < c.solver.max_iter)
        status = run_ipopt(c, problem, c.solver.hessian != "lbfgs", c.solver.max_iter - result.iterations, c.solver.tol,
                           WarmStart{result.x, result.z_L, result.z_U, result.lambda}, kMuInitAfterLbfgs, options,
                           result, t0);
    } else if (status != Ipopt::User_Requested_Stop && result.iterations < c.solver.max_iter) {
      result.x.clear();
      status = run_case(c, problem, options.warm_start);
    }
    if (static_cast<int>(result.lambda.size()) == result.m - deferred->rows)  // a reduced iterate, stopped
      result.lambda = with_deferred_rows(result.lambda, *deferred);
  }
  // Ipopt's error statuses (−10 and below) leave no usable iterate.
  if (static_cast<int>(status) <= static_cast<int>(Ipopt::Not_Enough_Degrees_Of_Freedom))
    throw SolveFailed(std::string("Ipopt ended with ") + status_name(status));
  result.status = status_name(status);
  result.status_code = static_cast<int>(status);
  result.optimal = status == Ipopt::Solve_Succeeded;

  // Both problems' evaluations when a family was deferred.
  const auto both = [&](auto of) { return of(problem) + (reduced ? of(*reduced) : 0); };
  result.time_evaluations = both([](const problem::MotionProblem& p) { return p.evaluation_seconds(); });
  result.time_hessian = both([](const problem::MotionProblem& p) { return p.hessian_seconds(); });
  result.hessian_evaluations = both([](const problem::MotionProblem& p) { return p.hessian_count(); });
  result.evaluations = both([](const problem::MotionProblem& p) { return p.evaluation_count(); });
  result.time_total = steady_seconds() - t0;
  result.time_ipopt = result.time_total - result.time_evaluations;

  if (static_cast<int>(result.x.size()) != result.n) {  // Ipopt stopped before any iterate
    result.x.assign(result.n, 0.0);
    problem.initial_point(result.x.data());
    result.objective = problem.objective(result.x.data());
  }
  result.tf = problem.tf(result.x.data());
  result.energy = problem.energy(result.x.data());
  result.violations = problem.violations(result.x.data(), c.solver.dense_check_rate);
  const bool finite_x = std::all_of(result.x.begin(), result.x.end(), [](double v) { return std::isfinite(v); });
  if (!finite_x || !std::isfinite(result.objective) || !std::isfinite(result.tf) ||
      !(std::isfinite(result.energy) || !model.has_actuators))
    throw SolveFailed("the solution is not finite (status " + result.status + ")");
  return result;
}

}  // namespace motopt::solver
