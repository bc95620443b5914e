#include "problem/criteria/time.hpp"

#include "model/errors.hpp"
#include "problem/case.hpp"

namespace motopt::problem {
namespace {

class Time final : public Criterion {
 public:
  Curvature curvature() const override { return Curvature::kNone; }
  bool has_share(const InstantInfo&) const override { return false; }
  double value(const std::vector<InstantState>&, const std::vector<double>&, double) const override { return 0.0; }
  void add_share_gradient(const InstantInfo&, const InstantState&, double, double, RowScratch&, double*) const override {}
  double share_tf_partial(const InstantInfo&, const InstantState&, double, double) const override { return 0.0; }
  // C_tf = tf: derivative 1, curvature 0.
  double tf_term(double tf) const override { return tf; }
  double tf_term_derivative(double) const override { return 1.0; }
  double tf_term_curvature(double) const override { return 0.0; }
};

}  // namespace

std::shared_ptr<const CriterionSpec> TimeSpec::read(CaseReader&) { return std::make_shared<TimeSpec>(); }

std::unique_ptr<Criterion> TimeSpec::bind(const ProblemContext& ctx, const InstantOf&) const {
  if (!ctx.c.tf_free)
    throw InputError(ctx.c.file, 0, "criterion.type",
                     "\"time\" minimizes tf and needs motion.tf_free = true (a fixed tf is a constant criterion)");
  return std::make_unique<Time>();
}

}  // namespace motopt::problem
