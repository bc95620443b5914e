#pragma once
// The discretized optimal-motion problem of src/problem/README.md §4–§9 as a sparse NLP, assembled
// from the case's constraint families (problem/constraint.hpp) and its criterion (problem/criterion.hpp):
//   min C(x)  s.t.  g_l ≤ g(x) ≤ g_u,  x_l ≤ x ≤ x_u
// with x = (p_joint0, …, p_joint{n-1}, tf): npj − 4 spline parameters per joint (model order), then
// tf when it is free. Every row is a function of the state at one instant; its Jacobian touches only
// the live spline parameters at that instant (≤ 4 per joint) of the joints the row depends on
// (tree structure), and tf. The Ipopt adapter asks this class for everything; it holds no I/O.
#include <string>
#include <vector>

#include <Eigen/Core>

#include <memory>

#include "dynamics/data.hpp"
#include "dynamics/rnea.hpp"
#include "dynamics/rnea_second_order.hpp"
#include "model/model.hpp"
#include "problem/case.hpp"
#include "problem/constraint.hpp"
#include "problem/criterion.hpp"
#include "problem/instant.hpp"
#include "trajectory/bspline.hpp"

namespace motopt::problem {

/// Highest rate a motion is sampled at (solve --rate, export --rate): ten times a humanoid's
/// 1 kHz control loop, and it bounds the samples of a motion at 10⁴ per second of tf.
inline constexpr double kMaxSampleRateHz = 10000.0;

/// Worst violation of one family's rows (bounds violated by how much, in the family's units), at
/// the constraint instants and on a dense grid (path rows; point rows report their instant value).
struct FamilyViolation {
  std::string family;
  double at_instants = 0.0, dense = 0.0;
};
/// The families with rows, in registry order.
using Violations = std::vector<FamilyViolation>;

/// Samples of a solved motion, one row per instant.
struct TrajectorySample {
  double t;
  Eigen::VectorXd q, qd, qdd, u;
  Vector6 base_wrench;   // (moment at the support frame origin, force)
  double cop_x, cop_y;   // in the support frame, on the sole plane
  double power;          // W, φ of eq. (20) (Joule losses + u·q̇); NaN without actuator data
};

class MotionProblem {
 public:
  /// `model` must be rooted at case.support_link. Throws InputError on an unknown joint or link
  /// in the case, or on a family or criterion that needs actuator data the robot lacks.
  MotionProblem(const Case& c, const Model& model);

  int num_variables() const { return n_; }
  int num_constraints() const { return static_cast<int>(rows_.size()); }
  int num_jacobian_nonzeros() const { return nnz_; }
  int num_params_per_joint() const { return spline_.num_params(); }
  bool tf_free() const { return c_.tf_free; }

  void variable_bounds(double* x_l, double* x_u) const;
  void constraint_bounds(double* g_l, double* g_u) const;
  void initial_point(double* x) const;
  /// A start from another case's x (a warm start) within this case's joint ranges: a joint whose
  /// end values lie outside its range (by more than Ipopt's bound relaxation, 1e-8 relative) has
  /// all its parameters (the B-spline's control points) clamped into it, so q_j(t) is within the
  /// range at every t (convex hull) and the motion keeps its shape elsewhere; a fixed joint takes
  /// its value; tf is clamped to [tf_min, tf_max]. Returns the number of joints moved.
  int fit_to_joint_ranges(double* x) const;
  /// Row and column of each Jacobian nonzero (C indexing), in the order jacobian() fills values.
  void jacobian_structure(int* rows, int* cols) const;
  bool row_is_linear(int row) const { return rows_[row].linear; }
  /// The family of a row, by name (constraint_registry()).
  const char* row_family(int row) const;

  double objective(const double* x);
  /// The energy of eq. (20) whatever the criterion (NaN without actuator data).
  double energy(const double* x);
  void objective_gradient(const double* x, double* grad);
  void constraints(const double* x, double* g);
  void jacobian(const double* x, double* values);

  /// Lower triangle (row ≥ col, row-major order: (0,0), (1,0), (1,1), (2,0), …) of the Hessian of
  /// the Lagrangian σ f + Σ λ_r g_r, symmetrized; n(n+1)/2 values. Per instant in state space: the
  /// q columns through u and W by the second-order RNEA, the kinematic rows' by differences of their
  /// gradient along q, the q̇ and q̈ blocks and the tf column in closed form (src/problem/README.md
  /// §9). `friction_curvature` kConvex: only the nonnegative part of the friction's curvature in q̇
  /// (dynamics::velocity_hessian), the Hessian of a convex model of the friction terms.
  void lagrangian_hessian(const double* x, double sigma, const double* lambda, double* values,
                          dynamics::FrictionCurvature friction_curvature = dynamics::FrictionCurvature::kExact);
  int num_hessian_nonzeros() const { return n_ * (n_ + 1) / 2; }
  /// Row and column of each value lagrangian_hessian writes (the same index map fills both).
  void hessian_structure(int* rows, int* cols) const;

  /// Duration and parameter matrix (params × nq, a view of x) of a variable vector.
  double tf(const double* x) const { return c_.tf_free ? x[n_ - 1] : c_.tf; }
  Eigen::Map<const Eigen::MatrixXd> params(const double* x) const;

  /// Worst violation per family (bounds violated by how much, in the family's units), at the
  /// constraint instants and on a dense grid of `rate` Hz over [0, tf] (path families only; the
  /// point families report their instant value in both).
  Violations violations(const double* x, double rate);

  /// The motion sampled at exactly `rate` Hz: t = i/rate for i = 0 … ⌊tf·rate⌋ (the last sample
  /// is within 1/rate of tf). `rate` in (0, kMaxSampleRateHz]; callers validate it.
  std::vector<TrajectorySample> sample(const double* x, double rate) const;

  /// Seconds spent in evaluations (objective, constraints and their derivatives) since construction.
  double evaluation_seconds() const { return eval_seconds_; }
  /// Of which in lagrangian_hessian, and its number of calls.
  double hessian_seconds() const { return hess_seconds_; }
  int hessian_count() const { return hess_count_; }
  int evaluation_count() const { return eval_count_; }

  const Model& model() const { return model_; }
  const Case& problem_case() const { return c_; }
  const Criterion& criterion() const { return *criterion_; }
  const std::vector<InstantState>& instants() const { return instants_; }
  /// Indices into instants() of the N + 1 constraint instants s = k/N, k = 0 … N.
  const std::vector<int>& constraint_instants() const { return constraint_instant_; }

 private:
  using Row = problem::Row;
  double weight_of(const InstantState& st, int param) const;
  bool at_end(int instant) const;
  /// Index of the instant at s (every point instant is in the list: build_instants).
  int instant_at(double s) const;

  void build_instants();
  void build_rows();
  void ensure(const double* x, bool derivatives);
  void set_state(InstantState& st, const Eigen::MatrixXd& P, double tf) const;
  void compute(InstantState& st, bool derivatives) const;
  double row_value(const Row& r, const InstantState& st) const {
    return families_[r.family]->value(r, st);
  }
  struct Scratch;
  /// ∂row/∂q_j, ∂row/∂q̇_j, ∂row/∂q̈_j for j in r.joints, into cq, cqd, cqdd (zeroed first).
  void row_gradient(const Row& r, InstantState& st, Scratch& s, double* cq, double* cqd, double* cqdd) const;
  InstantInfo info(int i) const { return {i, quad_weight_[i]}; }
  const Criterion* integral_term(const Row& r) const;
  /// An integral row's Jacobian entries (every parameter, then tf) into values.
  void integral_row_gradient(const Row& r, double tf, Scratch& s, double* values);
  Eigen::VectorXd integral_grad_;        // integral_row_gradient's ∂row/∂x, n entries

  const Case& c_;
  const Model& model_;
  trajectory::PointToPointSpline spline_;
  dynamics::JointFriction friction_;
  double weight_ = 1.0;                  // m g, N: scale of the wrench rows
  std::vector<int> all_joints_;          // 0 … nq−1
  ProblemContext ctx_;
  std::vector<std::unique_ptr<ConstraintFamily>> families_;  // the case's, in registry order
  std::vector<int> family_entry_;        // each one's index in constraint_registry()
  std::unique_ptr<Criterion> criterion_;
  std::unique_ptr<Criterion> energy_;    // for reporting; null without actuator data
  JointRanges ranges_;                   // joint ranges and fixed joints from the families (rad)
  int n_ = 0, nnz_ = 0;

  std::vector<InstantState> instants_;
  std::vector<double> quad_weight_;      // trapezoid weight per instant, × tf gives dt share
  std::vector<int> constraint_instant_;  // indices into instants_ of the N+1 constraint instants
  std::vector<Row> rows_;

  // Evaluation cache.
  Eigen::VectorXd x_cache_;
  bool values_valid_ = false, derivatives_valid_ = false;
  Eigen::MatrixXd P_;
  std::vector<std::vector<int>> rows_at_instant_;     // per instant, its rows (a two-instant row at both)
  // Hessian scratch.
  int threads_ = 1;                                   // max(1, solver.threads), read at construction
  std::vector<InstantState> hess_states_;             // one scratch state per thread
  Eigen::MatrixXd hess_;                              // n × n, before symmetrizing
  Eigen::MatrixXd hess_sA_;                           // one instant's Hs·A, 3nq × 4nq (live parameters)
  std::vector<Eigen::MatrixXd> hess_state_;           // per instant: ∂²ℓ_i/∂(q, q̇, q̈)², 3nq × 3nq
  Eigen::VectorXd hess_tf_col_;                       // the tf column, n
  // Per instant (columns), for the tf column: ∂(∇_s ℓ_i)/∂tf = Hs·∂s/∂tf + (explicit), and ∇_s ℓ_i,
  // 3nq × instants; and ∂²ℓ_i/∂tf² (through s and explicit).
  Eigen::MatrixXd hess_tf_ds_, hess_tf_g_;
  Eigen::VectorXd hess_tf_tt_;
  /// ∂ℓ_i/∂(q, q̇, q̈) (3 nq values into out) of instant i's share ℓ_i of σ f + Σ λ g, the criterion's
  /// share at i and the rows at i; `lambda` null: the criterion's share only. `tf_linear` (3 nq
  /// values, optional): the part of it from shares that are tf times a function of the state (the
  /// criterion's and the integral rows', Criterion::shares_linear_in_tf).
  void instant_state_gradient(int i, InstantState& st, double tf, double sigma, const double* lambda, Scratch& s,
                              double* out, double* tf_linear = nullptr) const;
  /// ℓ_i's dependence on u and W (DynamicsWeights) from the criterion and the kDynamics rows.
  void instant_dynamics_weights(int i, const InstantState& st, double tf, double sigma, const double* lambda,
                                DynamicsWeights& out) const;
  /// The workspace of one thread's evaluations, sized once at construction (nothing is allocated
  /// per call); scratch_[t] is OpenMP thread t's. What it holds between calls means nothing.
  struct Scratch {
    explicit Scratch(int nq);
    Eigen::VectorXd cq, cqd, cqdd;           // a row's ∂/∂q, ∂/∂q̇, ∂/∂q̈ (row_gradient's output), nq each
    Eigen::VectorXd cq2, cqd2, cqdd2;        // the same at a two-instant row's second instant (jacobian)
    RowScratch rows;                         // the families' and the criterion's workspace
    Eigen::VectorXd g;                       // ∂ℓ_i/∂(q, q̇, q̈) (add_instant_lagrangian_gradient), 3nq
    Eigen::VectorXd g0, g1;                  // Hessian: kinematic state gradients at the instant and at a moved q, 3nq
    Eigen::MatrixXd J, JtD, Hv;              // Hessian: ∂(u, W)/∂(q, q̇, q̈), Jᵀ diag(∂²ℓ/∂(u, W)²), velocity_hessian
    Eigen::MatrixXd Hvjp;                    // Hessian: rnea_vjp_q_jacobian's q columns, 3nq × nq
    Eigen::VectorXd g_tf;                    // Hessian: instant_state_gradient's tf-linear part, 3nq
    Eigen::VectorXd v_qd, v_qdd;             // Hessian: ∂q̇/∂tf, ∂q̈/∂tf at the instant, nq each
    DynamicsWeights dw;                      // Hessian: the weights at the instant
    dynamics::SecondOrderWorkspace second_order;  // Hessian: rnea_vjp_q_jacobian's
    std::vector<char> moves;                 // Hessian: per joint, whether a kinematic row depends on it
    std::vector<int> directions;             // Hessian: those joints, ascending
  };
  std::vector<Scratch> scratch_;             // one per thread (threads_); serial code uses scratch_[0]
  /// Calls f(row, l) for every row at instant i with a nonzero multiplier; l is the multiplier with
  /// the sign of the row's share at i (two-instant rows: value(instant) − value(instant2)).
  template <class F>
  void for_each_row_at(int i, const double* lambda, F&& f) const {
    for (int r : rows_at_instant_[i])
      if (lambda[r] != 0.0) f(rows_[r], (rows_[r].instant2 == i ? -1.0 : 1.0) * lambda[r]);
  }
  /// out (3 nq, the state gradient) += scale · ∂row/∂(q, q̇, q̈) at st.
  void add_row_state_gradient(const Row& row, InstantState& st, double scale, Scratch& s, double* out) const;
  /// The part of instant i's state gradient the Hessian differences along q (3 nq values into out):
  /// the kState criterion share and the kState rows without a closed-form curvature. Reads only
  /// st's kinematics (poses, axes, body velocities: dynamics::forward_kinematics with q̇ is enough).
  void kinematic_state_gradient(int i, InstantState& st, double tf, double sigma, const double* lambda, Scratch& s,
                                double* out) const;
  /// H_qq += Σ λ_r ∂²r/∂q² over instant i's kState rows whose family has it in closed form
  /// (ConstraintFamily::has_q_hessian); kinematic_state_gradient leaves those rows out.
  void add_kinematic_q_hessian(int i, InstantState& st, const double* lambda, Scratch& s,
                               Eigen::Ref<Eigen::MatrixXd> H_qq) const;
  /// The joints the kState terms of kinematic_state_gradient depend on, ascending, into
  /// s.directions (every joint with a kState criterion share or integral term at i); their number.
  int kinematic_directions(int i, double sigma, const double* lambda, Scratch& s) const;
  /// out (n entries) += a state gradient g (3 nq, ∂/∂(q, q̇, q̈) at st) through the spline weights,
  /// and its tf entry through q̇ and q̈.
  void add_state_gradient_to_x(const InstantState& st, double tf, const Eigen::VectorXd& g, double* out) const;
  /// Adds instant st's share of ∇_x(σ f + Σ λ g) to out (the state gradient through the spline
  /// weights, and the tf entry).
  void add_instant_lagrangian_gradient(int i, InstantState& st, double tf, double sigma, const double* lambda,
                                       Scratch& s, double* out) const;
  double eval_seconds_ = 0.0, hess_seconds_ = 0.0;
  int eval_count_ = 0, hess_count_ = 0;
};

}  // namespace motopt::problem
