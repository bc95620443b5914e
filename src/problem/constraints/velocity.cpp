#include "problem/constraints/velocity.hpp"

#include <cmath>

#include "problem/case.hpp"

namespace motopt::problem {
namespace {

class VelocityLimits final : public ConstraintFamily {
 public:
  explicit VelocityLimits(const ProblemContext& ctx) : model_(ctx.model) {}
  Curvature curvature() const override { return Curvature::kNone; }  // linear in q̇
  void path_rows(int instant, bool at_end, std::vector<Row>& rows) const override {
    if (at_end) return;
    for (int j = 0; j < model_.nq; ++j)
      if (std::isfinite(model_.qd_max[j])) {
        Row r;
        r.instant = instant, r.index = j, r.lo = -1.0, r.hi = 1.0, r.tf_dependent = true;
        r.joints = {j};
        rows.push_back(std::move(r));
      }
  }
  double value(const Row& r, const InstantState& st) const override { return st.qd[r.index] / model_.qd_max[r.index]; }
  void gradient(const Row& r, InstantState&, RowScratch&, double* cq, double* cqd, double* cqdd) const override {
    cq[0] = 0.0, cqd[0] = 1.0 / model_.qd_max[r.index], cqdd[0] = 0.0;
  }

 private:
  const Model& model_;
};

}  // namespace

std::shared_ptr<const ConstraintSpec> VelocitySpec::read(CaseReader&, CaseReader& constraints) {
  CaseReader t = constraints.section("actuator", "the motors' torque–speed envelope, eq. (14), and the velocity limits");
  const bool enabled = t.boolean("velocity_limits", true, "|q̇| ≤ the URDF's velocity limit at every interior instant");
  return enabled ? std::make_shared<VelocitySpec>() : nullptr;
}

std::unique_ptr<ConstraintFamily> VelocitySpec::bind(const ProblemContext& ctx) const {
  return std::make_unique<VelocityLimits>(ctx);
}

}  // namespace motopt::problem
