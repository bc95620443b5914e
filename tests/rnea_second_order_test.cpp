// rnea_vjp_q_jacobian (∂/∂q of rnea_vjp's gradient of yᵀu + zᵀW) against central differences of
// rnea_vjp along each q_e, on HRP-2, the test robots and random branching trees.
#include <gtest/gtest.h>

#include <optional>
#include <random>
#include <sstream>
#include <string>

#include "dynamics/rnea.hpp"
#include "dynamics/rnea_second_order.hpp"
#include "test_util.hpp"

namespace motopt {
namespace {

using dynamics::Data;
using dynamics::JointFriction;
using dynamics::SecondOrderWorkspace;

// Central differences of the analytic gradient: error ~h²·|∇⁴ℓ| + ε|∇ℓ|/h ≈ 1e-10 relative.
constexpr double kStep = 1e-6;
constexpr double kFdRelTol = 1e-6;

struct SecondOrderCase {
  std::string urdf;   // file in robots/; empty = a random tree
  std::string root;   // empty = URDF root
  unsigned seed = 0;  // random tree only
  int nq = 0;         // random tree only
};

void PrintTo(const SecondOrderCase& c, std::ostream* os) {
  if (c.urdf.empty()) *os << "random tree, " << c.nq << " joints, seed " << c.seed;
  else *os << c.urdf << " rooted at " << (c.root.empty() ? "its URDF root" : c.root);
}

Model load_case(const SecondOrderCase& c) {
  if (c.urdf.empty()) return test::random_tree(c.seed, c.nq);
  return load_model(test::robot_path(c.urdf), c.root.empty() ? std::nullopt : std::optional<std::string>(c.root));
}

/// rnea_vjp's three outputs stacked (3nq) at the state (q, qd, qdd).
Eigen::VectorXd vjp_at(const Model& model, Data& d, const JointFriction& fr, const Eigen::VectorXd& q,
                       const test::RandomState& st, const Eigen::VectorXd& y, const Vector6& z) {
  const int n = model.nq;
  dynamics::rnea_derivatives(model, d, fr, q, st.qd, st.qdd);
  Eigen::VectorXd g(3 * n);
  dynamics::rnea_vjp(model, d, fr, st.qd, y, z, g.data(), g.data() + n, g.data() + 2 * n);
  return g;
}

/// Central differences of rnea_vjp along each q_e: column e, 3nq rows.
Eigen::MatrixXd fd_q_jacobian(const Model& model, const JointFriction& fr, const test::RandomState& st,
                              const Eigen::VectorXd& y, const Vector6& z) {
  Data d(model);
  const int n = model.nq;
  Eigen::MatrixXd ref(3 * n, n);
  for (int e = 0; e < n; ++e) {
    Eigen::VectorXd qp = st.q, qm = st.q;
    qp[e] += kStep, qm[e] -= kStep;
    ref.col(e) = (vjp_at(model, d, fr, qp, st, y, z) - vjp_at(model, d, fr, qm, st, y, z)) / (2 * kStep);
  }
  return ref;
}

struct Weights {
  Eigen::VectorXd y;
  Vector6 z;
};

/// y ∈ [−1, 1] per joint and z ∈ [−1, 1]⁶, either of them zeroed on request.
Weights random_weights(int n, std::mt19937& rng, bool with_y, bool with_z) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Weights w{Eigen::VectorXd::Zero(n), Vector6::Zero()};
  if (with_y)
    for (int k = 0; k < n; ++k) w.y[k] = u(rng);
  if (with_z)
    for (int k = 0; k < 6; ++k) w.z[k] = u(rng);
  return w;
}

class RneaSecondOrder : public ::testing::TestWithParam<SecondOrderCase> {
 protected:
  /// The closed form against the differences at a few random states, for the weights chosen;
  /// each row block within kFdRelTol of its own largest entry, and not trivially zero.
  void check_against_differences(bool with_y, bool with_z, unsigned seed) {
    const Model model = load_case(GetParam());
    const JointFriction fr = test::friction_on_every_joint(model);
    const int n = model.nq;
    Data d(model);
    SecondOrderWorkspace ws(model);
    std::mt19937 rng(seed);
    const char* blocks[3] = {"d(out_q)/dq", "d(out_qd)/dq", "d(out_qdd)/dq"};
    for (int s = 0; s < 4; ++s) {
      const auto st = test::random_state(model, rng);
      const Weights w = random_weights(n, rng, with_y, with_z);
      const Eigen::MatrixXd ref = fd_q_jacobian(model, fr, st, w.y, w.z);
      dynamics::rnea_derivatives(model, d, fr, st.q, st.qd, st.qdd);
      Eigen::MatrixXd H = Eigen::MatrixXd::Constant(3 * n, n, std::numeric_limits<double>::quiet_NaN());
      dynamics::rnea_vjp_q_jacobian(model, d, w.y, w.z, ws, H);
      for (int b = 0; b < 3; ++b) {
        const auto Rb = ref.middleRows(b * n, n);
        const auto Hb = H.middleRows(b * n, n);
        const double scale = std::max(1.0, Rb.cwiseAbs().maxCoeff());
        ASSERT_GT(Rb.cwiseAbs().maxCoeff(), 1e-3) << blocks[b] << " is zero: the check would be vacuous";
        for (int r = 0; r < n; ++r)
          for (int e = 0; e < n; ++e)
            ASSERT_NEAR(Hb(r, e), Rb(r, e), kFdRelTol * scale)
                << blocks[b] << " (" << model.joint_names[r] << ", along " << model.joint_names[e] << "), state "
                << s << ", |ref| " << scale;
        EXPECT_LT((Hb - Rb).norm(), kFdRelTol * Rb.norm()) << blocks[b] << ", state " << s;
      }
    }
  }
};

TEST_P(RneaSecondOrder, MatchesDifferencesOfTheVjpWithBothWeights) { check_against_differences(true, true, 21); }

// Each weight alone: a term of the y part (or of the z part) dropped or wrong cannot hide behind
// the other's.
TEST_P(RneaSecondOrder, MatchesDifferencesOfTheVjpWithJointWeightsOnly) { check_against_differences(true, false, 22); }

TEST_P(RneaSecondOrder, MatchesDifferencesOfTheVjpWithBaseWrenchWeightsOnly) {
  check_against_differences(false, true, 23);
}

TEST_P(RneaSecondOrder, QqBlockIsSymmetricAndUnrelatedPairsAreZero) {
  const Model model = load_case(GetParam());
  const JointFriction fr = test::friction_on_every_joint(model);
  const int n = model.nq;
  Data d(model);
  SecondOrderWorkspace ws(model);
  std::mt19937 rng(24);
  for (int s = 0; s < 3; ++s) {
    const auto st = test::random_state(model, rng);
    const Weights w = random_weights(n, rng, true, true);
    dynamics::rnea_derivatives(model, d, fr, st.q, st.qd, st.qdd);
    Eigen::MatrixXd H(3 * n, n);
    dynamics::rnea_vjp_q_jacobian(model, d, w.y, w.z, ws, H);
    const auto Hqq = H.topRows(n);
    EXPECT_LE((Hqq - Hqq.transpose()).cwiseAbs().maxCoeff(), 1e-12 * Hqq.cwiseAbs().maxCoeff());
    for (int b = 0; b < 3; ++b)
      for (int r = 0; r < n; ++r)
        for (int e = 0; e < n; ++e) {
          if (!model.related(r, e)) {
            EXPECT_EQ(H(b * n + r, e), 0.0) << "block " << b << " (" << r << ", " << e << ")";
          }
        }
  }
}

TEST_P(RneaSecondOrder, AfterAnUpdateWithoutMatricesIsBitwiseAfterAFullCall) {
  // What lagrangian_hessian may call it after: rnea_derivatives_update with matrices = false.
  const Model model = load_case(GetParam());
  const JointFriction fr = test::friction_on_every_joint(model);
  const int n = model.nq;
  Data full(model), walk(model);
  walk.keep_body_inertias = true;
  SecondOrderWorkspace ws(model);
  std::mt19937 rng(25);
  const auto st = test::random_state(model, rng);
  const Weights w = random_weights(n, rng, true, true);
  Eigen::VectorXd q = st.q;
  Eigen::MatrixXd Hw(3 * n, n), Hf(3 * n, n);
  dynamics::rnea_derivatives(model, walk, fr, q, st.qd, st.qdd);
  for (int e = 1; e < n; ++e) {
    q[e - 1] = st.q[e - 1];
    q[e] = st.q[e] + 0.1;
    const int changed[2] = {e - 1, e};
    dynamics::rnea_derivatives_update(model, walk, fr, q, st.qd, st.qdd, changed, false);
    dynamics::rnea_derivatives(model, full, fr, q, st.qd, st.qdd);
    dynamics::rnea_vjp_q_jacobian(model, walk, w.y, w.z, ws, Hw);
    dynamics::rnea_vjp_q_jacobian(model, full, w.y, w.z, ws, Hf);
    ASSERT_TRUE((Hw.array() == Hf.array()).all()) << "after joint " << model.joint_names[e];
  }
}

INSTANTIATE_TEST_SUITE_P(Robots, RneaSecondOrder,
                         ::testing::Values(SecondOrderCase{"hrp2.urdf", ""}, SecondOrderCase{"hrp2.urdf", "RLEG_LINK5"},
                                           SecondOrderCase{"tree.urdf", ""},
                                           SecondOrderCase{"../tests/data/chain3.urdf", "l3"},
                                           SecondOrderCase{"", "", 1, 7}, SecondOrderCase{"", "", 2, 12},
                                           SecondOrderCase{"", "", 3, 20}),
                         [](const auto& info) {
                           const SecondOrderCase& c = info.param;
                           std::string name = c.urdf.empty()
                                                  ? "random_tree_" + std::to_string(c.nq) + "_seed" + std::to_string(c.seed)
                                                  : c.urdf + "_" + (c.root.empty() ? "urdfroot" : c.root);
                           for (char& ch : name)
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           return name;
                         });

}  // namespace
}  // namespace motopt
