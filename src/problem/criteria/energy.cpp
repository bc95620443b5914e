#include "problem/criteria/energy.hpp"

#include "problem/case.hpp"
#include "problem/constraints/actuator.hpp"
#include "problem/criteria/integral.hpp"

namespace motopt::problem {
namespace {

class Energy final : public IntegralCriterion {
 public:
  explicit Energy(const Model& model) : joule_coefficient_(Eigen::VectorXd::Zero(model.nq)) {
    for (int k = 0; k < model.nq; ++k) {
      const Actuator& a = model.actuators[k];
      joule_coefficient_[k] = a.winding_resistance / (a.kem() * a.kem());
    }
  }

 public:
  double integrand(const InstantState& st) const override {
    const auto& u = st.data.tau;
    return (joule_coefficient_.array() * u.array().square()).sum() + u.dot(st.qd);
  }

 protected:
  void add_integrand_du(const InstantState& st, double k, Eigen::VectorXd& out) const override {
    out += k * (2.0 * joule_coefficient_.cwiseProduct(st.data.tau) + st.qd);
  }
  void add_integrand_d2u(double k, Eigen::VectorXd& out) const override { out += 2.0 * k * joule_coefficient_; }
  bool has_power_term() const override { return true; }

 private:
  Eigen::VectorXd joule_coefficient_;  // R_j / Kem_j²
};

}  // namespace

std::shared_ptr<const CriterionSpec> EnergySpec::read(CaseReader&) { return std::make_shared<EnergySpec>(); }

std::unique_ptr<Criterion> EnergySpec::bind(const ProblemContext& ctx, const InstantOf&) const {
  if (!ctx.model.has_actuators) throw missing_actuator_data(ctx, "the energy criterion");
  return std::make_unique<Energy>(ctx.model);
}

std::unique_ptr<Criterion> EnergySpec::bind_if_available(const ProblemContext& ctx) {
  return ctx.model.has_actuators ? std::make_unique<Energy>(ctx.model) : nullptr;
}

}  // namespace motopt::problem
