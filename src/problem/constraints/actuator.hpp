#pragma once
// Actuator limits, eq. (14): the torque–speed envelope of each joint's motor,
// u_j/u_stall + q̇_j/ω0 ∈ [−1, 1], at every constraint instant. [fraction of the envelope]
#include <memory>

#include "model/errors.hpp"
#include "problem/constraint.hpp"

namespace motopt::problem {

struct ActuatorSpec : ConstraintSpec {
  static std::shared_ptr<const ConstraintSpec> read(CaseReader& root, CaseReader& constraints);
  std::unique_ptr<ConstraintFamily> bind(const ProblemContext& ctx) const override;
};

/// The InputError for a case that needs actuator data the robot does not have.
InputError missing_actuator_data(const ProblemContext& ctx, const std::string& what);

}  // namespace motopt::problem
