#pragma once
// Positions, eq. (16), at given instants s = t/tf, on chosen world axes: a link frame's origin
// ([[constraints.position]]), the centre of mass ([[constraints.com]]), or the centre of mass at
// one instant equal to the one at another ([[constraints.com_equal]]). [m]
#include <memory>
#include <string>
#include <vector>

#include "problem/constraint.hpp"

namespace motopt::problem {

struct PositionSpec {      // p_W_link(q(at·tf)) = position on `axes`; link empty: the centre of mass
  std::string link;
  double at = 0.0;
  Vector3 position = Vector3::Zero();
  std::string axes = "xyz";
};
struct ComEqualSpec {      // c(q(at_a·tf)) = c(q(at_b·tf)) on `axes`
  double at_a = 0.0, at_b = 1.0;
  std::string axes = "z";
};

struct PositionsSpec : ConstraintSpec {
  std::vector<PositionSpec> positions;
  std::vector<PositionSpec> com_positions;
  std::vector<ComEqualSpec> com_equalities;
  static std::shared_ptr<const ConstraintSpec> read(CaseReader& root, CaseReader& constraints);
  std::unique_ptr<ConstraintFamily> bind(const ProblemContext& ctx) const override;
};

/// Reads an instant s = t/tf in [0, 1] (shared by the point families).
double read_instant(CaseReader& e, const std::string& key, const std::string& doc);
/// Reads a subset of "xyz" (each axis once).
std::string read_axes(CaseReader& e, const std::string& fallback, const std::string& doc);

}  // namespace motopt::problem
