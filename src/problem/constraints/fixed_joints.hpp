#pragma once
// Fixed joints, eq. (19): q_j(t) ≡ value, by bounding all of joint j's spline parameters to it
// (no rows). [rad]
#include <map>
#include <memory>
#include <string>

#include "problem/constraint.hpp"

namespace motopt::problem {

struct FixedJointsSpec : ConstraintSpec {
  std::map<std::string, double> value_deg;
  static std::shared_ptr<const ConstraintSpec> read(CaseReader& root, CaseReader& constraints);
  std::unique_ptr<ConstraintFamily> bind(const ProblemContext& ctx) const override;
};

}  // namespace motopt::problem
