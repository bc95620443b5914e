#pragma once
// Velocity limits: |q̇_j| ≤ q̇_max,j from the URDF at every interior constraint instant (q̇ = 0 at
// both ends of a point-to-point motion), or on the control points of q'(s) so that they hold at
// every t. [fraction of q̇_max]
#include <memory>

#include "problem/constraint.hpp"

namespace motopt::problem {

struct VelocitySpec : ConstraintSpec {
  static std::shared_ptr<const ConstraintSpec> read(CaseReader& root, CaseReader& constraints);
  std::unique_ptr<ConstraintFamily> bind(const ProblemContext& ctx) const override;
  bool on_control_points = false;  // constraints.actuator.velocity_limits_at = "control_points"
};

}  // namespace motopt::problem
