// The kick's NLP evaluations and the whole kick solve (one thread).
#include <benchmark/benchmark.h>

#include <random>

#include "problem/motion_problem.hpp"
#include "solver/solve.hpp"

namespace motopt {
namespace {

struct Kick {
  problem::Case c = problem::load_case(std::string(MOTOPT_SOURCE_DIR) + "/studies/kick.toml");
  Model model = solver::load_case_model(c);
  problem::MotionProblem p{c, model};
  std::vector<double> x0, x1, g, grad, jac, lambda, hess;
  Kick() {
    x0.resize(p.num_variables());
    p.initial_point(x0.data());
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> u(-0.1, 0.1);
    for (size_t i = 0; i + 1 < x0.size(); ++i) x0[i] += u(rng);
    x1 = x0;
    g.resize(p.num_constraints()), grad.resize(p.num_variables()), jac.resize(p.num_jacobian_nonzeros());
    lambda.assign(p.num_constraints(), 0.01), hess.resize(p.num_hessian_nonzeros());
  }
  /// A fresh point each call so the evaluation cache never hits.
  const double* next() {
    x1[0] = x1[0] == x0[0] ? x0[0] + 1e-9 : x0[0];
    return x1.data();
  }
};

Kick& kick() {
  static Kick k;
  return k;
}

void BM_KickCriterionAndConstraints(benchmark::State& state) {
  Kick& k = kick();
  for (auto _ : state) {
    const double* x = k.next();
    benchmark::DoNotOptimize(k.p.objective(x));
    k.p.constraints(x, k.g.data());
  }
}
BENCHMARK(BM_KickCriterionAndConstraints)->Unit(benchmark::kMicrosecond);

void BM_KickAllGradients(benchmark::State& state) {
  Kick& k = kick();
  for (auto _ : state) {
    const double* x = k.next();
    k.p.objective_gradient(x, k.grad.data());
    k.p.jacobian(x, k.jac.data());
  }
}
BENCHMARK(BM_KickAllGradients)->Unit(benchmark::kMicrosecond);

/// What one L-BFGS iteration asks of us: values and all first derivatives at a new point.
void BM_KickIterationEvaluations(benchmark::State& state) {
  Kick& k = kick();
  for (auto _ : state) {
    const double* x = k.next();
    benchmark::DoNotOptimize(k.p.objective(x));
    k.p.constraints(x, k.g.data());
    k.p.objective_gradient(x, k.grad.data());
    k.p.jacobian(x, k.jac.data());
  }
}
BENCHMARK(BM_KickIterationEvaluations)->Unit(benchmark::kMicrosecond);

void BM_KickLagrangianHessian(benchmark::State& state) {
  Kick& k = kick();
  for (auto _ : state) k.p.lagrangian_hessian(k.next(), 1.0, k.lambda.data(), k.hess.data());
}
BENCHMARK(BM_KickLagrangianHessian)->Unit(benchmark::kMillisecond);

void solve_kick(benchmark::State& state, const std::vector<std::string>& overrides) {
  const problem::Case c = problem::load_case(std::string(MOTOPT_SOURCE_DIR) + "/studies/kick.toml", overrides);
  const Model model = solver::load_case_model(c);
  solver::SolveResult r;
  for (auto _ : state) r = solver::solve(c, model);
  state.counters["iterations"] = r.iterations;
  state.counters["ipopt_s"] = r.time_ipopt;
  state.counters["eval_s"] = r.time_evaluations;
  state.counters["optimal"] = r.optimal;
  state.counters["energy_J"] = r.energy;
}

void BM_KickSolve(benchmark::State& state) { solve_kick(state, {}); }
BENCHMARK(BM_KickSolve)->Unit(benchmark::kSecond)->Iterations(1);

void BM_KickSolveLbfgsOnly(benchmark::State& state) {
  solve_kick(state, {"solver.hessian=\"lbfgs\"", "solver.max_iter=300"});
}
BENCHMARK(BM_KickSolveLbfgsOnly)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace
}  // namespace motopt
