#pragma once
// Orientations, eq. (18): a link frame's rotation at an instant equals a target, as the three
// components of e = ½ (A − Aᵀ)^∨ = sin θ · axis with A = R_targetᵀ R_W_link. [sin of the angle error]
#include <memory>
#include <string>
#include <vector>

#include "problem/constraint.hpp"

namespace motopt::problem {

struct OrientationSpec {
  std::string link;
  double at = 0.0;
  Matrix3 R_target = Matrix3::Identity();
  Vector3 rpy_deg = Vector3::Zero();   // as written (URDF roll-pitch-yaw, degrees)
};

struct OrientationsSpec : ConstraintSpec {
  std::vector<OrientationSpec> orientations;
  static std::shared_ptr<const ConstraintSpec> read(CaseReader& root, CaseReader& constraints);
  std::unique_ptr<ConstraintFamily> bind(const ProblemContext& ctx) const override;
};

}  // namespace motopt::problem
