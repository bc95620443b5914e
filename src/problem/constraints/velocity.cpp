#include "problem/constraints/velocity.hpp"

#include <cmath>

#include "problem/case.hpp"

namespace motopt::problem {
namespace {

class VelocityLimits final : public ConstraintFamily {
 public:
  VelocityLimits(const ProblemContext& ctx, bool on_control_points)
      : model_(ctx.model), on_control_points_(on_control_points) {}
  Curvature curvature() const override { return Curvature::kNone; }  // linear in q̇
  void path_rows(int instant, bool at_end, std::vector<Row>& rows) const override {
    if (!on_control_points_) check_rows(instant, at_end, rows);
  }
  void check_rows(int instant, bool at_end, std::vector<Row>& rows) const override {
    if (at_end) return;
    for (int j = 0; j < model_.nq; ++j)
      if (std::isfinite(model_.qd_max[j])) {
        Row r;
        r.instant = instant, r.index = j, r.lo = -1.0, r.hi = 1.0, r.tf_dependent = true;
        r.joints = {j};
        rows.push_back(std::move(r));
      }
  }
  // On the control points: q̇ = q'(s)/tf and |q'(s)| ≤ max_i |Q_i| (convex hull), so
  // −q̇_max tf ≤ Q_i ≤ q̇_max tf for every i bounds |q̇(t)| ≤ q̇_max at every t. As Q_i/q̇_max ∓ tf,
  // the rows are linear in x, two per Q_i with tf free, one with fixed bounds otherwise.
  void parameter_rows(const ParameterLayout& layout, std::vector<Row>& rows) const override {
    if (!on_control_points_) return;
    const auto points = layout.spline.derivative_points();
    for (int j = 0; j < model_.nq; ++j) {
      if (!std::isfinite(model_.qd_max[j])) continue;
      for (size_t i = 0; i < points.size(); ++i) {
        const auto& dp = points[i];
        const double c = dp.scale / model_.qd_max[j];  // s per unit of p
        Row r;
        r.index = j, r.component = static_cast<int>(i), r.linear = true;
        r.x_terms = {{j * layout.np + dp.to, c}, {j * layout.np + dp.from, -c}};
        if (layout.tf_column < 0) {
          r.lo = -layout.tf_fixed, r.hi = layout.tf_fixed, r.per_tf = true;
          rows.push_back(std::move(r));
          continue;
        }
        Row upper = r, lower = std::move(r);
        upper.x_terms.push_back({layout.tf_column, -1.0}), upper.lo = -kIpoptInf, upper.hi = 0.0, upper.per_tf = true;
        lower.x_terms.push_back({layout.tf_column, 1.0}), lower.lo = 0.0, lower.hi = kIpoptInf, lower.per_tf = true;
        lower.kind = 1;
        rows.push_back(std::move(upper));
        rows.push_back(std::move(lower));
      }
    }
  }
  double value(const Row& r, const InstantState& st) const override { return st.qd[r.index] / model_.qd_max[r.index]; }
  void gradient(const Row& r, InstantState&, RowScratch&, double* cq, double* cqd, double* cqdd) const override {
    cq[0] = 0.0, cqd[0] = 1.0 / model_.qd_max[r.index], cqdd[0] = 0.0;
  }

 private:
  const Model& model_;
  bool on_control_points_;
};

}  // namespace

std::shared_ptr<const ConstraintSpec> VelocitySpec::read(CaseReader&, CaseReader& constraints) {
  CaseReader t = constraints.section("actuator", "the motors' torque–speed envelope, eq. (14), and the velocity limits");
  const bool enabled = t.boolean("velocity_limits", true, "|q̇| ≤ the URDF's velocity limit at every interior instant");
  // Written to the resolved table only when given, so the cases that leave it out keep their hash.
  const bool on_control_points =
      t.optional_choice("velocity_limits_at", "instants", {"instants", "control_points"},
                        "rows at the interior constraint instants, or linear rows on the control points of q'(s) "
                        "(the limits then hold at every t)") == "control_points";
  if (!enabled) return nullptr;
  auto spec = std::make_shared<VelocitySpec>();
  spec->on_control_points = on_control_points;
  return spec;
}

std::unique_ptr<ConstraintFamily> VelocitySpec::bind(const ProblemContext& ctx) const {
  return std::make_unique<VelocityLimits>(ctx, on_control_points);
}

}  // namespace motopt::problem
