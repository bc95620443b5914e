#pragma once
// The speed of a point of a link along a world direction at one instant, maximized: Ipopt
// minimizes C = −d_W · ṗ_W(q, q̇) at s = at (one share, the negated speed). [m/s]
#include <memory>

#include "problem/constraints/foot_speed.hpp"
#include "problem/criterion.hpp"

namespace motopt::problem {

struct FootSpeedSpec : CriterionSpec {
  PointSpeed point;  // criterion.link, point, direction, at
  static std::shared_ptr<const CriterionSpec> read(CaseReader& criterion);
  std::unique_ptr<Criterion> bind(const ProblemContext& ctx, const InstantOf& instant_of) const override;
  void point_instants(std::vector<double>& s) const override { s.push_back(point.at); }
};

}  // namespace motopt::problem
