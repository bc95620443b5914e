#pragma once
// A constraint family: one file under src/problem/constraints/ holds its case keys (ConstraintSpec,
// read through the case schema), its rows at an instant, their values, their state gradients, its
// share of the Hessian and its dense-check rule (ConstraintFamily). It registers in one line of
// src/problem/registry.cpp.
#include <memory>
#include <string>
#include <vector>

#include "problem/criterion.hpp"
#include "problem/instant.hpp"
#include "trajectory/bspline.hpp"

namespace motopt::problem {

class CaseReader;

/// One row of g(x): a family's value at one instant (or the difference of its values at two).
struct Row {
  int family = 0;          // index of its family in the problem
  int kind = 0;            // family-local: which of the family's rows at an instant
  int instant = -1;        // index into the problem's instants
  int index = 0;           // family-local: a joint, an element of the family's list
  int component = 0;       // family-local: an axis
  double lo = 0.0, hi = 0.0;
  bool linear = false;     // linear in x (declared to Ipopt)
  bool tf_dependent = false;  // through q̇, q̈: has a tf column
  std::vector<int> joints;    // the joints its gradient may touch, in the order gradient() fills them
  int jac_begin = 0;          // set by the problem
  // A row comparing two instants: value(instant) − value(instant2); its Jacobian covers, per joint,
  // the union `live2` of the spline parameters live at either (set by the problem).
  int instant2 = -1;
  std::vector<int> live2 = {};
  // A row that sums shares over the instants, such as an energy budget: its family's
  // integral_term gives its value and derivatives (instant is then −1; it touches every parameter).
  bool integral = false;
  // A row linear in x (parameter_rows): Σ coefficient · x[column] over x_terms; instant is −1.
  // `per_tf`: the row is the family's quantity times tf, so its violation divided by tf is in the
  // family's unit.
  std::vector<std::pair<int, double>> x_terms = {};
  bool per_tf = false;
  bool on_parameters() const { return !x_terms.empty(); }
};

/// Where the spline's parameters sit in x, for rows on them: joint j's parameter l is x[j·np + l],
/// tf is x[tf_column] (−1 when tf is fixed, at tf_fixed).
struct ParameterLayout {
  const trajectory::PointToPointSpline& spline;
  int np = 0;
  int tf_column = -1;
  double tf_fixed = 0.0;
};

/// Joint ranges imposed by families (rad): they bound the spline's end parameters and clamp the
/// initial guess; a fixed joint (finite `fixed`) has every parameter equal to its value (eq. 19).
/// `hull`: every parameter of the joint in [lo, hi], so q(t) is within its range at every t (a
/// B-spline lies in the convex hull of its control points).
struct JointRanges {
  Eigen::VectorXd lo, hi, fixed;
  std::vector<char> hull;
};

class ConstraintFamily {
 public:
  virtual ~ConstraintFamily() = default;
  virtual Curvature curvature() const = 0;
  /// Rows at a path instant: every constraint instant, and every sample of the dense check.
  /// `at_end`: s = 0 or 1, where the variable bounds already hold joint values and q̇ = 0.
  virtual void path_rows(int /*instant*/, bool /*at_end*/, std::vector<Row>& /*rows*/) const {}
  /// The instants (s = t/tf) of the family's point rows.
  virtual void point_instants(std::vector<double>& /*s*/) const {}
  /// Rows at the family's own instants, checked there only.
  virtual void point_rows(const InstantOf& /*instant_of*/, std::vector<Row>& /*rows*/) const {}
  virtual double value(const Row& r, const InstantState& st) const = 0;
  /// ∂row/∂q_j, ∂row/∂q̇_j, ∂row/∂q̈_j for j in r.joints, into cq, cqd, cqdd (zeroed here).
  virtual void gradient(const Row& r, InstantState& st, RowScratch& s, double* cq, double* cqd, double* cqdd) const = 0;
  /// kState rows that depend on q alone may give their curvature in closed form: has_q_hessian(r)
  /// true, and add_q_hessian adds l · ∂²row/∂q² at st into H_qq (nq × nq, model joint order, both
  /// triangles). Otherwise the problem differences the row's gradient along r.joints.
  virtual bool has_q_hessian(const Row& /*r*/) const { return false; }
  virtual void add_q_hessian(const Row& /*r*/, InstantState& /*st*/, RowScratch& /*s*/, double /*l*/,
                             Eigen::Ref<Eigen::MatrixXd> /*H_qq*/) const {}
  /// kDynamics rows: multiplier l times the row's y, z and curvatures, added into w.
  virtual void add_dynamics_weights(const Row& /*r*/, const InstantState& /*st*/, double /*l*/, DynamicsWeights& /*w*/) const {}
  virtual void restrict_joints(JointRanges& /*ranges*/) const {}
  /// Rows linear in the spline parameters and tf (Row::x_terms), such as limits on the control
  /// points, which hold at every t by the convex hull.
  virtual void parameter_rows(const ParameterLayout& /*layout*/, std::vector<Row>& /*rows*/) const {}
  /// The rows the dense check evaluates at its samples: the path rows, and for a family that holds
  /// its limits on the control points instead, the same quantities at the instant (a check of the
  /// convex-hull argument).
  virtual void check_rows(int instant, bool at_end, std::vector<Row>& rows) const { path_rows(instant, at_end, rows); }
  /// Rows that are sums over instants (Row::integral): added once to the layout, with their value
  /// and derivatives those of a criterion-shaped term.
  virtual void integral_rows(std::vector<Row>& /*rows*/) const {}
  virtual const Criterion* integral_term(const Row& /*r*/) const { return nullptr; }
};

/// A family as a case gives it: its keys, parsed and validated, independent of the robot.
class ConstraintSpec {
 public:
  virtual ~ConstraintSpec() = default;
  /// The family on a robot (link and joint names resolved; InputError naming the key otherwise).
  virtual std::unique_ptr<ConstraintFamily> bind(const ProblemContext& ctx) const = 0;
};

/// A registered family. `read` declares its keys (under the case's root and [constraints]) and
/// returns its spec, or null when the case does not use it.
struct ConstraintEntry {
  const char* name;   // in reports: violations by family
  const char* unit;   // of its rows and violations
  std::shared_ptr<const ConstraintSpec> (*read)(CaseReader& root, CaseReader& constraints);
};

/// Every family, in the order their rows are laid out (src/problem/registry.cpp).
const std::vector<ConstraintEntry>& constraint_registry();

}  // namespace motopt::problem
