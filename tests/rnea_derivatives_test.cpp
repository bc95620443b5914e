// Analytic RNEA derivatives against central finite differences, on every robot and root.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "dynamics/rnea.hpp"
#include "test_util.hpp"
#include "velocity_hessian_reference.hpp"

namespace motopt {
namespace {

using dynamics::Data;
using dynamics::JointFriction;
using Matrix6X = Eigen::Matrix<double, 6, Eigen::Dynamic>;

// Central differences with h = 1e-6 are accurate to ~h²·|f'''| + eps/h ≈ 1e-10 relative here.
constexpr double kStep = 1e-6;
constexpr double kFdRelTol = 1e-6;

struct Case {
  std::string urdf;
  std::string root;  // empty = URDF root
};

class RneaDerivatives : public ::testing::TestWithParam<Case> {};

Model load_param_model(const Case& c) {
  return load_model(test::robot_path(c.urdf), c.root.empty() ? std::nullopt : std::optional<std::string>(c.root));
}

/// Finite-difference Jacobians of (τ, base wrench) w.r.t. one of q, qd, qdd (which = 0, 1, 2).
void fd_jacobian(const Model& model, const JointFriction& fr, const test::RandomState& st, int which,
                 Eigen::MatrixXd& J_tau, Matrix6X& J_wrench) {
  Data d(model);
  J_tau.resize(model.nq, model.nq);
  J_wrench.resize(6, model.nq);
  for (int j = 0; j < model.nq; ++j) {
    test::RandomState p = st, m = st;
    Eigen::VectorXd* vp = which == 0 ? &p.q : which == 1 ? &p.qd : &p.qdd;
    Eigen::VectorXd* vm = which == 0 ? &m.q : which == 1 ? &m.qd : &m.qdd;
    (*vp)[j] += kStep;
    (*vm)[j] -= kStep;
    dynamics::rnea(model, d, fr, p.q, p.qd, p.qdd);
    const Eigen::VectorXd tp = d.tau;
    const Vector6 wp = d.base_wrench;
    dynamics::rnea(model, d, fr, m.q, m.qd, m.qdd);
    J_tau.col(j) = (tp - d.tau) / (2 * kStep);
    J_wrench.col(j) = (wp - d.base_wrench) / (2 * kStep);
  }
}

TEST_P(RneaDerivatives, MatchCentralFiniteDifferencesAndSkippedBlocksAreZero) {
  const Model model = load_param_model(GetParam());
  const JointFriction fr = test::friction_on_every_joint(model);
  Data d(model);
  std::mt19937 rng(7);
  for (int s = 0; s < 10; ++s) {
    const auto st = test::random_state(model, rng);
    dynamics::rnea_derivatives(model, d, fr, st.q, st.qd, st.qdd);
    const Eigen::MatrixXd* analytic[3] = {&d.dtau_dq, &d.dtau_dqd, &d.dtau_dqdd};
    const Matrix6X* analytic_w[3] = {&d.dwrench_dq, &d.dwrench_dqd, &d.dwrench_dqdd};
    const char* names[3] = {"q", "qd", "qdd"};
    for (int which = 0; which < 3; ++which) {
      Eigen::MatrixXd J;
      Matrix6X Jw;
      fd_jacobian(model, fr, st, which, J, Jw);
      const double scale = std::max(1.0, J.cwiseAbs().maxCoeff());
      for (int i = 0; i < model.nq; ++i)
        for (int j = 0; j < model.nq; ++j) {
          ASSERT_NEAR((*analytic[which])(i, j), J(i, j), kFdRelTol * scale)
              << "dtau_d" << names[which] << "(" << model.joint_names[i] << ", " << model.joint_names[j] << ")";
          if (!model.related(i, j)) {
            EXPECT_EQ((*analytic[which])(i, j), 0.0);
            EXPECT_LT(std::abs(J(i, j)), 1e-8 * scale) << "skipped block is not zero: " << model.joint_names[i]
                                                       << ", " << model.joint_names[j];
          }
        }
      const double wscale = std::max(1.0, Jw.cwiseAbs().maxCoeff());
      for (int r = 0; r < 6; ++r)
        for (int j = 0; j < model.nq; ++j)
          ASSERT_NEAR((*analytic_w[which])(r, j), Jw(r, j), kFdRelTol * wscale)
              << "dwrench_d" << names[which] << "(" << r << ", " << model.joint_names[j] << ")";
    }
    // ∂τ/∂q̈ is the joint-space mass matrix: symmetric positive definite.
    EXPECT_LT((d.dtau_dqdd - d.dtau_dqdd.transpose()).cwiseAbs().maxCoeff(), 1e-12 * d.dtau_dqdd.norm());
    EXPECT_EQ(Eigen::LLT<Eigen::MatrixXd>(d.dtau_dqdd).info(), Eigen::Success);
  }
}

// ∂²(yᵀu + zᵀW)/∂q̇² in closed form against central differences of the analytic gradient
// ∂(yᵀu + zᵀW)/∂q̇ = (∂u/∂q̇)ᵀ y + (∂W/∂q̇)ᵀ z, for random weights y, z.
TEST_P(RneaDerivatives, VelocityHessianMatchesDifferencesOfTheVelocityGradient) {
  const Model model = load_param_model(GetParam());
  const JointFriction fr = test::friction_on_every_joint(model);
  Data d(model);
  std::mt19937 rng(8);
  for (int s = 0; s < 5; ++s) {
    const auto st = test::random_state(model, rng);
    const auto [y, z] = test::random_weights(model, rng);
    auto gradient = [&](const Eigen::VectorXd& qd) {
      dynamics::rnea_derivatives(model, d, fr, st.q, qd, st.qdd);
      return Eigen::VectorXd(d.dtau_dqd.transpose() * y + d.dwrench_dqd.transpose() * z);
    };
    Eigen::MatrixXd ref(model.nq, model.nq);
    for (int k = 0; k < model.nq; ++k) {
      Eigen::VectorXd p = st.qd, m = st.qd;
      p[k] += kStep, m[k] -= kStep;
      ref.col(k) = (gradient(p) - gradient(m)) / (2 * kStep);
    }
    dynamics::rnea(model, d, fr, st.q, st.qd, st.qdd);
    Eigen::MatrixXd H(model.nq, model.nq);
    dynamics::velocity_hessian(model, d, fr, st.qd, y, z, H);
    const double scale = std::max(1.0, ref.cwiseAbs().maxCoeff());
    for (int i = 0; i < model.nq; ++i)
      for (int j = 0; j < model.nq; ++j)
        ASSERT_NEAR(H(i, j), ref(i, j), kFdRelTol * scale)
            << "(" << model.joint_names[i] << ", " << model.joint_names[j] << ") state " << s;
  }
}

// FrictionCurvature::kConvex: the exact q̇–q̇ block less the negative part of y_j u_f,j''(q̇_j) on
// the diagonal, u_f'' from second differences of the friction torque u_f(v) = (2 ud/π) atan(cr v) + uv v.
TEST_P(RneaDerivatives, ConvexFrictionCurvatureDropsOnlyTheFrictionsNegativeCurvature) {
  const Model model = load_param_model(GetParam());
  const JointFriction fr = test::friction_on_every_joint(model);
  Data d(model);
  std::mt19937 rng(9);
  int dropped = 0;
  for (int s = 0; s < 5; ++s) {
    const auto st = test::random_state(model, rng);
    const auto [y, z] = test::random_weights(model, rng);
    dynamics::rnea(model, d, fr, st.q, st.qd, st.qdd);
    Eigen::MatrixXd exact(model.nq, model.nq), convex(model.nq, model.nq);
    dynamics::velocity_hessian(model, d, fr, st.qd, y, z, exact);
    dynamics::velocity_hessian(model, d, fr, st.qd, y, z, convex, dynamics::FrictionCurvature::kConvex);
    for (int k = 0; k < model.nq; ++k) {
      auto u_f = [&](double v) { return (2.0 * fr.ud[k] / std::numbers::pi) * std::atan(fr.cr * v) + fr.uv[k] * v; };
      const double h = 1e-4 / fr.cr, v = st.qd[k];
      const double curvature = y[k] * (u_f(v + h) - 2.0 * u_f(v) + u_f(v - h)) / (h * h);
      const double scale = std::max(1.0, std::abs(curvature));
      EXPECT_NEAR(convex(k, k) - exact(k, k), std::max(0.0, -curvature), 1e-4 * scale) << model.joint_names[k];
      if (curvature < -1e-3) ++dropped;
      for (int j = 0; j < model.nq; ++j)
        if (j != k) {
          ASSERT_EQ(convex(k, j), exact(k, j)) << "(" << model.joint_names[k] << ", " << model.joint_names[j] << ")";
        }
    }
  }
  EXPECT_GT(dropped, 0) << "no state on the concave side of the friction: the test checks nothing";
}

/// velocity_hessian (subtree sums) against the former per-body loop over chain pairs, to rounding.
void expect_velocity_hessian_matches_reference(const Model& model, const JointFriction& fr, unsigned seed,
                                               const std::string& where) {
  Data d(model);
  test::VelocityHessianReferenceWorkspace ws(model);
  std::mt19937 rng(seed);
  for (int s = 0; s < 5; ++s) {
    const auto st = test::random_state(model, rng);
    const auto [y, z] = test::random_weights(model, rng);
    dynamics::rnea(model, d, fr, st.q, st.qd, st.qdd);
    Eigen::MatrixXd ref(model.nq, model.nq), H = Eigen::MatrixXd::Constant(model.nq, model.nq, 7.0);
    test::velocity_hessian_reference(model, d, fr, st.qd, y, z, ws, ref);
    dynamics::velocity_hessian(model, d, fr, st.qd, y, z, H);  // must overwrite every entry
    const double scale = ref.cwiseAbs().maxCoeff();
    ASSERT_GT(scale, 0.0);
    EXPECT_LE((H - ref).cwiseAbs().maxCoeff(), 1e-12 * scale) << where << " state " << s;
    EXPECT_EQ((H - H.transpose()).cwiseAbs().maxCoeff(), 0.0) << where;
  }
}

TEST_P(RneaDerivatives, VelocityHessianMatchesThePerBodyChainLoop) {
  const Model model = load_param_model(GetParam());
  expect_velocity_hessian_matches_reference(model, test::friction_on_every_joint(model), 9, GetParam().urdf);
}

TEST(RneaDerivativesRandomTrees, VelocityHessianMatchesThePerBodyChainLoop) {
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const Model model = test::random_tree(seed, 1 + static_cast<int>(seed * 7 % 40));
    expect_velocity_hessian_matches_reference(model, test::friction_on_every_joint(model), seed,
                                              "random_tree " + std::to_string(seed));
  }
}

/// Every output of rnea_derivatives, compared bit for bit.
void expect_bitwise_equal(const Model& model, const Data& a, const Data& b, const std::string& where) {
  auto same = [&](const auto& x, const auto& y, const char* what) {
    ASSERT_TRUE((x.array() == y.array()).all()) << what << " differs " << where;
  };
  same(a.tau, b.tau, "tau");
  same(a.tau_rigid, b.tau_rigid, "tau_rigid");
  same(a.base_wrench, b.base_wrench, "base_wrench");
  same(a.dtau_dq, b.dtau_dq, "dtau_dq");
  same(a.dtau_dqd, b.dtau_dqd, "dtau_dqd");
  same(a.dtau_dqdd, b.dtau_dqdd, "dtau_dqdd");
  same(a.dwrench_dq, b.dwrench_dq, "dwrench_dq");
  same(a.dwrench_dqd, b.dwrench_dqd, "dwrench_dqd");
  same(a.dwrench_dqdd, b.dwrench_dqdd, "dwrench_dqdd");
  for (int k = 0; k < model.nq; ++k) {  // what kinematic rows (link Jacobians, CoM) read
    same(a.X_W_body[k].R, b.X_W_body[k].R, "X_W_body.R");
    same(a.X_W_body[k].p, b.X_W_body[k].p, "X_W_body.p");
    same(a.S[k], b.S[k], "S");
  }
}

TEST_P(RneaDerivatives, UpdateAfterChangedJointsIsBitwiseAFullEvaluation) {
  // The Hessian's differences along q walk q_d → q_d + h joint after joint with
  // rnea_derivatives_update; it must give exactly what a full call gives at every step.
  const Model model = load_param_model(GetParam());
  const JointFriction fr = test::friction_on_every_joint(model);
  Data full(model), walk(model);
  walk.keep_body_inertias = true;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> step(-0.3, 0.3);
  for (int s = 0; s < 3; ++s) {
    const auto st = test::random_state(model, rng);
    Eigen::VectorXd q = st.q;
    dynamics::rnea_derivatives(model, walk, fr, q, st.qd, st.qdd);
    for (int d = 0; d < model.nq; ++d) {  // the Hessian's pattern: q_{d−1} back, q_d moved
      if (d > 0) q[d - 1] = st.q[d - 1];
      q[d] = st.q[d] + step(rng);
      const int changed[2] = {d - 1, d};
      dynamics::rnea_derivatives_update(model, walk, fr, q, st.qd, st.qdd,
                                        std::span<const int>(changed).subspan(d == 0 ? 1 : 0));
      dynamics::rnea_derivatives(model, full, fr, q, st.qd, st.qdd);
      expect_bitwise_equal(model, walk, full, "after joint " + model.joint_names[d] + ", state " + std::to_string(s));
    }
    // Several joints at once, on separate branches, and the root-side joint last.
    std::vector<int> changed;
    for (int k = model.nq - 1; k >= 0; k -= 3) changed.push_back(k);
    for (int k : changed) q[k] += step(rng);
    dynamics::rnea_derivatives_update(model, walk, fr, q, st.qd, st.qdd, changed);
    dynamics::rnea_derivatives(model, full, fr, q, st.qd, st.qdd);
    expect_bitwise_equal(model, walk, full, "after several joints, state " + std::to_string(s));
  }
}

TEST_P(RneaDerivatives, KinematicsUpdateAfterChangedJointsIsBitwiseAFullPass) {
  // The Hessian's differences of the kinematic rows walk q with forward_kinematics_update; poses,
  // axes and body velocities must be exactly those of a full forward_kinematics, and those of rnea.
  const Model model = load_param_model(GetParam());
  const JointFriction fr = test::friction_on_every_joint(model);
  Data full(model), walk(model), dyn(model);
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> step(-0.3, 0.3);
  const auto st = test::random_state(model, rng);
  Eigen::VectorXd q = st.q;
  dynamics::forward_kinematics(model, walk, q, st.qd);
  for (int d = 0; d < model.nq; d += 2) {  // q_{d−2} back, q_d moved
    if (d > 1) q[d - 2] = st.q[d - 2];
    q[d] = st.q[d] + step(rng);
    const int changed[2] = {d - 2, d};
    dynamics::forward_kinematics_update(model, walk, q, st.qd, std::span<const int>(changed).subspan(d < 2 ? 1 : 0));
    dynamics::forward_kinematics(model, full, q, st.qd);
    dynamics::rnea(model, dyn, fr, q, st.qd, st.qdd);
    for (int k = 0; k < model.nq; ++k)
      for (const Data* other : {&full, &dyn}) {
        ASSERT_TRUE((walk.X_W_body[k].R.array() == other->X_W_body[k].R.array()).all()) << "body " << k << ", joint " << d;
        ASSERT_TRUE((walk.X_W_body[k].p.array() == other->X_W_body[k].p.array()).all()) << "body " << k << ", joint " << d;
        ASSERT_TRUE((walk.S[k].array() == other->S[k].array()).all()) << "body " << k << ", joint " << d;
        ASSERT_TRUE((walk.v[k].array() == other->v[k].array()).all()) << "body " << k << ", joint " << d;
      }
  }
}

TEST_P(RneaDerivatives, VjpIsTheTransposedMatricesTimesTheWeights) {
  // rnea_vjp against dtau_*ᵀ y + dwrench_*ᵀ z from the matrices, after a full call and after an
  // update without the matrices (which must give rnea_vjp bitwise what a full call gives).
  const Model model = load_param_model(GetParam());
  const JointFriction fr = test::friction_on_every_joint(model);
  const int n = model.nq;
  Data full(model), walk(model);
  walk.keep_body_inertias = true;
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  for (int s = 0; s < 5; ++s) {
    const auto st = test::random_state(model, rng);
    Eigen::VectorXd y(n);
    for (int j = 0; j < n; ++j) y[j] = uni(rng);
    Vector6 z;
    for (int k = 0; k < 6; ++k) z[k] = 100.0 * uni(rng);
    dynamics::rnea_derivatives(model, full, fr, st.q, st.qd, st.qdd);
    Eigen::VectorXd g(3 * n);
    dynamics::rnea_vjp(model, full, fr, st.qd, y, z, g.data(), g.data() + n, g.data() + 2 * n);
    const Eigen::MatrixXd* M[3] = {&full.dtau_dq, &full.dtau_dqd, &full.dtau_dqdd};
    const Matrix6X* W[3] = {&full.dwrench_dq, &full.dwrench_dqd, &full.dwrench_dqdd};
    for (int b = 0; b < 3; ++b) {
      const Eigen::VectorXd ref = M[b]->transpose() * y + W[b]->transpose() * z;
      const double scale = 1.0 + ref.cwiseAbs().maxCoeff();
      for (int j = 0; j < n; ++j)
        ASSERT_NEAR(g[b * n + j], ref[j], 1e-12 * scale) << "block " << b << " joint " << model.joint_names[j];
    }
    // The Hessian's walk without matrices: same vjp bits as a full call at each step.
    Eigen::VectorXd q = st.q, gw(3 * n), gf(3 * n);
    dynamics::rnea_derivatives(model, walk, fr, q, st.qd, st.qdd);
    for (int d = 1; d < n; ++d) {
      q[d - 1] = st.q[d - 1];
      q[d] = st.q[d] + 0.1;
      const int changed[2] = {d - 1, d};
      dynamics::rnea_derivatives_update(model, walk, fr, q, st.qd, st.qdd, changed, false);
      EXPECT_FALSE(walk.matrices_current);
      dynamics::rnea_derivatives(model, full, fr, q, st.qd, st.qdd);
      dynamics::rnea_vjp(model, walk, fr, st.qd, y, z, gw.data(), gw.data() + n, gw.data() + 2 * n);
      dynamics::rnea_vjp(model, full, fr, st.qd, y, z, gf.data(), gf.data() + n, gf.data() + 2 * n);
      ASSERT_TRUE((gw.array() == gf.array()).all()) << "after joint " << model.joint_names[d];
      ASSERT_TRUE((walk.tau.array() == full.tau.array()).all());
    }
  }
}

TEST(RneaDerivativesUpdate, RefusesDataWithoutBodyInertias) {
  const Model model = load_model(test::robot_path("tree.urdf"), std::nullopt);
  const JointFriction fr = JointFriction::from_model(model, 10.0);
  Data d(model);
  const Eigen::VectorXd z = Eigen::VectorXd::Zero(model.nq);
  dynamics::rnea_derivatives(model, d, fr, z, z, z);
  const int changed[1] = {0};
  EXPECT_THROW(dynamics::rnea_derivatives_update(model, d, fr, z, z, z, changed), std::logic_error);
}

INSTANTIATE_TEST_SUITE_P(Robots, RneaDerivatives,
                         ::testing::Values(Case{"../tests/data/chain3.urdf", ""}, Case{"../tests/data/chain3.urdf", "l3"},
                                           Case{"tree.urdf", ""}, Case{"hrp2.urdf", "RLEG_LINK5"},
                                           Case{"hrp2.urdf", ""}),
                         [](const auto& info) {
                           std::string n = info.param.urdf + "_" + (info.param.root.empty() ? "urdfroot" : info.param.root);
                           for (char& c : n)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return n;
                         });

}  // namespace
}  // namespace motopt
