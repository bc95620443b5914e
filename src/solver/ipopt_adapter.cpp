#include "solver/ipopt_adapter.hpp"

#include <algorithm>
#include <cmath>

#include <IpIpoptCalculatedQuantities.hpp>

#include "solver/curvature.hpp"

namespace motopt::solver {
namespace {
// The early phase (μ ≥ this, outside restoration): an inertia correction is carried and the
// friction's curvature may be convex; below it, Ipopt's own Newton steps on the exact Hessian.
constexpr double kEarlyPhaseMinMu = 1e-4;

bool all_finite(const double* v, int n) {
  return std::all_of(v, v + n, [](double x) { return std::isfinite(x); });
}
}  // namespace

IpoptAdapter::IpoptAdapter(problem::MotionProblem& problem, const SolveOptions& options, SolveResult& result,
                           bool exact_hessian, int iteration_offset, double t0, double inertia_carry,
                           bool convex_friction_early, bool reflect_first_curvature)
    : problem_(problem), options_(options), result_(result), t0_(t0), exact_hessian_(exact_hessian),
      iteration_offset_(iteration_offset), inertia_carry_(exact_hessian ? inertia_carry : 0.0),
      reflect_next_hessian_(exact_hessian && reflect_first_curvature),
      convex_friction_early_(exact_hessian && convex_friction_early) {}

double IpoptAdapter::seconds_since_start() const { return steady_seconds() - t0_; }

bool IpoptAdapter::get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g, Ipopt::Index& nnz_h_lag,
                                IndexStyleEnum& index_style) {
  n = problem_.num_variables();
  m = problem_.num_constraints();
  nnz_jac_g = problem_.num_jacobian_nonzeros();
  nnz_h_lag = exact_hessian_ ? problem_.num_hessian_nonzeros() : 0;  // 0: limited-memory BFGS
  index_style = C_STYLE;
  return true;
}

bool IpoptAdapter::get_bounds_info(Ipopt::Index, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index,
                                   Ipopt::Number* g_l, Ipopt::Number* g_u) {
  problem_.variable_bounds(x_l, x_u);
  problem_.constraint_bounds(g_l, g_u);
  return true;
}

bool IpoptAdapter::get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool init_z, Ipopt::Number* z_L,
                                      Ipopt::Number* z_U, Ipopt::Index m, bool init_lambda, Ipopt::Number* lambda) {
  const auto& ws = options_.warm_start;
  if (init_x) {
    if (ws && static_cast<int>(ws->x.size()) == n) {
      std::copy(ws->x.begin(), ws->x.end(), x);
      problem_.fit_to_joint_ranges(x);  // a neighbour's optimum may lie outside this case's ranges
    } else {
      problem_.initial_point(x);
    }
  }
  if (init_z) {
    if (!ws || static_cast<int>(ws->z_L.size()) != n || static_cast<int>(ws->z_U.size()) != n) return false;
    std::copy(ws->z_L.begin(), ws->z_L.end(), z_L);
    std::copy(ws->z_U.begin(), ws->z_U.end(), z_U);
  }
  if (init_lambda) {
    if (!ws || static_cast<int>(ws->lambda.size()) != m) return false;
    std::copy(ws->lambda.begin(), ws->lambda.end(), lambda);
  }
  return true;
}

bool IpoptAdapter::get_constraints_linearity(Ipopt::Index m, LinearityType* const_types) {
  for (Ipopt::Index i = 0; i < m; ++i) const_types[i] = problem_.row_is_linear(i) ? LINEAR : NON_LINEAR;
  return true;
}

bool IpoptAdapter::eval_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number& obj_value) {
  obj_value = problem_.objective(x);
  return std::isfinite(obj_value);
}

bool IpoptAdapter::eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number* grad_f) {
  problem_.objective_gradient(x, grad_f);
  return all_finite(grad_f, n);
}

bool IpoptAdapter::eval_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index m, Ipopt::Number* g) {
  problem_.constraints(x, g);
  return all_finite(g, m);
}

bool IpoptAdapter::eval_jac_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Index nele_jac,
                              Ipopt::Index* iRow, Ipopt::Index* jCol, Ipopt::Number* values) {
  if (!values) {
    problem_.jacobian_structure(iRow, jCol);
    return true;
  }
  problem_.jacobian(x, values);
  return all_finite(values, nele_jac);
}

bool IpoptAdapter::eval_h(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number obj_factor, Ipopt::Index,
                          const Ipopt::Number* lambda, bool, Ipopt::Index nele_hess, Ipopt::Index* iRow,
                          Ipopt::Index* jCol, Ipopt::Number* values) {
  if (!exact_hessian_) return false;
  if (!values) {
    problem_.hessian_structure(iRow, jCol);
    hessian_diagonal_.clear();
    for (Ipopt::Index e = 0; e < nele_hess; ++e)
      if (iRow[e] == jCol[e]) hessian_diagonal_.push_back(e);
    if (reflect_next_hessian_) {
      hessian_rows_.assign(iRow, iRow + nele_hess), hessian_cols_.assign(jCol, jCol + nele_hess);
      dense_hessian_.resize(n, n);
    }
    return true;
  }
  // Early (μ ≥ 1e-4), the friction's atan contributes only its nonnegative curvature: its concave
  // side (y_j q̇_j > 0) is negative curvature that an inertia correction δ·I would cover by
  // shortening the step in every direction. Near the optimum (μ < 1e-4), Newton's own step.
  problem_.lagrangian_hessian(x, obj_factor, lambda, values,
                              convex_friction_now_ ? dynamics::FrictionCurvature::kConvex
                                                   : dynamics::FrictionCurvature::kExact);
  // A cold start's first step: at the initial guess the Hessian is strongly indefinite, and the
  // inertia correction δ·I that makes it positive would shorten the step in every direction;
  // reflected (|λ|), the step follows each eigen-direction's own curvature. The later steps use
  // the Hessian as it is (src/problem/README.md §9).
  if (reflect_next_hessian_) {
    reflect_next_hessian_ = false;
    Eigen::MatrixXd& H = dense_hessian_;
    H.setZero(n, n);
    for (Ipopt::Index e = 0; e < nele_hess; ++e)
      H(hessian_rows_[e], hessian_cols_[e]) = H(hessian_cols_[e], hessian_rows_[e]) = values[e];
    reflect_negative_curvature(H);
    for (Ipopt::Index e = 0; e < nele_hess; ++e) values[e] = H(hessian_rows_[e], hessian_cols_[e]);
  }
  // Ipopt 3.11 factorizes with δ = 0 first and then with growing δ·I until the KKT matrix has the
  // right inertia; the kick's Hessian is indefinite at most iterates, so that costs several
  // factorizations an iteration. Starting from the δ that worked last makes the first one succeed
  // mostly; the step is the one Ipopt takes with that δ, and δ decays to 0 where none is needed.
  if (carried_shift_ > 0.0)
    for (int e : hessian_diagonal_) values[e] += carried_shift_;
  return all_finite(values, nele_hess);
}

bool IpoptAdapter::intermediate_callback(Ipopt::AlgorithmMode mode, Ipopt::Index iter, Ipopt::Number obj_value,
                                         Ipopt::Number inf_pr, Ipopt::Number inf_du, Ipopt::Number mu, Ipopt::Number,
                                         Ipopt::Number regularization_size, Ipopt::Number, Ipopt::Number alpha_pr,
                                         Ipopt::Index, const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) {
  // regularization_size: Ipopt's δ for the step to this iterate, on top of the carried one.
  // Only while μ ≥ 1e-4: near the optimum Ipopt's own δ = 0 trial keeps the local convergence fast
  // (a carried δ that decays by halves stalls a warm start at Solved To Acceptable Level).
  // Nor in the restoration phase, whose own regularization ζ·D_R would come on top (a carried δ there
  // let the swing arm's restoration end at a local infeasibility).
  const bool early = mu >= kEarlyPhaseMinMu && mode != Ipopt::RestorationPhaseMode;
  if (inertia_carry_ > 0.0 && iter > 0) {
    carried_shift_ = regularization_size > 0.0 ? carried_shift_ + regularization_size : carried_shift_ * inertia_carry_;
    if (carried_shift_ < 1e-20 || !early) carried_shift_ = 0.0;  // 1e-20: Ipopt's min_hessian_perturbation
  }
  convex_friction_now_ = convex_friction_early_ && early;
  IterationLog it{iter + iteration_offset_, mode == Ipopt::RestorationPhaseMode, obj_value, inf_pr, inf_du, mu, alpha_pr,
                  seconds_since_start()};
  result_.log.push_back(it);
  if (options_.on_iteration) options_.on_iteration(it);
  return !(options_.should_stop && options_.should_stop());
}

void IpoptAdapter::finalize_solution(Ipopt::SolverReturn, Ipopt::Index n, const Ipopt::Number* x,
                                     const Ipopt::Number* z_L, const Ipopt::Number* z_U, Ipopt::Index m,
                                     const Ipopt::Number*, const Ipopt::Number* lambda, Ipopt::Number obj_value,
                                     const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities* ip_cq) {
  result_.x.assign(x, x + n);
  result_.z_L.assign(z_L, z_L + n);
  result_.z_U.assign(z_U, z_U + n);
  result_.lambda.assign(lambda, lambda + m);
  result_.objective = obj_value;
  if (ip_cq) {
    result_.primal_infeasibility = ip_cq->unscaled_curr_nlp_constraint_violation(Ipopt::NORM_MAX);
    result_.dual_infeasibility = ip_cq->unscaled_curr_dual_infeasibility(Ipopt::NORM_MAX);
  }
}

}  // namespace motopt::solver
