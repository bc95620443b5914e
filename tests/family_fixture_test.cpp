// One test body over every registered constraint family and criterion (problem/registry.cpp): each
// has an example case, tests/data/families/<name>.toml or tests/data/criteria/<name>.toml, and
// passes the same checks there: the Jacobian and the objective gradient against central
// differences with the declared sparsity exact, and the Lagrangian Hessian against differences of
// the analytic gradient, with the family's rows alone and with the criterion alone.
#include <gtest/gtest.h>

#include <filesystem>
#include <random>

#include "problem/constraint.hpp"
#include "problem/criterion.hpp"
#include "problem/motion_problem.hpp"
#include "problem_checks.hpp"
#include "solver/solve.hpp"

namespace motopt::problem {
namespace {

std::string data(const std::string& folder, const std::string& name) {
  return std::string(MOTOPT_SOURCE_DIR) + "/tests/data/" + folder + "/" + name + ".toml";
}

std::vector<std::string> family_names() {
  std::vector<std::string> v;
  for (const ConstraintEntry& e : constraint_registry()) v.push_back(e.name);
  return v;
}
std::vector<std::string> criterion_names() {
  std::vector<std::string> v;
  for (const CriterionEntry& e : criterion_registry()) v.push_back(e.name);
  return v;
}

class FamilyFixture : public ::testing::TestWithParam<std::string> {};

TEST_P(FamilyFixture, DerivativesAndHessianMatchDifferences) {
  const std::string name = GetParam(), path = data("families", name);
  ASSERT_TRUE(std::filesystem::exists(path)) << "family '" << name << "' has no example case " << path;
  const Case c = load_case(path);
  const Model model = solver::load_case_model(c);
  MotionProblem p(c, model);
  std::mt19937 rng(41);
  const std::vector<double> x = random_point(p, rng), lambda = random_multipliers(p, rng);
  check_derivatives(p, x);
  std::vector<double> only(lambda.size(), 0.0);
  bool nonlinear = false;
  int rows = 0;
  for (int r = 0; r < p.num_constraints(); ++r)
    if (p.row_family(r) == name) only[r] = lambda[r], ++rows, nonlinear |= !p.row_is_linear(r);
  if (rows == 0) {  // a family of bounds alone (fixed joints): its example must show them
    std::vector<double> lo(p.num_variables()), hi(p.num_variables());
    p.variable_bounds(lo.data(), hi.data());
    int fixed = 0;
    for (size_t i = 0; i < lo.size(); ++i) fixed += lo[i] == hi[i];
    EXPECT_GT(fixed, 0) << name << ": no rows and no fixed variables";
    return;
  }
  check_hessian(p, x, 0.0, only, name + " rows alone", nonlinear);
}

INSTANTIATE_TEST_SUITE_P(Registry, FamilyFixture, ::testing::ValuesIn(family_names()),
                         [](const auto& info) { return info.param; });

class CriterionFixture : public ::testing::TestWithParam<std::string> {};

TEST_P(CriterionFixture, DerivativesAndHessianMatchDifferences) {
  const std::string name = GetParam(), path = data("criteria", name);
  ASSERT_TRUE(std::filesystem::exists(path)) << "criterion '" << name << "' has no example case " << path;
  const Case c = load_case(path);
  ASSERT_EQ(c.criterion_type, name);
  const Model model = solver::load_case_model(c);
  MotionProblem p(c, model);
  std::mt19937 rng(43);
  const std::vector<double> x = random_point(p, rng), lambda = random_multipliers(p, rng);
  check_derivatives(p, x);
  // A criterion linear in x (the duration tf) has no curvature of its own: H must then be zero.
  const Criterion& f = p.criterion();
  const bool curved = f.curvature() != Curvature::kNone || f.tf_term_curvature(p.tf(x.data())) != 0.0;
  check_hessian(p, x, 1.0, std::vector<double>(lambda.size(), 0.0), name + " alone", curved);
  check_hessian(p, x, 0.6, lambda, name + " with every row of its case");
}

INSTANTIATE_TEST_SUITE_P(Registry, CriterionFixture, ::testing::ValuesIn(criterion_names()),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace motopt::problem
