// Cost of the dynamics on HRP-2 rooted at the right foot (the kick's support), at one random state:
// RNEA, its analytic derivatives, and the central finite differences they replace; the q-columns of
// the state Hessian of yᵀu + zᵀW in closed form and by the forward differences they replace; its
// q̇ block (velocity_hessian) by subtree sums and by the former per-body chain loop.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "../test_util.hpp"
#include "../velocity_hessian_reference.hpp"
#include "dynamics/rnea.hpp"
#include "dynamics/rnea_second_order.hpp"

namespace motopt {
namespace {

// Central-difference step of tests/rnea_derivatives_test.cpp.
constexpr double kStep = 1e-6;

struct Hrp2AtRandomState {
  Hrp2AtRandomState()
      : model(load_model(test::robot_path("hrp2.urdf"), std::string("RLEG_LINK5"))),
        data(model),
        friction(dynamics::JointFriction::from_model(model, 100.0)) {
    std::mt19937 rng(2024);
    state = test::random_state(model, rng);
  }
  Model model;
  dynamics::Data data;
  dynamics::JointFriction friction;
  test::RandomState state;
};

void BM_Rnea(benchmark::State& bench) {
  Hrp2AtRandomState h;
  for (auto _ : bench) {
    dynamics::rnea(h.model, h.data, h.friction, h.state.q, h.state.qd, h.state.qdd);
    benchmark::DoNotOptimize(h.data.tau.data());
    benchmark::DoNotOptimize(h.data.base_wrench.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_Rnea);

void BM_RneaDerivatives(benchmark::State& bench) {
  Hrp2AtRandomState h;
  for (auto _ : bench) {
    dynamics::rnea_derivatives(h.model, h.data, h.friction, h.state.q, h.state.qd, h.state.qdd);
    benchmark::DoNotOptimize(h.data.dtau_dq.data());
    benchmark::DoNotOptimize(h.data.dtau_dqd.data());
    benchmark::DoNotOptimize(h.data.dtau_dqdd.data());
    benchmark::DoNotOptimize(h.data.dwrench_dq.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_RneaDerivatives);

/// The Hessian's walk along q: one full rnea_derivatives, then for each joint d the update with
/// q_{d−1} restored and q_d moved (what lagrangian_hessian does at every instant). Reported per
/// joint, to compare with one full call.
void BM_RneaDerivativesUpdateWalk(benchmark::State& bench) {
  Hrp2AtRandomState h;
  h.data.keep_body_inertias = true;
  const int n = h.model.nq;
  Eigen::VectorXd q = h.state.q;
  for (auto _ : bench) {
    dynamics::rnea_derivatives(h.model, h.data, h.friction, q, h.state.qd, h.state.qdd);
    for (int d = 1; d < n; ++d) {
      q[d - 1] = h.state.q[d - 1];
      q[d] = h.state.q[d] + 1e-8;
      const int changed[2] = {d - 1, d};
      dynamics::rnea_derivatives_update(h.model, h.data, h.friction, q, h.state.qd, h.state.qdd, changed);
      benchmark::DoNotOptimize(h.data.dtau_dq.data());
      benchmark::ClobberMemory();
    }
    q[n - 1] = h.state.q[n - 1];
  }
  bench.SetItemsProcessed(bench.iterations() * n);
  bench.counters["per_joint_us"] =
      benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_RneaDerivativesUpdateWalk);

/// The same Jacobians (of u and of the base wrench, w.r.t. q, qd, qdd) by central differences:
/// 2 · 3 · nq = 180 RNEA calls.
void BM_FiniteDifferenceDerivatives(benchmark::State& bench) {
  Hrp2AtRandomState h;
  const int n = h.model.nq;
  Eigen::MatrixXd J_tau(n, 3 * n);
  Eigen::Matrix<double, 6, Eigen::Dynamic> J_wrench(6, 3 * n);
  test::RandomState x = h.state;
  for (auto _ : bench) {
    for (int which = 0; which < 3; ++which) {
      Eigen::VectorXd& v = which == 0 ? x.q : which == 1 ? x.qd : x.qdd;
      for (int j = 0; j < n; ++j) {
        const double v0 = v[j];
        v[j] = v0 + kStep;
        dynamics::rnea(h.model, h.data, h.friction, x.q, x.qd, x.qdd);
        J_tau.col(which * n + j) = h.data.tau;
        J_wrench.col(which * n + j) = h.data.base_wrench;
        v[j] = v0 - kStep;
        dynamics::rnea(h.model, h.data, h.friction, x.q, x.qd, x.qdd);
        J_tau.col(which * n + j) = (J_tau.col(which * n + j) - h.data.tau) / (2 * kStep);
        J_wrench.col(which * n + j) = (J_wrench.col(which * n + j) - h.data.base_wrench) / (2 * kStep);
        v[j] = v0;
      }
    }
    benchmark::DoNotOptimize(J_tau.data());
    benchmark::DoNotOptimize(J_wrench.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_FiniteDifferenceDerivatives);

/// Weights y ∈ [−1, 1] per joint, z ∈ [−1, 1]⁶, after rnea_derivatives at the state.
struct Hrp2WithWeights : Hrp2AtRandomState {
  Hrp2WithWeights() : y(model.nq), out(3 * model.nq, model.nq) {
    std::mt19937 rng(2025);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int k = 0; k < model.nq; ++k) y[k] = u(rng);
    for (int k = 0; k < 6; ++k) z[k] = u(rng);
    dynamics::rnea_derivatives(model, data, friction, state.q, state.qd, state.qdd);
  }
  Eigen::VectorXd y;
  Vector6 z;
  Eigen::MatrixXd out;  // 3nq × nq
};

/// ∂²(yᵀu + zᵀW)/∂q∂(q, q̇, q̈) in closed form (rnea_vjp_q_jacobian), from the state's rnea_derivatives.
void BM_VjpQJacobianClosedForm(benchmark::State& bench) {
  Hrp2WithWeights h;
  dynamics::SecondOrderWorkspace ws(h.model);
  for (auto _ : bench) {
    dynamics::rnea_vjp_q_jacobian(h.model, h.data, h.y, h.z, ws, h.out);
    benchmark::DoNotOptimize(h.out.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_VjpQJacobianClosedForm)->Unit(benchmark::kMicrosecond);

/// ∂²(yᵀu + zᵀW)/∂q̇² (velocity_hessian, subtree sums), after the state's rnea_derivatives.
void BM_VelocityHessian(benchmark::State& bench) {
  Hrp2WithWeights h;
  Eigen::MatrixXd H(h.model.nq, h.model.nq);
  for (auto _ : bench) {
    dynamics::velocity_hessian(h.model, h.data, h.friction, h.state.qd, h.y, h.z, H);
    benchmark::DoNotOptimize(H.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_VelocityHessian)->Unit(benchmark::kMicrosecond);

/// The same Hessian by the former per-body loop over the pairs of each support chain
/// (tests/velocity_hessian_reference.hpp), for comparison.
void BM_VelocityHessianPerBodyChainLoop(benchmark::State& bench) {
  Hrp2WithWeights h;
  test::VelocityHessianReferenceWorkspace ws(h.model);
  Eigen::MatrixXd H(h.model.nq, h.model.nq);
  for (auto _ : bench) {
    test::velocity_hessian_reference(h.model, h.data, h.friction, h.state.qd, h.y, h.z, ws, H);
    benchmark::DoNotOptimize(H.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_VelocityHessianPerBodyChainLoop)->Unit(benchmark::kMicrosecond);

/// The same 3nq × nq block as lagrangian_hessian has got it so far: forward differences of rnea_vjp
/// along each q_d, the first from a full rnea_derivatives, the others from rnea_derivatives_update
/// (q_{d−1} back, q_d moved, without matrices); the base gradient from the state's data.
void BM_VjpQJacobianForwardDifferences(benchmark::State& bench) {
  Hrp2WithWeights h;
  const int n = h.model.nq;
  dynamics::Data walk(h.model);
  walk.keep_body_inertias = true;
  Eigen::VectorXd g0(3 * n), g1(3 * n), q = h.state.q;
  for (auto _ : bench) {
    dynamics::rnea_vjp(h.model, h.data, h.friction, h.state.qd, h.y, h.z, g0.data(), g0.data() + n, g0.data() + 2 * n);
    for (int d = 0; d < n; ++d) {
      const double step = 1.4901161193847656e-08 * std::max(1.0, std::abs(h.state.q[d]));
      q[d] = h.state.q[d] + step;
      if (d == 0) {
        dynamics::rnea_derivatives(h.model, walk, h.friction, q, h.state.qd, h.state.qdd);
      } else {
        q[d - 1] = h.state.q[d - 1];
        const int changed[2] = {d - 1, d};
        dynamics::rnea_derivatives_update(h.model, walk, h.friction, q, h.state.qd, h.state.qdd, changed, false);
      }
      dynamics::rnea_vjp(h.model, walk, h.friction, h.state.qd, h.y, h.z, g1.data(), g1.data() + n, g1.data() + 2 * n);
      h.out.col(d) = (g1 - g0) / step;
    }
    q[n - 1] = h.state.q[n - 1];
    benchmark::DoNotOptimize(h.out.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_VjpQJacobianForwardDifferences)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace motopt

BENCHMARK_MAIN();
