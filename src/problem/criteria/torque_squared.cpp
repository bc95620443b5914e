#include "problem/criteria/torque_squared.hpp"

#include "problem/criteria/integral.hpp"

namespace motopt::problem {
namespace {

class TorqueSquared final : public IntegralCriterion {
 protected:
  double integrand(const InstantState& st) const override { return st.data.tau.squaredNorm(); }
  void add_integrand_du(const InstantState& st, double k, Eigen::VectorXd& out) const override {
    out += k * (2.0 * st.data.tau);
  }
  void add_integrand_d2u(double k, Eigen::VectorXd& out) const override { out.array() += 2.0 * k; }
  bool has_power_term() const override { return false; }
};

}  // namespace

std::shared_ptr<const CriterionSpec> TorqueSquaredSpec::read(CaseReader&) { return std::make_shared<TorqueSquaredSpec>(); }

std::unique_ptr<Criterion> TorqueSquaredSpec::bind(const ProblemContext&, const InstantOf&) const {
  return std::make_unique<TorqueSquared>();
}

}  // namespace motopt::problem
