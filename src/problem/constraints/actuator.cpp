#include "problem/constraints/actuator.hpp"

#include "problem/case.hpp"

namespace motopt::problem {
namespace {

class ActuatorLimits final : public ConstraintFamily {
 public:
  explicit ActuatorLimits(const ProblemContext& ctx) : model_(ctx.model) {
    related_.resize(model_.nq);
    for (int j = 0; j < model_.nq; ++j)
      for (int k = 0; k < model_.nq; ++k)
        if (model_.related(j, k)) related_[j].push_back(k);  // the joints u_j depends on
  }
  Curvature curvature() const override { return Curvature::kDynamics; }
  void path_rows(int instant, bool, std::vector<Row>& rows) const override {
    for (int j = 0; j < model_.nq; ++j) {
      Row r;
      r.instant = instant, r.index = j, r.lo = -1.0, r.hi = 1.0, r.tf_dependent = true;
      r.joints = related_[j];
      rows.push_back(std::move(r));
    }
  }
  double value(const Row& r, const InstantState& st) const override {
    const Actuator& a = model_.actuators[r.index];
    return st.data.tau[r.index] / a.stall_torque + st.qd[r.index] / a.no_load_speed;
  }
  void gradient(const Row& r, InstantState& st, RowScratch&, double* cq, double* cqd, double* cqdd) const override {
    const Actuator& a = model_.actuators[r.index];
    const auto& d = st.data;
    for (size_t e = 0; e < r.joints.size(); ++e) {
      const int j = r.joints[e];
      cq[e] = d.dtau_dq(r.index, j) / a.stall_torque;
      cqd[e] = d.dtau_dqd(r.index, j) / a.stall_torque + (j == r.index ? 1.0 / a.no_load_speed : 0.0);
      cqdd[e] = d.dtau_dqdd(r.index, j) / a.stall_torque;
    }
  }
  // Linear in u (y); its q̇/ω0 term has a constant gradient.
  void add_dynamics_weights(const Row& r, const InstantState&, double l, DynamicsWeights& w) const override {
    w.y[r.index] += l / model_.actuators[r.index].stall_torque;
  }

 private:
  const Model& model_;
  std::vector<std::vector<int>> related_;
};

}  // namespace

InputError missing_actuator_data(const ProblemContext& ctx, const std::string& what) {
  return InputError(ctx.c.file, 0, "", what + " needs actuator data (" + default_actuators_path(ctx.model.urdf_path) +
                                           " not found; set robot.actuators)");
}

std::shared_ptr<const ConstraintSpec> ActuatorSpec::read(CaseReader&, CaseReader& constraints) {
  CaseReader t = constraints.section("actuator", "the motors' torque–speed envelope, eq. (14), and the velocity limits");
  const bool enabled = t.boolean("enabled", true, "u/u_stall + q̇/ω0 ∈ [−1, 1] at every constraint instant");
  return enabled ? std::make_shared<ActuatorSpec>() : nullptr;
}

std::unique_ptr<ConstraintFamily> ActuatorSpec::bind(const ProblemContext& ctx) const {
  if (!ctx.model.has_actuators) throw missing_actuator_data(ctx, "constraints.actuator");
  return std::make_unique<ActuatorLimits>(ctx);
}

}  // namespace motopt::problem
