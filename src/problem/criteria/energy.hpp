#pragma once
// The energy of eq. (20): ∫ Σ_j (R_j/K_j² u_j² + u_j q̇_j) dt, the Joule losses of the motors plus
// the mechanical work (Kem_j = K_j the motor constant through the gear). [J]
#include <memory>

#include "problem/criterion.hpp"

namespace motopt::problem {

struct EnergySpec : CriterionSpec {
  static std::shared_ptr<const CriterionSpec> read(CaseReader& criterion);
  std::unique_ptr<Criterion> bind(const ProblemContext& ctx, const InstantOf& instant_of) const override;
  /// The energy on a robot, for reporting whatever the criterion; null without actuator data.
  static std::unique_ptr<Criterion> bind_if_available(const ProblemContext& ctx);
};

}  // namespace motopt::problem
