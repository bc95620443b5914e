#pragma once
// The duration, minimized: C = tf (no share at any instant, C_tf(tf) = tf). It needs a free tf
// (motion.tf_free = true). [s]
#include <memory>

#include "problem/criterion.hpp"

namespace motopt::problem {

struct TimeSpec : CriterionSpec {
  static std::shared_ptr<const CriterionSpec> read(CaseReader& criterion);
  /// InputError naming criterion.type when tf is fixed (the criterion would be a constant).
  std::unique_ptr<Criterion> bind(const ProblemContext& ctx, const InstantOf& instant_of) const override;
};

}  // namespace motopt::problem
