#pragma once
// Joint limits, eq. (13): q_lo ≤ q_j(t_k) ≤ q_hi at every interior constraint instant (the ends are
// held by the variable bounds), from the URDF with the case's tighter overrides
// [constraints.joint_limits] lower_deg / upper_deg (e.g. the support knee bent ≥ 20°). [rad]
#include <map>
#include <memory>
#include <string>

#include "problem/constraint.hpp"

namespace motopt::problem {

struct JointLimitsSpec : ConstraintSpec {
  bool enabled = true;   // disabled: no rows, no bounds, the overrides' joint names still checked
  std::map<std::string, double> lower_deg, upper_deg;
  static std::shared_ptr<const ConstraintSpec> read(CaseReader& root, CaseReader& constraints);
  std::unique_ptr<ConstraintFamily> bind(const ProblemContext& ctx) const override;
};

}  // namespace motopt::problem
