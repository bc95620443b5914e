#include "problem/constraints/fixed_joints.hpp"

#include "problem/case.hpp"

namespace motopt::problem {
namespace {

class FixedJoints final : public ConstraintFamily {
 public:
  FixedJoints(const ProblemContext& ctx, const FixedJointsSpec& spec) {
    for (const auto& [name, deg] : spec.value_deg)
      fixed_.emplace_back(joint_index(ctx, name, "constraints.fixed_joints.value_deg." + name), deg * kDeg);
  }
  Curvature curvature() const override { return Curvature::kNone; }
  double value(const Row&, const InstantState&) const override { return 0.0; }
  void gradient(const Row&, InstantState&, RowScratch&, double*, double*, double*) const override {}
  void restrict_joints(JointRanges& ranges) const override {
    for (const auto& [j, value] : fixed_) ranges.fixed[j] = value;
  }

 private:
  std::vector<std::pair<int, double>> fixed_;
};

}  // namespace

std::shared_ptr<const ConstraintSpec> FixedJointsSpec::read(CaseReader&, CaseReader& constraints) {
  CaseReader t = constraints.section("fixed_joints", "joints held still, eq. (19)");
  auto spec = std::make_shared<FixedJointsSpec>();
  spec->value_deg = t.number_map("value_deg", Range::magnitude(kMaxAngleDeg), "deg", "the value each listed joint is held at");
  return spec->value_deg.empty() ? nullptr : spec;
}

std::unique_ptr<ConstraintFamily> FixedJointsSpec::bind(const ProblemContext& ctx) const {
  return std::make_unique<FixedJoints>(ctx, *this);
}

}  // namespace motopt::problem
