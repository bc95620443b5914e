#include "problem/constraints/energy_budget.hpp"

#include "problem/case.hpp"
#include "problem/constraints/actuator.hpp"
#include "problem/criteria/energy.hpp"

namespace motopt::problem {
namespace {

class EnergyBudget final : public ConstraintFamily {
 public:
  EnergyBudget(const ProblemContext& ctx, double max) : energy_(EnergySpec::bind_if_available(ctx)), max_(max) {
    if (!energy_) throw missing_actuator_data(ctx, "constraints.energy_budget");
  }
  Curvature curvature() const override { return Curvature::kDynamics; }
  void integral_rows(std::vector<Row>& rows) const override {
    Row r;
    r.integral = true, r.lo = -kIpoptInf, r.hi = max_, r.tf_dependent = true;
    rows.push_back(std::move(r));
  }
  const Criterion* integral_term(const Row&) const override { return energy_.get(); }
  // An integral row is evaluated through integral_term.
  double value(const Row&, const InstantState&) const override { return 0.0; }
  void gradient(const Row&, InstantState&, RowScratch&, double*, double*, double*) const override {}

 private:
  std::unique_ptr<Criterion> energy_;
  double max_;
};

}  // namespace

std::shared_ptr<const ConstraintSpec> EnergyBudgetSpec::read(CaseReader&, CaseReader& constraints) {
  CaseReader t = constraints.section("energy_budget", "the energy of eq. (20) over the motion at most max");
  const std::optional<double> max = t.optional_number("max", Range::closed(-1e6, 1e6), "J",
                                                      "the budget (none: no budget row)");
  if (!max) return nullptr;
  auto spec = std::make_shared<EnergyBudgetSpec>();
  spec->max = *max;
  return spec;
}

std::unique_ptr<ConstraintFamily> EnergyBudgetSpec::bind(const ProblemContext& ctx) const {
  return std::make_unique<EnergyBudget>(ctx, max);
}

}  // namespace motopt::problem
