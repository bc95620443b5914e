#pragma once
// An energy budget: the energy of eq. (20) over the whole motion at most `max` (one row, a sum over
// the integration points, so it touches every parameter). With a speed or time criterion it asks
// for the best motion within a given energy. [J]
#include <memory>

#include "problem/constraint.hpp"

namespace motopt::problem {

struct EnergyBudgetSpec : ConstraintSpec {
  double max = 0.0;  // J
  static std::shared_ptr<const ConstraintSpec> read(CaseReader& root, CaseReader& constraints);
  std::unique_ptr<ConstraintFamily> bind(const ProblemContext& ctx) const override;
};

}  // namespace motopt::problem
