#pragma once
// The support contact, eq. (15), at every constraint instant, from the base wrench W = (n, f) the
// floor exerts at the support frame's origin, z_surf above the sole, each row divided by the
// robot's weight m g: the friction cone f_x² + f_y² ≤ μ² f_z², no take-off f_z ≥ fz_min, and the
// centre of pressure inside the sole rectangle. [wrench / robot weight]
#include <memory>

#include "problem/constraint.hpp"

namespace motopt::problem {

struct ContactSpec : ConstraintSpec {
  double mu = 0.7;
  double sole_x_min = -0.1, sole_x_max = 0.1, sole_y_min = -0.05, sole_y_max = 0.05;
  double fz_min = 0.0;  // N
  static std::shared_ptr<const ConstraintSpec> read(CaseReader& root, CaseReader& constraints);
  std::unique_ptr<ConstraintFamily> bind(const ProblemContext& ctx) const override;
};

}  // namespace motopt::problem
