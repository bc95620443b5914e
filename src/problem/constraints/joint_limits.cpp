#include "problem/constraints/joint_limits.hpp"

#include <algorithm>
#include <cmath>

#include "problem/case.hpp"

namespace motopt::problem {
namespace {

class JointLimits final : public ConstraintFamily {
 public:
  JointLimits(const ProblemContext& ctx, const JointLimitsSpec& spec)
      : nq_(ctx.model.nq), enabled_(spec.enabled), hull_(spec.on_control_points) {
    q_lo_ = ctx.model.q_min, q_hi_ = ctx.model.q_max;
    for (const auto& [name, deg] : spec.lower_deg) {
      const int k = joint_index(ctx, name, "constraints.joint_limits.lower_deg." + name);
      q_lo_[k] = std::max(q_lo_[k], deg * kDeg);
    }
    for (const auto& [name, deg] : spec.upper_deg) {
      const int k = joint_index(ctx, name, "constraints.joint_limits.upper_deg." + name);
      q_hi_[k] = std::min(q_hi_[k], deg * kDeg);
    }
    for (int k = 0; k < nq_ && enabled_; ++k)
      if (q_lo_[k] > q_hi_[k])
        throw InputError(ctx.c.file, 0, "constraints.joint_limits",
                         "joint '" + ctx.model.joint_names[k] + "' has an empty range after the overrides (lower " +
                             std::to_string(q_lo_[k] / kDeg) + "° > upper " + std::to_string(q_hi_[k] / kDeg) + "°)");
  }
  Curvature curvature() const override { return Curvature::kNone; }
  void path_rows(int instant, bool at_end, std::vector<Row>& rows) const override {
    if (!hull_) check_rows(instant, at_end, rows);
  }
  void check_rows(int instant, bool at_end, std::vector<Row>& rows) const override {
    if (!enabled_ || at_end) return;  // q = q_init / q_final there, held by the variable bounds
    for (int j = 0; j < nq_; ++j)
      if (std::isfinite(q_lo_[j]) || std::isfinite(q_hi_[j])) {
        Row r;
        r.instant = instant, r.index = j;
        r.lo = std::isfinite(q_lo_[j]) ? q_lo_[j] : -kIpoptInf;
        r.hi = std::isfinite(q_hi_[j]) ? q_hi_[j] : kIpoptInf;
        r.linear = true;
        r.joints = {j};
        rows.push_back(std::move(r));
      }
  }
  double value(const Row& r, const InstantState& st) const override { return st.q[r.index]; }
  void gradient(const Row&, InstantState&, RowScratch&, double* cq, double* cqd, double* cqdd) const override {
    cq[0] = 1.0, cqd[0] = 0.0, cqdd[0] = 0.0;
  }
  void restrict_joints(JointRanges& ranges) const override {
    if (!enabled_) return;
    ranges.lo = ranges.lo.cwiseMax(q_lo_);
    ranges.hi = ranges.hi.cwiseMin(q_hi_);
    if (hull_) std::fill(ranges.hull.begin(), ranges.hull.end(), 1);
  }

 private:
  int nq_;
  bool enabled_, hull_;
  Eigen::VectorXd q_lo_, q_hi_;
};

}  // namespace

std::shared_ptr<const ConstraintSpec> JointLimitsSpec::read(CaseReader&, CaseReader& constraints) {
  CaseReader t = constraints.section("joint_limits", "joint limits, eq. (13), at every interior constraint instant");
  auto spec = std::make_shared<JointLimitsSpec>();
  spec->enabled = t.boolean("enabled", true, "URDF joint limits on q (and the bounds of the end postures)");
  // Written to the resolved table only when given, so the cases that leave it out keep their hash.
  spec->on_control_points =
      t.optional_choice("at", "instants", {"instants", "control_points"},
                        "rows at the interior constraint instants, or bounds on every spline parameter (the "
                        "limits then hold at every t)") == "control_points";
  spec->lower_deg = t.number_map("lower_deg", Range::magnitude(kMaxAngleDeg), "deg",
                                 "raised lower limits per joint (the larger of this and the URDF's)");
  spec->upper_deg = t.number_map("upper_deg", Range::magnitude(kMaxAngleDeg), "deg",
                                 "lowered upper limits per joint (the smaller of this and the URDF's)");
  return spec;
}

std::unique_ptr<ConstraintFamily> JointLimitsSpec::bind(const ProblemContext& ctx) const {
  return std::make_unique<JointLimits>(ctx, *this);
}

}  // namespace motopt::problem
