// Every constraint family and criterion, one line each. Families lay out their rows in this order.
#include "problem/constraint.hpp"
#include "problem/constraints/actuator.hpp"
#include "problem/constraints/contact.hpp"
#include "problem/constraints/energy_budget.hpp"
#include "problem/constraints/fixed_joints.hpp"
#include "problem/constraints/foot_speed.hpp"
#include "problem/constraints/half_space.hpp"
#include "problem/constraints/joint_limits.hpp"
#include "problem/constraints/orientation.hpp"
#include "problem/constraints/position.hpp"
#include "problem/constraints/self_collision.hpp"
#include "problem/constraints/velocity.hpp"
#include "problem/criteria/energy.hpp"
#include "problem/criteria/foot_speed.hpp"
#include "problem/criteria/time.hpp"
#include "problem/criteria/torque_squared.hpp"
#include "problem/criterion.hpp"

namespace motopt::problem {

const std::vector<ConstraintEntry>& constraint_registry() {
  static const std::vector<ConstraintEntry> families = {
      {"joint_limits", "rad", &JointLimitsSpec::read},
      {"actuator", "fraction of the envelope", &ActuatorSpec::read},
      {"velocity", "fraction of q̇_max", &VelocitySpec::read},
      {"contact", "wrench / robot weight", &ContactSpec::read},
      {"position", "m", &PositionsSpec::read},
      {"half_space", "m", &HalfSpacesSpec::read},
      {"self_collision", "m", &SelfCollisionSpec::read},
      {"orientation", "sin of the angle error", &OrientationsSpec::read},
      {"fixed_joints", "rad", &FixedJointsSpec::read},
      {"energy_budget", "J", &EnergyBudgetSpec::read},
      {"foot_speed", "m/s", &FootSpeedsSpec::read},
  };
  return families;
}

const std::vector<CriterionEntry>& criterion_registry() {
  static const std::vector<CriterionEntry> criteria = {
      {"energy", "the energy of eq. (20), J", &EnergySpec::read},
      {"torque_squared", "∫ Σ u² dt", &TorqueSquaredSpec::read},
      {"foot_speed", "−(a point's speed along a world direction at an instant), m/s", &FootSpeedSpec::read},
      {"time", "the duration tf, s (needs motion.tf_free)", &TimeSpec::read},
  };
  return criteria;
}

}  // namespace motopt::problem
