// Points fixed in links (position, Jacobian, speed along a direction and its derivatives) against
// central differences on the test robots and random trees.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "dynamics/kinematics.hpp"
#include "dynamics/rnea.hpp"
#include "test_util.hpp"

namespace motopt {
namespace {

using dynamics::Data;
using dynamics::JointFriction;
using Matrix3X = Eigen::Matrix<double, 3, Eigen::Dynamic>;
using Matrix6X = Eigen::Matrix<double, 6, Eigen::Dynamic>;

// ---------------------------------------------------------------------------------------------
// Models: the test robots and random trees.

struct KinematicsCase {
  std::string urdf;   // file in robots/; empty = a random tree
  std::string root;   // empty = URDF root
  unsigned seed = 0;  // random tree only
  int nq = 0;         // random tree only
};

void PrintTo(const KinematicsCase& c, std::ostream* os) {
  if (c.urdf.empty()) *os << "random tree, " << c.nq << " joints, seed " << c.seed;
  else *os << c.urdf << " rooted at " << (c.root.empty() ? "its URDF root" : c.root);
}

std::string case_name(const KinematicsCase& c) {
  std::string n = c.urdf.empty() ? "random_tree_" + std::to_string(c.nq) + "_seed" + std::to_string(c.seed)
                                 : c.urdf + "_" + (c.root.empty() ? "urdfroot" : c.root);
  for (char& ch : n)
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  return n;
}

/// A tree of nq revolute joints: each body hangs from a uniformly drawn earlier body or the root,
/// with a random joint placement (rotation, offset ≤ 0.5 m per axis), a random unit axis, a random
/// inertia, and a link frame placed at random in it; a root link frame stays on the root body.
/// Half the joints are limited to a random range, the others unlimited.
Model random_tree(unsigned seed, int nq) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const auto unit = [&] {
    Vector3 x;
    do x = Vector3(u(rng), u(rng), u(rng));
    while (x.norm() < 0.1);
    return Vector3(x.normalized());
  };
  const auto pose = [&] {
    return Pose{Eigen::AngleAxisd(std::numbers::pi * u(rng), unit()).toRotationMatrix(),
                0.5 * Vector3(u(rng), u(rng), u(rng))};
  };
  Model m;
  m.name = "random_tree";
  m.nq = nq;
  m.root_link = "root";
  m.root_inertia = {1.0, Vector3::Zero(), 0.01 * Matrix3::Identity()};
  const double inf = std::numeric_limits<double>::infinity();
  m.q_min.resize(nq), m.q_max.resize(nq), m.qd_max.setConstant(nq, inf), m.effort.setConstant(nq, inf);
  m.ud.setZero(nq), m.uv.setZero(nq);
  m.links.push_back({"root", -1, Pose::identity(), ""});
  for (int k = 0; k < nq; ++k) {
    m.joint_names.push_back("j" + std::to_string(k));
    m.urdf_joint_order.push_back(k);
    m.parent.push_back(std::uniform_int_distribution<int>(-1, k - 1)(rng));
    m.X_parent_joint.push_back(pose());
    m.axis.push_back(unit());
    m.reversed.push_back(false);
    Matrix3 A;
    for (int e = 0; e < 9; ++e) A(e / 3, e % 3) = 0.1 * u(rng);
    m.inertia.push_back({0.5 + 0.5 * (u(rng) + 1.0), 0.2 * Vector3(u(rng), u(rng), u(rng)),
                         A * A.transpose() + 0.01 * Matrix3::Identity()});
    if (k % 2 == 0) {
      m.q_min[k] = -2.0 + 0.5 * u(rng), m.q_max[k] = 2.0 + 0.5 * u(rng);
    } else {
      m.q_min[k] = -inf, m.q_max[k] = inf;
    }
    const int body_parent = m.parent[k];
    m.links.push_back({"l" + std::to_string(k), k, pose(), body_parent < 0 ? "root" : "l" + std::to_string(body_parent)});
  }
  for (int i = 0; i < static_cast<int>(m.links.size()); ++i) m.link_by_name[m.links[i].name] = i;
  for (int k = 0; k < nq; ++k) m.joint_by_name[m.joint_names[k]] = k;
  m.support.assign(nq, {});
  m.subtree.assign(nq, {});
  m.related.setConstant(nq, nq, false);
  for (int k = 0; k < nq; ++k) {
    for (int a = k; a >= 0; a = m.parent[a]) m.support[k].insert(m.support[k].begin(), a);
    for (int a : m.support[k]) {
      m.subtree[a].push_back(k);
      m.related(a, k) = m.related(k, a) = true;
    }
  }
  return m;
}

Model load_case(const KinematicsCase& c) {
  if (c.urdf.empty()) return random_tree(c.seed, c.nq);
  return load_model(test::robot_path(c.urdf), c.root.empty() ? std::nullopt : std::optional<std::string>(c.root));
}

/// One point per link of the model, p_link within ±0.3 m of the link origin, and a unit direction
/// in W to measure its speed along.
struct LinkPoint {
  int link;
  Vector3 p_link;
  Vector3 d_W;
};

std::vector<LinkPoint> random_link_points(const Model& model, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<LinkPoint> points;
  for (int l = 0; l < static_cast<int>(model.links.size()); ++l) {
    Vector3 d;
    do d = Vector3(u(rng), u(rng), u(rng));
    while (d.norm() < 0.1);
    points.push_back({l, 0.3 * Vector3(u(rng), u(rng), u(rng)), d.normalized()});
  }
  return points;
}

/// Speeds d_W·ṗ_W of all points at (q, qd), through rnea (which fills data.v).
Eigen::VectorXd point_speeds(const Model& model, Data& data, const std::vector<LinkPoint>& points,
                             const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model.nq);
  dynamics::rnea(model, data, JointFriction::from_model(model, 0.0, 0.0, 0.0), q, qd, zero);
  Eigen::VectorXd speeds(points.size());
  for (size_t i = 0; i < points.size(); ++i)
    speeds[i] = dynamics::point_velocity(model, data, points[i].link, points[i].p_link, points[i].d_W);
  return speeds;
}

bool supports(const Model& model, int link, int joint) {
  const int body = model.links[link].body;
  return body >= 0 && std::ranges::find(model.support[body], joint) != model.support[body].end();
}

// Central differences with step h = 1e-6: truncation h²/6·|f'''| plus rounding ~eps·|f|/h, with
// positions of ~1 m and speeds of ~10 m/s; measured ≤ 1.1e-9 relative to max(1, |f|) on these
// cases. 1e-8 leaves a factor 9.
constexpr double kStep = 1e-6;
constexpr double kFdRelTol = 1e-8;
// The q̇-derivative and the Jacobian's identities hold exactly; they differ by the rounding of a
// handful of products of values ≤ ~20: ~1e-14.
constexpr double kIdentityTol = 1e-12;
constexpr int kStates = 5;

class KinematicsPoint : public ::testing::TestWithParam<KinematicsCase> {};

TEST_P(KinematicsPoint, VelocityMatchesCentralDifferenceOfPositionAlongQd) {
  const Model model = load_case(GetParam());
  Data data(model), kin(model);
  std::mt19937 rng(101);
  for (int s = 0; s < kStates; ++s) {
    const auto st = test::random_state(model, rng);
    const std::vector<LinkPoint> points = random_link_points(model, rng);
    const Eigen::VectorXd speeds = point_speeds(model, data, points, st.q, st.qd);
    dynamics::forward_kinematics(model, kin, st.q + kStep * st.qd);
    std::vector<Vector3> plus;
    for (const LinkPoint& pt : points) plus.push_back(dynamics::point_position(model, kin, pt.link, pt.p_link));
    dynamics::forward_kinematics(model, kin, st.q - kStep * st.qd);
    for (size_t i = 0; i < points.size(); ++i) {
      const Vector3 minus = dynamics::point_position(model, kin, points[i].link, points[i].p_link);
      const double fd = points[i].d_W.dot(plus[i] - minus) / (2 * kStep);
      ASSERT_NEAR(speeds[i], fd, kFdRelTol * std::max(1.0, std::abs(fd)))
          << "link " << model.links[points[i].link].name << " state " << s;
    }
  }
}

TEST_P(KinematicsPoint, VelocityGradientsMatchCentralDifferencesAndVanishOffTheSupport) {
  const Model model = load_case(GetParam());
  Data data(model), fd_data(model);
  std::mt19937 rng(102);
  Eigen::VectorXd dq(model.nq), dqd(model.nq);
  for (int s = 0; s < kStates; ++s) {
    const auto st = test::random_state(model, rng);
    const std::vector<LinkPoint> points = random_link_points(model, rng);
    const int n_points = static_cast<int>(points.size());
    // Column j: central differences of every point's speed along q_j and along q̇_j.
    Eigen::MatrixXd fd_q(n_points, model.nq), fd_qd(n_points, model.nq);
    for (int j = 0; j < model.nq; ++j) {
      Eigen::VectorXd xp = st.q, xm = st.q;
      xp[j] += kStep, xm[j] -= kStep;
      fd_q.col(j) = (point_speeds(model, fd_data, points, xp, st.qd) - point_speeds(model, fd_data, points, xm, st.qd)) /
                    (2 * kStep);
      xp = st.qd, xm = st.qd;
      xp[j] += kStep, xm[j] -= kStep;
      fd_qd.col(j) = (point_speeds(model, fd_data, points, st.q, xp) - point_speeds(model, fd_data, points, st.q, xm)) /
                     (2 * kStep);
    }
    point_speeds(model, data, points, st.q, st.qd);
    for (int i = 0; i < n_points; ++i) {
      const LinkPoint& pt = points[i];
      dq.setConstant(std::numeric_limits<double>::quiet_NaN());  // every entry must be written
      dqd.setConstant(std::numeric_limits<double>::quiet_NaN());
      dynamics::point_velocity_gradient(model, data, pt.link, pt.p_link, pt.d_W, dq, dqd);
      const double scale_q = std::max(1.0, fd_q.row(i).cwiseAbs().maxCoeff());
      const double scale_qd = std::max(1.0, fd_qd.row(i).cwiseAbs().maxCoeff());
      for (int j = 0; j < model.nq; ++j) {
        const std::string where = "link " + model.links[pt.link].name + ", joint " + model.joint_names[j] + ", state " +
                                  std::to_string(s);
        ASSERT_NEAR(dq[j], fd_q(i, j), kFdRelTol * scale_q) << "d/dq, " << where;
        ASSERT_NEAR(dqd[j], fd_qd(i, j), kFdRelTol * scale_qd) << "d/dqd, " << where;
        if (!supports(model, pt.link, j)) {
          ASSERT_EQ(dq[j], 0.0) << where;
          ASSERT_EQ(dqd[j], 0.0) << where;
        }
      }
    }
  }
}

TEST_P(KinematicsPoint, VelocityIsJacobianTimesQdAndItsQdGradientIsDirectionTimesJacobian) {
  const Model model = load_case(GetParam());
  Data data(model);
  std::mt19937 rng(103);
  Matrix3X J(3, model.nq);
  // The gradients written into rows of a matrix (inner stride 2) equal those into vectors.
  Eigen::MatrixXd rows(2, model.nq);
  Eigen::VectorXd dq(model.nq), dqd(model.nq);
  for (int s = 0; s < kStates; ++s) {
    const auto st = test::random_state(model, rng);
    const std::vector<LinkPoint> points = random_link_points(model, rng);
    const Eigen::VectorXd speeds = point_speeds(model, data, points, st.q, st.qd);
    for (size_t i = 0; i < points.size(); ++i) {
      const LinkPoint& pt = points[i];
      dynamics::point_jacobian(model, data, pt.link, pt.p_link, J);
      dynamics::point_velocity_gradient(model, data, pt.link, pt.p_link, pt.d_W, dq, dqd);
      dynamics::point_velocity_gradient(model, data, pt.link, pt.p_link, pt.d_W, rows.row(0), rows.row(1));
      ASSERT_NEAR(speeds[i], pt.d_W.dot(J * st.qd), kIdentityTol) << model.links[pt.link].name;
      ASSERT_LT((dqd - J.transpose() * pt.d_W).cwiseAbs().maxCoeff(), kIdentityTol) << model.links[pt.link].name;
      ASSERT_EQ(rows.row(0), dq.transpose());
      ASSERT_EQ(rows.row(1), dqd.transpose());
    }
  }
}

TEST_P(KinematicsPoint, JacobianMatchesCentralDifferencesAndLinkJacobianAtTheLinkOrigin) {
  const Model model = load_case(GetParam());
  Data data(model), kin(model);
  std::mt19937 rng(104);
  Matrix3X J(3, model.nq), J_origin(3, model.nq);
  Matrix6X J_link(6, model.nq);
  for (int s = 0; s < kStates; ++s) {
    const Eigen::VectorXd q = test::random_state(model, rng).q;
    const std::vector<LinkPoint> points = random_link_points(model, rng);
    dynamics::forward_kinematics(model, data, q);
    for (const LinkPoint& pt : points) {
      dynamics::point_jacobian(model, data, pt.link, pt.p_link, J);
      for (int j = 0; j < model.nq; ++j) {
        Eigen::VectorXd qp = q, qm = q;
        qp[j] += kStep, qm[j] -= kStep;
        dynamics::forward_kinematics(model, kin, qp);
        const Vector3 pp = dynamics::point_position(model, kin, pt.link, pt.p_link);
        dynamics::forward_kinematics(model, kin, qm);
        const Vector3 fd = (pp - dynamics::point_position(model, kin, pt.link, pt.p_link)) / (2 * kStep);
        ASSERT_LT((J.col(j) - fd).cwiseAbs().maxCoeff(), kFdRelTol) << model.links[pt.link].name << " " << model.joint_names[j];
        if (!supports(model, pt.link, j)) {
          ASSERT_TRUE(J.col(j).isZero(0.0)) << model.links[pt.link].name << " " << model.joint_names[j];
        }
      }
      dynamics::point_jacobian(model, data, pt.link, Vector3::Zero(), J_origin);
      dynamics::link_jacobian(model, data, pt.link, J_link);
      ASSERT_LT((J_origin - J_link.bottomRows<3>()).cwiseAbs().maxCoeff(), kIdentityTol) << model.links[pt.link].name;
      ASSERT_LT((dynamics::point_position(model, data, pt.link, pt.p_link) -
                 dynamics::link_pose(model, data, pt.link).act(pt.p_link)).cwiseAbs().maxCoeff(), kIdentityTol);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    Kinematics, KinematicsPoint,
    ::testing::Values(KinematicsCase{"hrp2.urdf", ""}, KinematicsCase{"hrp2.urdf", "RLEG_LINK5"},
                      KinematicsCase{"tree.urdf", ""}, KinematicsCase{"", "", 1, 1}, KinematicsCase{"", "", 2, 4},
                      KinematicsCase{"", "", 3, 8}, KinematicsCase{"", "", 4, 12}, KinematicsCase{"", "", 5, 16}),
    [](const auto& info) { return case_name(info.param); });

TEST(Kinematics, PointsOnTheRootBodyStandStill) {
  const Model model = load_model(test::robot_path("hrp2.urdf"));
  const int waist = model.link_index("BODY");
  ASSERT_LT(model.links[waist].body, 0);
  Data data(model);
  std::mt19937 rng(105);
  const auto st = test::random_state(model, rng);
  dynamics::rnea(model, data, JointFriction::from_model(model, 0.0, 0.0, 0.0), st.q, st.qd, st.qdd);
  const Vector3 p_link(0.1, -0.2, 0.3), d_W = Vector3(1.0, 2.0, 2.0) / 3.0;
  EXPECT_EQ(dynamics::point_velocity(model, data, waist, p_link, d_W), 0.0);
  Eigen::VectorXd dq = Eigen::VectorXd::Ones(model.nq), dqd = Eigen::VectorXd::Ones(model.nq);
  dynamics::point_velocity_gradient(model, data, waist, p_link, d_W, dq, dqd);
  EXPECT_TRUE(dq.isZero(0.0));
  EXPECT_TRUE(dqd.isZero(0.0));
  Matrix3X J = Matrix3X::Ones(3, model.nq);
  dynamics::point_jacobian(model, data, waist, p_link, J);
  EXPECT_TRUE(J.isZero(0.0));
  EXPECT_EQ(dynamics::point_position(model, data, waist, p_link), model.links[waist].X_body_link.act(p_link));
}

}  // namespace
}  // namespace motopt
