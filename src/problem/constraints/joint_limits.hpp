#pragma once
// Joint limits, eq. (13): q_lo ≤ q_j(t_k) ≤ q_hi at every interior constraint instant (the ends are
// held by the variable bounds), from the URDF with the case's tighter overrides
// [constraints.joint_limits] lower_deg / upper_deg (e.g. the support knee bent ≥ 20°). [rad]
// With `at = "control_points"` they are bounds on every spline parameter instead (no rows): by the
// convex-hull property of B-splines q(t) then holds its range at every t, not only at the instants.
#include <map>
#include <memory>
#include <string>

#include "problem/constraint.hpp"

namespace motopt::problem {

struct JointLimitsSpec : ConstraintSpec {
  bool enabled = true;   // disabled: no rows, no bounds, the overrides' joint names still checked
  bool on_control_points = false;  // bounds on every spline parameter instead of rows at the instants
  std::map<std::string, double> lower_deg, upper_deg;
  static std::shared_ptr<const ConstraintSpec> read(CaseReader& root, CaseReader& constraints);
  std::unique_ptr<ConstraintFamily> bind(const ProblemContext& ctx) const override;
};

}  // namespace motopt::problem
