#pragma once
// Half-spaces, eq. (17): a link frame's origin stays on one side of a plane at every constraint
// instant, normal · p_W_link ≤ normal · point (the paper's hand-tuned guard against self-collision). [m]
#include <memory>
#include <string>
#include <vector>

#include "problem/constraint.hpp"

namespace motopt::problem {

struct HalfSpaceSpec {
  std::string link;
  Vector3 normal = Vector3::UnitZ();  // unit
  Vector3 point = Vector3::Zero();
};

struct HalfSpacesSpec : ConstraintSpec {
  std::vector<HalfSpaceSpec> half_spaces;
  static std::shared_ptr<const ConstraintSpec> read(CaseReader& root, CaseReader& constraints);
  std::unique_ptr<ConstraintFamily> bind(const ProblemContext& ctx) const override;
};

}  // namespace motopt::problem
