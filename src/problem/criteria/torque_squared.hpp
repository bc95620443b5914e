#pragma once
// The torque norm ∫ Σ_j u_j² dt. [N²·m²·s]
#include <memory>

#include "problem/criterion.hpp"

namespace motopt::problem {

struct TorqueSquaredSpec : CriterionSpec {
  static std::shared_ptr<const CriterionSpec> read(CaseReader& criterion);
  std::unique_ptr<Criterion> bind(const ProblemContext& ctx, const InstantOf& instant_of) const override;
};

}  // namespace motopt::problem
