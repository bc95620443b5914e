// RNEA against Orocos KDL, closed-form 2-link dynamics, base-wrench physics, re-rooting.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <kdl/treeidsolver_recursive_newton_euler.hpp>
#include <kdl_parser/kdl_parser.hpp>

#include "dynamics/rnea.hpp"
#include "test_util.hpp"

namespace motopt {
namespace {

using dynamics::Data;
using dynamics::JointFriction;

// Two independent double-precision implementations over ~30 bodies agree to ~1e-13 relative;
// 1e-9 is the bound.
constexpr double kKdlRelTol = 1e-9;

/// Torques of KDL's tree RNEA for a URDF rooted as written, in our model's joint order.
class KdlOracle {
 public:
  KdlOracle(const std::string& urdf, const Model& model) : model_(model) {
    if (!kdl_parser::treeFromFile(urdf, tree_)) throw std::runtime_error("kdl_parser failed on " + urdf);
    for (const auto& [name, el] : tree_.getSegments()) {
      const KDL::Joint& j = GetTreeElementSegment(el).getJoint();
      if (j.getType() != KDL::Joint::None) index_[j.getName()] = GetTreeElementQNr(el);
    }
    solver_ = std::make_unique<KDL::TreeIdSolver_RNE>(tree_, KDL::Vector(0, 0, -dynamics::kGravity));
  }
  Eigen::VectorXd torques(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, const Eigen::VectorXd& qdd) {
    const unsigned n = tree_.getNrOfJoints();
    KDL::JntArray kq(n), kqd(n), kqdd(n), ktau(n);
    for (int k = 0; k < model_.nq; ++k) {
      const int i = index_.at(model_.joint_names[k]);
      kq(i) = q[k], kqd(i) = qd[k], kqdd(i) = qdd[k];
    }
    if (solver_->CartToJnt(kq, kqd, kqdd, KDL::WrenchMap(), ktau) < 0) throw std::runtime_error("KDL RNE failed");
    Eigen::VectorXd tau(model_.nq);
    for (int k = 0; k < model_.nq; ++k) tau[k] = ktau(index_.at(model_.joint_names[k]));
    return tau;
  }

 private:
  const Model& model_;
  KDL::Tree tree_;
  std::map<std::string, int> index_;
  std::unique_ptr<KDL::TreeIdSolver_RNE> solver_;
};

void expect_matches_kdl(const std::string& urdf_for_kdl, const Model& model, int states) {
  KdlOracle kdl(urdf_for_kdl, model);
  Data data(model);
  const JointFriction no_friction = JointFriction::from_model(model, 0.0, 0.0, 0.0);
  std::mt19937 rng(42);
  for (int s = 0; s < states; ++s) {
    const auto st = test::random_state(model, rng);
    dynamics::rnea(model, data, no_friction, st.q, st.qd, st.qdd);
    const Eigen::VectorXd ref = kdl.torques(st.q, st.qd, st.qdd);
    const double scale = std::max(1.0, ref.cwiseAbs().maxCoeff());
    for (int k = 0; k < model.nq; ++k)
      ASSERT_NEAR(data.tau_rigid[k], ref[k], kKdlRelTol * scale) << model.joint_names[k] << " state " << s;
  }
}

TEST(Rnea, MatchesKdlOnRandomStatesChain) {
  const std::string urdf = std::string(MOTOPT_SOURCE_DIR) + "/tests/data/chain3.urdf";
  expect_matches_kdl(urdf, load_model(urdf), 100);
}

TEST(Rnea, ReRootedChainMatchesKdlOnHandReversedChain) {
  const std::string urdf = std::string(MOTOPT_SOURCE_DIR) + "/tests/data/chain3.urdf";
  const std::string reversed = std::string(MOTOPT_SOURCE_DIR) + "/tests/data/chain3_reversed.urdf";
  const Model rerooted = load_model(urdf, std::string("l3"));
  ASSERT_EQ(rerooted.nq, 3);
  EXPECT_EQ(rerooted.joint_names[0], "j3");
  EXPECT_TRUE(rerooted.reversed[0]);
  expect_matches_kdl(reversed, rerooted, 100);
}


TEST(Rnea, MatchesKdlOnRandomStatesHrp2) {
  const std::string urdf = test::robot_path("hrp2.urdf");
  expect_matches_kdl(urdf, load_model(urdf), 100);
}

TEST(Rnea, MatchesKdlOnRandomStatesTree) {
  const std::string urdf = test::robot_path("tree.urdf");
  expect_matches_kdl(urdf, load_model(urdf), 100);
}

// ---------------------------------------------------------------------------------------------
// Closed forms of the test robots (robots/README.md).

// The closed forms and the RNEA evaluate the same physics in a different order: double rounding
// over a handful of terms of size ≤ ~60 N·m is ~1e-14; 1e-10 relative leaves margin.
constexpr double kClosedFormRelTol = 1e-10;

/// Planar 2-link arm, robots/README.md "planar2.urdf", with the URDF's numbers as written.
struct Planar2 {
  static constexpr double l1 = 1.0, lc1 = 0.5, lc2 = 0.4, m1 = 2.0, m2 = 1.5;
  static constexpr double I1 = 0.166667, I2 = 0.08;  // iyy about the COM, as in the URDF
  static constexpr double g = dynamics::kGravity;

  static Eigen::Matrix2d mass_matrix(const Eigen::Vector2d& q) {
    const double c2 = std::cos(q[1]);
    Eigen::Matrix2d M;
    M(0, 0) = I1 + I2 + m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2 * l1 * lc2 * c2);
    M(0, 1) = M(1, 0) = I2 + m2 * (lc2 * lc2 + l1 * lc2 * c2);
    M(1, 1) = I2 + m2 * lc2 * lc2;
    return M;
  }
  static Eigen::Vector2d torques(const Eigen::Vector2d& q, const Eigen::Vector2d& qd, const Eigen::Vector2d& qdd) {
    const double h = m2 * l1 * lc2 * std::sin(q[1]);
    const double g12 = m2 * lc2 * g * std::sin(q[0] + q[1]);
    Eigen::Vector2d u = mass_matrix(q) * qdd;
    u[0] += -h * (2 * qd[0] * qd[1] + qd[1] * qd[1]) + (m1 * lc1 + m2 * l1) * g * std::sin(q[0]) + g12;
    u[1] += h * qd[0] * qd[0] + g12;
    return u;
  }
};

TEST(Rnea, MatchesPlanarTwoLinkClosedForm) {
  const Model model = load_model(test::robot_path("planar2.urdf"));
  ASSERT_EQ(model.nq, 2);
  ASSERT_EQ(model.joint_names[0], "joint1");
  Data data(model);
  const JointFriction no_friction = JointFriction::from_model(model, 0.0, 0.0, 0.0);
  std::mt19937 rng(11);
  for (int s = 0; s < 100; ++s) {
    const auto st = test::random_state(model, rng);
    dynamics::rnea(model, data, no_friction, st.q, st.qd, st.qdd);
    const Eigen::Vector2d ref = Planar2::torques(st.q, st.qd, st.qdd);
    const double scale = std::max(1.0, ref.cwiseAbs().maxCoeff());
    for (int k = 0; k < 2; ++k)
      ASSERT_NEAR(data.tau_rigid[k], ref[k], kClosedFormRelTol * scale) << model.joint_names[k] << " state " << s;
  }
}

TEST(Rnea, DtauDqddEqualsPlanarTwoLinkMassMatrix) {
  const Model model = load_model(test::robot_path("planar2.urdf"));
  Data data(model);
  const JointFriction no_friction = JointFriction::from_model(model, 0.0, 0.0, 0.0);
  std::mt19937 rng(12);
  for (int s = 0; s < 50; ++s) {
    const auto st = test::random_state(model, rng);
    dynamics::rnea_derivatives(model, data, no_friction, st.q, st.qd, st.qdd);
    const Eigen::Matrix2d M = Planar2::mass_matrix(st.q);
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j)
        ASSERT_NEAR(data.dtau_dqdd(i, j), M(i, j), kClosedFormRelTol * M.cwiseAbs().maxCoeff())
            << "M(" << i << ", " << j << ") state " << s;
  }
}

TEST(Rnea, MatchesPendulumClosedForm) {
  const Model model = load_model(test::robot_path("pendulum.urdf"));
  ASSERT_EQ(model.nq, 1);
  constexpr double m = 1.0, l = 0.5, I = 1e-6;  // bob mass, COM distance, iyy about the COM
  Data data(model);
  const JointFriction no_friction = JointFriction::from_model(model, 0.0, 0.0, 0.0);
  std::mt19937 rng(13);
  for (int s = 0; s < 100; ++s) {
    const auto st = test::random_state(model, rng);
    dynamics::rnea(model, data, no_friction, st.q, st.qd, st.qdd);
    const double ref = (m * l * l + I) * st.qdd[0] + m * dynamics::kGravity * l * std::sin(st.q[0]);
    ASSERT_NEAR(data.tau_rigid[0], ref, kClosedFormRelTol * std::max(1.0, std::abs(ref))) << "state " << s;
    ASSERT_EQ(data.tau[0], data.tau_rigid[0]) << "no friction: u = um";
  }
}

TEST(Rnea, FrictionAddsRegularizedDryAndViscousTermsOfEq12) {
  const Model model = load_model(test::robot_path("pendulum.urdf"));
  constexpr double ud = 0.7, uv = 0.3, cr = 50.0;
  const JointFriction friction{Eigen::VectorXd::Constant(1, ud), Eigen::VectorXd::Constant(1, uv), cr};
  // The friction terms are O(1) N·m and computed from the same q̇ by the same formula: only the
  // subtraction tau − tau_rigid (tau_rigid ≤ ~30 N·m) rounds, ~1e-14.
  constexpr double kFrictionAbsTol = 1e-12;
  Data data(model);
  std::mt19937 rng(14);
  std::vector<double> speeds = {0.0, 1e-4, -1e-4, 0.02, -0.02, 1.0, -3.0, 9.5};  // around the atan knee, then saturated
  for (int s = 0; s < 20; ++s) speeds.push_back(test::random_state(model, rng).qd[0]);
  for (double qd : speeds) {
    const auto st = test::random_state(model, rng);
    const Eigen::VectorXd qd_vec = Eigen::VectorXd::Constant(1, qd);
    dynamics::rnea(model, data, friction, st.q, qd_vec, st.qdd);
    const double expected = (2.0 * ud / std::numbers::pi) * std::atan(cr * qd) + uv * qd;  // eq. (12)
    EXPECT_NEAR(data.tau[0] - data.tau_rigid[0], expected, kFrictionAbsTol) << "qd = " << qd;
  }
}

// ---------------------------------------------------------------------------------------------
// Shared helpers for the physics checks below.

struct RobotCase {
  std::string urdf;  // file in robots/
  std::string root;  // empty = URDF root
};

void PrintTo(const RobotCase& c, std::ostream* os) { *os << c.urdf << " rooted at " << (c.root.empty() ? "its URDF root" : c.root); }

std::string case_name(const RobotCase& c) {
  std::string n = c.urdf + "_" + (c.root.empty() ? "urdfroot" : c.root);
  for (char& ch : n)
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  return n;
}

Model load_case(const RobotCase& c) {
  return load_model(test::robot_path(c.urdf), c.root.empty() ? std::nullopt : std::optional<std::string>(c.root));
}

const Vector3 kGravityVector(0.0, 0.0, -dynamics::kGravity);
// Poses composed along ≤ ~12 joints in double precision: ~1e-15 m and rad.
constexpr double kPoseTol = 1e-12;

/// vee(Ω) for a 3×3 matrix whose skew-symmetric part is [ω]×.
Vector3 vee(const Matrix3& Omega) {
  const Matrix3 A = 0.5 * (Omega - Omega.transpose());
  return {A(2, 1), A(0, 2), A(1, 0)};
}

/// The point q(t) = q + qd t + ½ qdd t² of the motion through a state.
Eigen::VectorXd q_at(const test::RandomState& st, double t) { return st.q + st.qd * t + 0.5 * st.qdd * t * t; }

/// Half-sitting of robots/README.md: legs (0, 0, −26°, 50°, −24°, 0), chest and head 0, right arm
/// (15°, −10°, 0, −30°, 0, 0, 0.1 rad), left arm the same with +10° roll.
Eigen::VectorXd hrp2_half_sitting(const Model& model) {
  constexpr double deg = std::numbers::pi / 180.0;
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model.nq);
  for (const std::string leg : {"RLEG", "LLEG"}) {
    q[model.joint_index(leg + "_JOINT2")] = -26 * deg;
    q[model.joint_index(leg + "_JOINT3")] = 50 * deg;
    q[model.joint_index(leg + "_JOINT4")] = -24 * deg;
  }
  for (const std::string arm : {"RARM", "LARM"}) {
    q[model.joint_index(arm + "_JOINT0")] = 15 * deg;
    q[model.joint_index(arm + "_JOINT3")] = -30 * deg;
    q[model.joint_index(arm + "_JOINT6")] = 0.1;
  }
  q[model.joint_index("RARM_JOINT1")] = -10 * deg;
  q[model.joint_index("LARM_JOINT1")] = 10 * deg;
  return q;
}

// ---------------------------------------------------------------------------------------------
// Base wrench = rate of change of the whole robot's spatial momentum minus the gravity wrench
// (Newton–Euler for the whole system; only gravity and the environment act on it).

// Body velocities come from central differences of forward-kinematics poses with step kPoseStep,
// and the momentum rate from central differences of the momentum with step kMomentumStep: the
// combination is a second difference with step 2·1e-4: truncation ~(2h)²/12·|∂⁴pose/∂t⁴| and
// rounding ~eps·|p|/(4h²) per body; measured ≤ 5e-9 of the largest wrench component.
constexpr double kPoseStep = 1e-4;
constexpr double kMomentumStep = 1e-4;
constexpr double kMomentumRateRelTol = 1e-6;

/// Spatial momentum (angular about the world origin, linear) of all bodies at time t of the motion
/// through `st`, from forward kinematics only: every body's CoM velocity and angular velocity by
/// central differences of its pose.
Vector6 spatial_momentum(const Model& model, Data& data, const test::RandomState& st, double t) {
  std::vector<Pose> minus(model.nq), centre(model.nq), plus(model.nq);
  dynamics::forward_kinematics(model, data, q_at(st, t - kPoseStep));
  minus = data.X_W_body;
  dynamics::forward_kinematics(model, data, q_at(st, t + kPoseStep));
  plus = data.X_W_body;
  dynamics::forward_kinematics(model, data, q_at(st, t));
  centre = data.X_W_body;
  Vector6 h = Vector6::Zero();  // the root body is fixed: no momentum
  for (int k = 0; k < model.nq; ++k) {
    const Inertia& I = model.inertia[k];
    const Vector3 c = centre[k].act(I.com);
    const Vector3 cd = (plus[k].act(I.com) - minus[k].act(I.com)) / (2 * kPoseStep);
    const Matrix3 Rd = (plus[k].R - minus[k].R) / (2 * kPoseStep);
    const Vector3 w = vee(Rd * centre[k].R.transpose());
    const Matrix3 I_com_W = centre[k].R * I.I_com * centre[k].R.transpose();
    h.head<3>() += I_com_W * w + c.cross(I.mass * cd);
    h.tail<3>() += I.mass * cd;
  }
  return h;
}

/// Gravity wrench (moment about the world origin, force) on all bodies, root body included.
Vector6 gravity_wrench(const Model& model, Data& data, const Eigen::VectorXd& q) {
  dynamics::forward_kinematics(model, data, q);
  Vector6 w = Vector6::Zero();
  auto add = [&](double m, const Vector3& c_W) {
    w.head<3>() += c_W.cross(m * kGravityVector);
    w.tail<3>() += m * kGravityVector;
  };
  add(model.root_inertia.mass, model.root_inertia.com);
  for (int k = 0; k < model.nq; ++k) add(model.inertia[k].mass, data.X_W_body[k].act(model.inertia[k].com));
  return w;
}

class RneaBaseWrench : public ::testing::TestWithParam<RobotCase> {};

TEST_P(RneaBaseWrench, EqualsMomentumRateMinusGravityWrench) {
  const Model model = load_case(GetParam());
  const JointFriction friction = JointFriction::from_model(model, 20.0);  // friction is internal: no effect
  Data data(model), kin(model);
  std::mt19937 rng(21);
  for (int s = 0; s < 20; ++s) {
    const auto st = test::random_state(model, rng);
    dynamics::rnea(model, data, friction, st.q, st.qd, st.qdd);
    const Vector6 h_rate = (spatial_momentum(model, kin, st, kMomentumStep) - spatial_momentum(model, kin, st, -kMomentumStep)) /
                           (2 * kMomentumStep);
    const Vector6 expected = h_rate - gravity_wrench(model, kin, st.q);
    const double scale = std::max(1.0, expected.cwiseAbs().maxCoeff());
    for (int r = 0; r < 6; ++r)
      ASSERT_NEAR(data.base_wrench[r], expected[r], kMomentumRateRelTol * scale)
          << (r < 3 ? "moment" : "force") << "[" << r % 3 << "] state " << s;
  }
}

INSTANTIATE_TEST_SUITE_P(Robots, RneaBaseWrench,
                         ::testing::Values(RobotCase{"hrp2.urdf", "RLEG_LINK5"}, RobotCase{"hrp2.urdf", ""},
                                           RobotCase{"tree.urdf", ""}, RobotCase{"planar2.urdf", ""}),
                         [](const auto& info) { return case_name(info.param); });

// ---------------------------------------------------------------------------------------------
// HRP-2 standing still in half-sitting on one foot.

// Static case: the base force is the weight summed over 31 bodies, the CoP a ratio of sums;
// rounding ~1e-14 relative. 1e-9 leaves margin.
constexpr double kStaticRelTol = 1e-9;
// Height of the foot (ankle) frame above the sole, robots/README.md.
constexpr double kZSurf = 0.105;
// robots/README.md prints the half-sitting CoM to 0.1 mm.
constexpr double kReadmeRoundingTol = 1e-4;

class RneaStanding : public ::testing::TestWithParam<std::string> {};

TEST_P(RneaStanding, Hrp2HalfSittingBaseForceIsWeightAndCopIsComGroundProjection) {
  const Model model = load_model(test::robot_path("hrp2.urdf"), GetParam());
  EXPECT_NEAR(model.total_mass(), 58.0, kStaticRelTol * 58.0) << "robots/README.md: masses sum to 58.0 kg";
  const Eigen::VectorXd q = hrp2_half_sitting(model), zero = Eigen::VectorXd::Zero(model.nq);
  Data data(model);
  dynamics::rnea(model, data, JointFriction::from_model(model, 100.0), q, zero, zero);
  const Vector3 m = data.base_wrench.head<3>(), f = data.base_wrench.tail<3>();
  const double weight = model.total_mass() * dynamics::kGravity;
  EXPECT_NEAR(f.x(), 0.0, kStaticRelTol * weight);
  EXPECT_NEAR(f.y(), 0.0, kStaticRelTol * weight);
  EXPECT_NEAR(f.z(), weight, kStaticRelTol * weight);

  const double cop_x = -(m.y() + kZSurf * f.x()) / f.z();
  const double cop_y = (m.x() - kZSurf * f.y()) / f.z();
  dynamics::forward_kinematics(model, data, q);
  const Vector3 com = dynamics::center_of_mass(model, data);
  EXPECT_NEAR(cop_x, com.x(), kStaticRelTol);
  EXPECT_NEAR(cop_y, com.y(), kStaticRelTol);

  // Published geometry (robots/README.md): the waist is parallel to the flat foot
  // and 0.30 cos 26° + 0.30 cos 24° above the ankle (+ z_surf = 0.6487 m above the sole); the CoM is
  // 0.0099 m ahead of the ankle.
  constexpr double deg = std::numbers::pi / 180.0;
  const Pose X_W_waist = dynamics::link_pose(model, data, model.link_index("BODY"));
  EXPECT_LT((X_W_waist.R - Matrix3::Identity()).cwiseAbs().maxCoeff(), kPoseTol);
  EXPECT_NEAR(X_W_waist.p.z(), 0.30 * std::cos(26 * deg) + 0.30 * std::cos(24 * deg), kPoseTol);
  EXPECT_NEAR(com.x(), 0.0099, kReadmeRoundingTol);
}

INSTANTIATE_TEST_SUITE_P(Feet, RneaStanding, ::testing::Values("RLEG_LINK5", "LLEG_LINK5"));

// ---------------------------------------------------------------------------------------------
// Re-rooting HRP-2 at a foot.

// V(q) ~ 58 kg · 9.81 · 1 m ≈ 600 J; central differences with step 1e-6 round to ~600·eps/1e-6
// ≈ 1e-7 N·m, truncation ~h²·|V'''| ≈ 1e-10.
constexpr double kPotentialStep = 1e-6;
constexpr double kPotentialRelTol = 1e-6;

/// Potential energy Σ m_k g z_k of all bodies (root included), from forward kinematics.
double potential_energy(const Model& model, Data& data, const Eigen::VectorXd& q) {
  dynamics::forward_kinematics(model, data, q);
  double V = model.root_inertia.mass * dynamics::kGravity * model.root_inertia.com.z();
  for (int k = 0; k < model.nq; ++k)
    V += model.inertia[k].mass * dynamics::kGravity * data.X_W_body[k].act(model.inertia[k].com).z();
  return V;
}

TEST(RneaReRooting, FootRootedTorquesAtRestAreGradientOfPotentialEnergy) {
  for (const std::string root : {"RLEG_LINK5", "LLEG_LINK5"}) {
    const Model model = load_model(test::robot_path("hrp2.urdf"), root);
    Data data(model), kin(model);
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model.nq);
    const JointFriction friction = JointFriction::from_model(model, 100.0);  // zero at rest
    std::mt19937 rng(31);
    for (int s = 0; s < 5; ++s) {
      const Eigen::VectorXd q = test::random_state(model, rng).q;
      dynamics::rnea(model, data, friction, q, zero, zero);
      const double scale = std::max(1.0, data.tau.cwiseAbs().maxCoeff());
      for (int j = 0; j < model.nq; ++j) {
        Eigen::VectorXd qp = q, qm = q;
        qp[j] += kPotentialStep;
        qm[j] -= kPotentialStep;
        const double dV = (potential_energy(model, kin, qp) - potential_energy(model, kin, qm)) / (2 * kPotentialStep);
        ASSERT_NEAR(data.tau[j], dV, kPotentialRelTol * scale) << root << " " << model.joint_names[j] << " state " << s;
      }
    }
  }
}

TEST(RneaReRooting, FootRootedComEqualsWaistRootedComSeenFromTheFoot) {
  const Model waist = load_model(test::robot_path("hrp2.urdf"));
  ASSERT_EQ(waist.root_link, "BODY");
  for (const std::string root : {"RLEG_LINK5", "LLEG_LINK5"}) {
    const Model foot = load_model(test::robot_path("hrp2.urdf"), root);
    Data dw(waist), df(foot);
    std::mt19937 rng(32);
    for (int s = 0; s < 20; ++s) {
      const Eigen::VectorXd q_waist = test::random_state(waist, rng).q;
      Eigen::VectorXd q_foot(foot.nq);
      for (int k = 0; k < waist.nq; ++k) q_foot[foot.joint_index(waist.joint_names[k])] = q_waist[k];
      dynamics::forward_kinematics(waist, dw, q_waist);
      dynamics::forward_kinematics(foot, df, q_foot);
      const Pose X_waist_foot = dynamics::link_pose(waist, dw, waist.link_index(root));
      const Vector3 p_foot_com_from_waist = X_waist_foot.inverse().act(dynamics::center_of_mass(waist, dw));
      const Vector3 p_foot_com = dynamics::center_of_mass(foot, df);
      EXPECT_LT((p_foot_com - p_foot_com_from_waist).cwiseAbs().maxCoeff(), kPoseTol) << root << " state " << s;
    }
  }
}

TEST(RneaReRooting, LinkPosesRelativeToTheFootAreTheSameForBothRootsAndTheSameQ) {
  const Model waist = load_model(test::robot_path("hrp2.urdf"));
  for (const std::string root : {"RLEG_LINK5", "LLEG_LINK5"}) {
    const Model foot = load_model(test::robot_path("hrp2.urdf"), root);
    ASSERT_EQ(foot.links.size(), waist.links.size());
    Data dw(waist), df(foot);
    std::mt19937 rng(33);
    for (int s = 0; s < 20; ++s) {
      const Eigen::VectorXd q_waist = test::random_state(waist, rng).q;
      Eigen::VectorXd q_foot(foot.nq);  // the same URDF joint values: no sign flip at reversed joints
      for (int k = 0; k < waist.nq; ++k) q_foot[foot.joint_index(waist.joint_names[k])] = q_waist[k];
      dynamics::forward_kinematics(waist, dw, q_waist);
      dynamics::forward_kinematics(foot, df, q_foot);
      const Pose X_foot_waist = dynamics::link_pose(waist, dw, waist.link_index(root)).inverse();
      for (const LinkFrame& lf : waist.links) {
        const Pose X_foot_link_w = X_foot_waist * dynamics::link_pose(waist, dw, waist.link_index(lf.name));
        const Pose X_foot_link_f = dynamics::link_pose(foot, df, foot.link_index(lf.name));
        ASSERT_LT((X_foot_link_w.R - X_foot_link_f.R).cwiseAbs().maxCoeff(), kPoseTol) << root << " → " << lf.name;
        ASSERT_LT((X_foot_link_w.p - X_foot_link_f.p).cwiseAbs().maxCoeff(), kPoseTol) << root << " → " << lf.name;
      }
    }
  }
}

TEST(RneaReRooting, FootRootedTorquesAtRestDifferFromWaistRooted) {
  const Model waist = load_model(test::robot_path("hrp2.urdf"));
  const Model foot = load_model(test::robot_path("hrp2.urdf"), std::string("RLEG_LINK5"));
  Data dw(waist), df(foot);
  const Eigen::VectorXd q_waist = hrp2_half_sitting(waist), q_foot = hrp2_half_sitting(foot);
  const Eigen::VectorXd zw = Eigen::VectorXd::Zero(waist.nq);
  dynamics::rnea(waist, dw, JointFriction::from_model(waist, 0.0, 0.0, 0.0), q_waist, zw, zw);
  dynamics::rnea(foot, df, JointFriction::from_model(foot, 0.0, 0.0, 0.0), q_foot, zw, zw);
  // The support knee carries the whole body above it when rooted at the foot, only the shank and
  // foot when rooted at the waist: the torques differ by tens of N·m (README: ~60 N·m vs a few).
  constexpr double kClearlyDifferent = 10.0;  // N·m
  const int knee_w = waist.joint_index("RLEG_JOINT3"), knee_f = foot.joint_index("RLEG_JOINT3");
  EXPECT_GT(std::abs(df.tau_rigid[knee_f] - dw.tau_rigid[knee_w]), kClearlyDifferent);
  // Joints off the path to the new root (the left leg, arms, head) hang the same way in both: in
  // half-sitting the foot is parallel to the waist, so gravity points the same way in both worlds.
  for (const std::string j : {"LLEG_JOINT3", "RARM_JOINT0", "HEAD_JOINT1"})
    EXPECT_NEAR(df.tau_rigid[foot.joint_index(j)], dw.tau_rigid[waist.joint_index(j)], kStaticRelTol * dw.tau_rigid.cwiseAbs().maxCoeff()) << j;
}

}  // namespace
}  // namespace motopt
