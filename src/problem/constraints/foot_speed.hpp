#pragma once
// Point speeds at an instant ([[constraints.foot_speed]]): the speed d_W · ṗ_W of a point fixed in
// a link, along a world direction, bounded at s = at: min ≤ d_W · ṗ_W(q, q̇) ≤ max. [m/s]
// The point and its reading are shared with the foot_speed criterion (criteria/foot_speed.hpp).
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "problem/constraint.hpp"

namespace motopt::problem {

/// Speeds a case may bound: far beyond any robot's, and finite in every product of the rows.
inline constexpr double kMaxSpeed = 1e3;  // m/s

/// A point p_link fixed in `link` (link frame, m), its speed taken along the unit world direction
/// d_W at s = at (an interior instant: the motion is at rest at s = 0 and 1).
struct PointSpeed {
  std::string link;
  Vector3 point = Vector3::Zero();
  Vector3 direction = Vector3::UnitX();
  double at = 0.5;
};

/// Declares and reads link, point, direction (normalized, written normalized to the resolved
/// table) and at in `e` (a [[constraints.foot_speed]] element or [criterion]); `note` ends each doc.
PointSpeed read_point_speed(CaseReader& e, const std::string& note = "");

/// The point's link resolved on a robot: its index and the joints that move it. A link of the
/// root body (the support) never moves: an InputError naming `key`.
struct BoundPointSpeed {
  PointSpeed spec;
  int link = -1;
  std::vector<int> joints;
};
BoundPointSpeed bind_point_speed(const ProblemContext& ctx, const PointSpeed& spec, const std::string& key);

/// d_W · ṗ_W at st (after an RNEA at st's q, q̇, which fills st.data.v), m/s.
double point_speed(const Model& model, const InstantState& st, const BoundPointSpeed& p);
/// Its ∂/∂q and ∂/∂q̇ (nq each, zero off p.joints) into s.a and s.b.
void point_speed_gradient(const Model& model, const InstantState& st, const BoundPointSpeed& p, RowScratch& s);

struct FootSpeedBound {
  PointSpeed point;
  double min = 0.0;              // m/s
  std::optional<double> max;     // m/s, none: no upper bound
};

struct FootSpeedsSpec : ConstraintSpec {
  std::vector<FootSpeedBound> bounds;
  static std::shared_ptr<const ConstraintSpec> read(CaseReader& root, CaseReader& constraints);
  std::unique_ptr<ConstraintFamily> bind(const ProblemContext& ctx) const override;
};

}  // namespace motopt::problem
