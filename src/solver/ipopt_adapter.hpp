#pragma once
// Thin Ipopt TNLP over a MotionProblem (hs071 pattern): sizes, structure and values come from the
// problem; the adapter does no I/O and owns no physics.
#include <IpTNLP.hpp>

#include <vector>

#include "model/clock.hpp"
#include "problem/motion_problem.hpp"
#include "solver/solve.hpp"

namespace motopt::solver {

class IpoptAdapter : public Ipopt::TNLP {
 public:
  /// `exact_hessian`: provide the Lagrangian Hessian (MotionProblem::lagrangian_hessian) instead of L-BFGS.
  /// `t0`: steady-clock seconds at the start of the whole solve (iteration log times).
  /// `inertia_carry`: the factor of the carried inertia correction (eval_h), 0 for none.
  /// `convex_friction_early`: while μ ≥ 1e-4 outside restoration, the Hessian with only the
  /// nonnegative part of the friction's curvature (MotionProblem::lagrangian_hessian's kConvex).
  /// `reflect_first_curvature`: the run's first Hessian with its negative eigenvalues reflected
  /// (reflect_negative_curvature), for the first step of a cold start.
  IpoptAdapter(problem::MotionProblem& problem, const SolveOptions& options, SolveResult& result, bool exact_hessian,
               int iteration_offset, double t0, double inertia_carry, bool convex_friction_early,
               bool reflect_first_curvature);

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g, Ipopt::Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override;
  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index m, Ipopt::Number* g_l,
                       Ipopt::Number* g_u) override;
  bool get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool init_z, Ipopt::Number* z_L,
                          Ipopt::Number* z_U, Ipopt::Index m, bool init_lambda, Ipopt::Number* lambda) override;
  bool get_constraints_linearity(Ipopt::Index m, LinearityType* const_types) override;
  bool eval_f(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number& obj_value) override;
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number* grad_f) override;
  bool eval_g(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Index m, Ipopt::Number* g) override;
  bool eval_jac_g(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Index m, Ipopt::Index nele_jac,
                  Ipopt::Index* iRow, Ipopt::Index* jCol, Ipopt::Number* values) override;
  bool eval_h(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number obj_factor, Ipopt::Index m,
              const Ipopt::Number* lambda, bool new_lambda, Ipopt::Index nele_hess, Ipopt::Index* iRow,
              Ipopt::Index* jCol, Ipopt::Number* values) override;
  bool intermediate_callback(Ipopt::AlgorithmMode mode, Ipopt::Index iter, Ipopt::Number obj_value,
                             Ipopt::Number inf_pr, Ipopt::Number inf_du, Ipopt::Number mu, Ipopt::Number d_norm,
                             Ipopt::Number regularization_size, Ipopt::Number alpha_du, Ipopt::Number alpha_pr,
                             Ipopt::Index ls_trials, const Ipopt::IpoptData* ip_data,
                             Ipopt::IpoptCalculatedQuantities* ip_cq) override;
  void finalize_solution(Ipopt::SolverReturn status, Ipopt::Index n, const Ipopt::Number* x, const Ipopt::Number* z_L,
                         const Ipopt::Number* z_U, Ipopt::Index m, const Ipopt::Number* g, const Ipopt::Number* lambda,
                         Ipopt::Number obj_value, const Ipopt::IpoptData* ip_data,
                         Ipopt::IpoptCalculatedQuantities* ip_cq) override;

  double seconds_since_start() const;

 private:
  problem::MotionProblem& problem_;
  const SolveOptions& options_;
  SolveResult& result_;
  double t0_;
  bool exact_hessian_;
  int iteration_offset_;
  double inertia_carry_;
  std::vector<int> hessian_diagonal_;  // the entries (r, r) among the Hessian's values
  // The reflected first Hessian's index map, (row, column) of each value, and its dense workspace.
  std::vector<int> hessian_rows_, hessian_cols_;
  Eigen::MatrixXd dense_hessian_;
  bool reflect_next_hessian_;          // the next Hessian is the run's first and is to be reflected
  double carried_shift_ = 0.0;         // δ_carried, added to the Hessian's diagonal
  bool convex_friction_early_;
  bool convex_friction_now_ = false;   // this iterate is in the early phase (set by intermediate_callback)
};

}  // namespace motopt::solver
