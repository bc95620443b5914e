// Points fixed in links (position, Jacobian, speed along a direction and its derivatives) against
// central differences on the test robots and random trees; segment–segment distance against a
// dense minimisation, its gradient against central differences.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "dynamics/kinematics.hpp"
#include "dynamics/rnea.hpp"
#include "dynamics/segment_distance.hpp"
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

Model load_case(const KinematicsCase& c) {
  if (c.urdf.empty()) return test::random_tree(c.seed, c.nq);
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

/// ∂f/∂q of f = tr(Mᵀ R_W_link) at data's kinematics: tr(Mᵀ [ω_a]× R) for the supporting joints.
Eigen::VectorXd rotation_gradient(const Model& model, const Data& data, int link, const Matrix3& M) {
  Eigen::VectorXd g = Eigen::VectorXd::Zero(model.nq);
  const Matrix3 R = dynamics::link_pose(model, data, link).R;
  for (int a = 0; a < model.nq; ++a)
    if (supports(model, link, a)) g[a] = (M.transpose() * skew(data.S[a].head<3>()) * R).trace();
  return g;
}

// The closed-form second derivatives of a point, the centre of mass and a linear function of a
// link's rotation against central differences of their gradients (tested above) along each q_j:
// gradients of size ~1, truncation h²/6·|f‴| and rounding eps/h, both ≤ 1e-10.
TEST_P(KinematicsPoint, SecondDerivativesMatchCentralDifferencesOfTheGradients) {
  const Model model = load_case(GetParam());
  const int nq = model.nq;
  Data data(model), kin(model);
  std::mt19937 rng(106);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Matrix3X J(3, nq), J_com(3, nq);
  for (int s = 0; s < 2; ++s) {
    const Eigen::VectorXd q = test::random_state(model, rng).q;
    const std::vector<LinkPoint> points = random_link_points(model, rng);
    Matrix3 M;
    for (int e = 0; e < 9; ++e) M(e / 3, e % 3) = u(rng);
    const double scale = 0.5 + u(rng) * u(rng);
    for (const LinkPoint& pt : points) {
      // From a random symmetric matrix: the functions add to H.
      const Eigen::MatrixXd R0 = Eigen::MatrixXd::Random(nq, nq), H0 = R0 + R0.transpose();
      Eigen::MatrixXd H_point = H0, H_com = H0, H_rot = H0;
      dynamics::forward_kinematics(model, data, q);
      dynamics::add_point_hessian(model, data, pt.link, pt.p_link, pt.d_W, scale, H_point);
      dynamics::center_of_mass_jacobian(model, data, J_com);
      dynamics::add_com_hessian(model, data, J_com, pt.d_W, scale, H_com);
      dynamics::add_rotation_hessian(model, data, pt.link, M, scale, H_rot);
      Eigen::MatrixXd fd_point(nq, nq), fd_com(nq, nq), fd_rot(nq, nq);
      Eigen::VectorXd gp_point(nq), gp_com(nq), gp_rot(nq);
      for (int j = 0; j < nq; ++j) {
        Eigen::VectorXd qp = q, qm = q;
        qp[j] += kStep, qm[j] -= kStep;
        for (int side = 0; side < 2; ++side) {
          dynamics::forward_kinematics(model, kin, side == 0 ? qp : qm);
          dynamics::point_jacobian(model, kin, pt.link, pt.p_link, J);
          dynamics::center_of_mass_jacobian(model, kin, J_com);
          const Eigen::VectorXd g_point = J.transpose() * pt.d_W, g_com = J_com.transpose() * pt.d_W;
          const Eigen::VectorXd g_rot = rotation_gradient(model, kin, pt.link, M);
          if (side == 0) {
            gp_point = g_point, gp_com = g_com, gp_rot = g_rot;
          } else {
            fd_point.col(j) = scale * (gp_point - g_point) / (2 * kStep);
            fd_com.col(j) = scale * (gp_com - g_com) / (2 * kStep);
            fd_rot.col(j) = scale * (gp_rot - g_rot) / (2 * kStep);
          }
        }
      }
      const std::string where = model.links[pt.link].name + ", state " + std::to_string(s);
      const auto tol = [](const Eigen::MatrixXd& fd) { return kFdRelTol * std::max(1.0, fd.cwiseAbs().maxCoeff()); };
      ASSERT_LT((H_point - H0 - fd_point).cwiseAbs().maxCoeff(), tol(fd_point)) << "point, " << where;
      ASSERT_LT((H_com - H0 - fd_com).cwiseAbs().maxCoeff(), tol(fd_com)) << "centre of mass, " << where;
      ASSERT_LT((H_rot - H0 - fd_rot).cwiseAbs().maxCoeff(), tol(fd_rot)) << "rotation, " << where;
      // Symmetric to rounding, and untouched outside the link's support (point, rotation).
      for (int a = 0; a < nq; ++a)
        for (int b = 0; b < nq; ++b) {
          ASSERT_EQ(H_point(a, b) - H0(a, b), H_point(b, a) - H0(b, a)) << where;
          ASSERT_EQ(H_rot(a, b) - H0(a, b), H_rot(b, a) - H0(b, a)) << where;
          ASSERT_EQ(H_com(a, b) - H0(a, b), H_com(b, a) - H0(b, a)) << where;
          if (!supports(model, pt.link, a) || !supports(model, pt.link, b)) {
            ASSERT_EQ(H_point(a, b), H0(a, b)) << where;
            ASSERT_EQ(H_rot(a, b), H0(a, b)) << where;
          }
        }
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

// ---------------------------------------------------------------------------------------------
// Segment–segment distance.

using dynamics::SegmentDistance;
using dynamics::segment_distance;
using LVector3 = Eigen::Matrix<long double, 3, 1>;

template <class... T>
std::string describe(const T&... parts) {
  std::ostringstream os;
  (os << ... << parts);
  return os.str();
}

/// Distance from p to the segment [b0, b1] (projection clamped to the segment), in long double.
long double point_segment_distance(const LVector3& p, const LVector3& b0, const LVector3& b1) {
  const LVector3 d = b1 - b0;
  const long double dd = d.squaredNorm();
  const long double t = dd > 0 ? std::clamp((p - b0).dot(d) / dd, 0.0L, 1.0L) : 0.0L;
  return (p - b0 - t * d).norm();
}

/// Reference distance, by brute force along A in long double: f(s) = distance from a(s) to B on a
/// grid of 4001 values of s, then ternary search in the two cells around the best grid value
/// (f is convex: a partial minimum of the convex |a(s) − b(t)|). Accurate to ~1e-18 × extent.
long double dense_distance(const Vector3& a0d, const Vector3& a1d, const Vector3& b0d, const Vector3& b1d) {
  const LVector3 a0 = a0d.cast<long double>(), a1 = a1d.cast<long double>();
  const LVector3 b0 = b0d.cast<long double>(), b1 = b1d.cast<long double>();
  const auto f = [&](long double s) { return point_segment_distance(a0 + s * (a1 - a0), b0, b1); };
  constexpr int kGrid = 4000;
  int best = 0;
  long double f_best = f(0.0L);
  for (int i = 1; i <= kGrid; ++i)
    if (const long double v = f(static_cast<long double>(i) / kGrid); v < f_best) f_best = v, best = i;
  long double lo = std::max(0, best - 1) / static_cast<long double>(kGrid);
  long double hi = std::min(kGrid, best + 1) / static_cast<long double>(kGrid);
  for (int it = 0; it < 200; ++it) {
    const long double m1 = lo + (hi - lo) / 3, m2 = hi - (hi - lo) / 3;
    if (f(m1) < f(m2)) hi = m2;
    else lo = m1;
  }
  return std::min(f_best, f(0.5L * (lo + hi)));
}

double extent(const Vector3& a0, const Vector3& a1, const Vector3& b0, const Vector3& b1) {
  return std::max({a0.cwiseAbs().maxCoeff(), a1.cwiseAbs().maxCoeff(), b0.cwiseAbs().maxCoeff(),
                   b1.cwiseAbs().maxCoeff(), std::numeric_limits<double>::min()});
}

// segment_distance rounds a few dozen operations on coordinates of size `extent`: measured
// ≤ 2.5 eps × extent on every family below, near-parallel ones down to sin θ = 1e-14 included;
// 1e-14 × extent leaves a factor 18. The optimality conditions hold to the same rounding.
constexpr double kDistanceRelTol = 1e-14;

/// Distance against the dense reference, the result's own consistency (points on the segments at
/// s, t; n unit along point_a − point_b) and the optimality conditions of the closest pair:
/// g_s = (point_a − point_b)·d_a is 0 for s inside (0, 1), ≥ 0 at s = 0 and ≤ 0 at s = 1, and
/// likewise g_t = −(point_a − point_b)·d_b in t (the slopes of half the squared distance).
void expect_closest_pair(const Vector3& a0, const Vector3& a1, const Vector3& b0, const Vector3& b1,
                         const std::string& what) {
  const SegmentDistance r = segment_distance(a0, a1, b0, b1);
  const double scale = extent(a0, a1, b0, b1), tol = kDistanceRelTol * scale;
  ASSERT_NEAR(r.distance, static_cast<double>(dense_distance(a0, a1, b0, b1)), tol) << what;
  ASSERT_GE(r.s, 0.0) << what;
  ASSERT_LE(r.s, 1.0) << what;
  ASSERT_GE(r.t, 0.0) << what;
  ASSERT_LE(r.t, 1.0) << what;
  ASSERT_LT((r.point_a - (a0 + r.s * (a1 - a0))).cwiseAbs().maxCoeff(), tol) << what;
  ASSERT_LT((r.point_b - (b0 + r.t * (b1 - b0))).cwiseAbs().maxCoeff(), tol) << what;
  ASSERT_EQ(r.distance, (r.point_a - r.point_b).norm()) << what;
  if (r.distance > 0.0) {
    ASSERT_NEAR(r.n.norm(), 1.0, 1e-15) << what;
    ASSERT_LT((r.n * r.distance - (r.point_a - r.point_b)).cwiseAbs().maxCoeff(), tol) << what;
  } else {
    ASSERT_TRUE(r.n.isZero(0.0)) << what;
  }
  const Vector3 diff = r.point_a - r.point_b;
  const double ga = diff.dot(a1 - a0), gb = -diff.dot(b1 - b0);  // g_s, g_t
  const double gtol = 4.0 * tol * scale, inf = std::numeric_limits<double>::infinity();
  ASSERT_GE(ga, r.s < 1.0 ? -gtol : -inf) << what;
  ASSERT_LE(ga, r.s > 0.0 ? gtol : inf) << what;
  ASSERT_GE(gb, r.t < 1.0 ? -gtol : -inf) << what;
  ASSERT_LE(gb, r.t > 0.0 ? gtol : inf) << what;
  // The same distance with the segments swapped or reversed.
  ASSERT_NEAR(segment_distance(b0, b1, a0, a1).distance, r.distance, tol) << what << " (swapped)";
  ASSERT_NEAR(segment_distance(a1, a0, b1, b0).distance, r.distance, tol) << what << " (reversed)";
}

Vector3 random_vector(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  return {u(rng), u(rng), u(rng)};
}

Vector3 random_unit(std::mt19937& rng) {
  Vector3 x;
  do x = random_vector(rng);
  while (x.norm() < 0.1);
  return x.normalized();
}

TEST(SegmentDistance, MatchesDenseMinimisationOnRandomSegmentsAtSeveralScales) {
  std::mt19937 rng(201);
  for (double scale : {1.0, 1e-3, 1e3}) {
    for (int k = 0; k < 300; ++k) {
      const Vector3 a0 = scale * random_vector(rng), a1 = scale * random_vector(rng);
      const Vector3 b0 = scale * random_vector(rng), b1 = scale * random_vector(rng);
      ASSERT_NO_FATAL_FAILURE(expect_closest_pair(a0, a1, b0, b1, describe("scale ", scale, " case ", k)));
    }
  }
}

/// A around the centre c along u, B along u tilted by `angle` about a perpendicular axis, offset
/// from A's line by `offset` along the common normal and shifted along u by `shift`.
struct NearParallel {
  Vector3 a0, a1, b0, b1;
};

NearParallel near_parallel(std::mt19937& rng, double angle, double offset, double shift) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Vector3 c = random_vector(rng), dir = random_unit(rng), perp = dir.unitOrthogonal(), normal = dir.cross(perp);
  const Vector3 dir_b = std::cos(angle) * dir + std::sin(angle) * perp;
  const Vector3 c_b = c + offset * normal + shift * dir;
  const double half_a = 0.5 * (1.0 + 0.3 * u(rng)), half_b = 0.4 * (1.0 + 0.3 * u(rng));
  return {c - half_a * dir, c + half_a * dir, c_b - half_b * dir_b, c_b + half_b * dir_b};
}

TEST(SegmentDistance, MatchesDenseMinimisationOnNearParallelSegments) {
  std::mt19937 rng(202);
  for (double angle : {0.0, 1e-14, 1e-12, 1e-9, 1e-6, 1e-3, 1e-1}) {
    for (double offset : {0.0, 1e-9, 1e-3, 0.3}) {
      for (double shift : {0.0, 0.4, 1.2, 3.0}) {  // overlapping, partly, barely not, far apart
        for (int k = 0; k < 10; ++k) {
          const NearParallel g = near_parallel(rng, angle, offset, shift);
          ASSERT_NO_FATAL_FAILURE(expect_closest_pair(
              g.a0, g.a1, g.b0, g.b1, describe("angle ", angle, " offset ", offset, " shift ", shift, " case ", k)));
        }
      }
    }
  }
}

TEST(SegmentDistance, MatchesDenseMinimisationOnCrossingAndTouchingSegments) {
  std::mt19937 rng(203);
  std::uniform_real_distribution<double> unit01(0.0, 1.0);
  for (int k = 0; k < 300; ++k) {
    // Two segments through a common point x at parameters s0, t0, then B lifted off by `gap`
    // along the common normal: crossing (gap 0), nearly crossing, or touching at an end.
    const Vector3 x = random_vector(rng), da = random_unit(rng), db = random_unit(rng);
    const double s0 = k % 3 == 0 ? 0.0 : unit01(rng), t0 = k % 3 == 1 ? 1.0 : unit01(rng);
    const double gap = k % 4 == 0 ? 0.0 : k % 4 == 1 ? 1e-12 : 1e-4;
    const Vector3 lift = gap * da.cross(db).normalized();
    const double la = 0.2 + unit01(rng), lb = 0.2 + unit01(rng);
    const Vector3 a0 = x - s0 * la * da, b0 = x - t0 * lb * db + lift;
    ASSERT_NO_FATAL_FAILURE(expect_closest_pair(a0, a0 + la * da, b0, b0 + lb * db, describe("case ", k)));
  }
}

TEST(SegmentDistance, DegenerateSegmentsArePointsAtParameterOneHalf) {
  std::mt19937 rng(204);
  for (int k = 0; k < 100; ++k) {
    const Vector3 p = random_vector(rng), q = random_vector(rng), b0 = random_vector(rng), b1 = random_vector(rng);
    ASSERT_NO_FATAL_FAILURE(expect_closest_pair(p, p, b0, b1, describe("A a point, case ", k)));
    ASSERT_NO_FATAL_FAILURE(expect_closest_pair(b0, b1, p, p, describe("B a point, case ", k)));
    ASSERT_NO_FATAL_FAILURE(expect_closest_pair(p, p, q, q, describe("both points, case ", k)));
    EXPECT_EQ(segment_distance(p, p, b0, b1).s, 0.5);
    EXPECT_EQ(segment_distance(b0, b1, p, p).t, 0.5);
    const SegmentDistance both = segment_distance(p, p, q, q);
    EXPECT_EQ(both.s, 0.5);
    EXPECT_EQ(both.t, 0.5);
    EXPECT_NEAR(both.distance, (p - q).norm(), 1e-15);
    // A segment shorter than the rounding of the coordinates is a point too.
    const Vector3 p_eps = p + Vector3(std::numeric_limits<double>::epsilon(), 0.0, 0.0);
    EXPECT_EQ(segment_distance(p, p_eps, b0, b1).s, 0.5);
  }
}

TEST(SegmentDistance, ParallelOverlapGivesTheMiddleOfTheOverlapForBothSegments) {
  // A = [0, 2] on x, B = [1, 4] on x lifted by 0.5 in y: the overlap is x ∈ [1, 2], its middle
  // x = 1.5: s = 0.75, t = 1/6, whichever segment comes first and however it is oriented.
  const Vector3 a0(0, 0, 0), a1(2, 0, 0), b0(1, 0.5, 0), b1(4, 0.5, 0);
  const SegmentDistance r = segment_distance(a0, a1, b0, b1);
  EXPECT_NEAR(r.s, 0.75, 1e-15);
  EXPECT_NEAR(r.t, 1.0 / 6.0, 1e-15);
  EXPECT_NEAR(r.distance, 0.5, 1e-15);
  const SegmentDistance swapped = segment_distance(b1, b0, a0, a1);
  EXPECT_NEAR(swapped.s, 5.0 / 6.0, 1e-15);
  EXPECT_NEAR(swapped.t, 0.75, 1e-15);
  // Sliding B along x moves the pair continuously; past the end it meets the endpoint pair.
  // B is longer than A, so at most one end of the overlap moves with B: its middle moves at most
  // half as fast as B, s at most a quarter as fast (|d_a| = 2); apart, s stays at A's nearer end.
  constexpr double kShiftStep = 0.01;
  double previous_s = segment_distance(a0, a1, b0 - Vector3(3.5, 0, 0), b1 - Vector3(3.5, 0, 0)).s;
  for (int i = 1; i <= 450; ++i) {
    const Vector3 dx(-3.5 + i * kShiftStep, 0, 0);
    const SegmentDistance g = segment_distance(a0, a1, b0 + dx, b1 + dx);
    EXPECT_LE(std::abs(g.s - previous_s), kShiftStep / 4.0 + 1e-12) << "shift " << dx.x();
    previous_s = g.s;
  }
  // No overlap: the nearer endpoints.
  const SegmentDistance apart = segment_distance(a0, a1, Vector3(3, 0.5, 0), Vector3(4, 0.5, 0));
  EXPECT_EQ(apart.s, 1.0);
  EXPECT_EQ(apart.t, 0.0);
}

TEST(SegmentDistance, ZeroDistanceHasZeroDirectionAndGradient) {
  // Crossing at their midpoints, exactly representable.
  const SegmentDistance r = segment_distance(Vector3(-1, 0, 0), Vector3(1, 0, 0), Vector3(0, -1, 0), Vector3(0, 1, 0));
  EXPECT_EQ(r.distance, 0.0);
  EXPECT_EQ(r.s, 0.5);
  EXPECT_EQ(r.t, 0.5);
  EXPECT_TRUE(r.n.isZero(0.0));
  EXPECT_TRUE(r.gradient().isZero(0.0));
}

// Central differences of the distance with h = 1e-6 on coordinates ≤ 1, away from the non-unique
// cases (distance ≥ 0.05, sin θ ≥ 0.1, lengths ≥ 0.1, so |f'''| ≲ 1/distance² ≤ 400): truncation
// ≲ h²/6·400 ≈ 7e-11, rounding ≈ eps/h ≈ 2e-10; measured ≤ 2.5e-10. 1e-8 leaves margin.
constexpr double kGradientStep = 1e-6;
constexpr double kGradientTol = 1e-8;

TEST(SegmentDistance, GradientMatchesCentralDifferencesAwayFromNonUniqueCases) {
  std::mt19937 rng(205);
  int interior = 0, edge = 0, corner = 0;
  for (int k = 0; interior + edge + corner < 500; ++k) {
    ASSERT_LT(k, 5000);
    std::array<Vector3, 4> x = {random_vector(rng), random_vector(rng), random_vector(rng), random_vector(rng)};
    const Vector3 d_a = x[1] - x[0], d_b = x[3] - x[2];
    const SegmentDistance r = segment_distance(x[0], x[1], x[2], x[3]);
    if (r.distance < 0.05 || d_a.norm() < 0.1 || d_b.norm() < 0.1 || d_a.cross(d_b).norm() < 0.1 * d_a.norm() * d_b.norm())
      continue;
    const int clamped = (r.s == 0.0 || r.s == 1.0) + (r.t == 0.0 || r.t == 1.0);
    (clamped == 0 ? interior : clamped == 1 ? edge : corner) += 1;
    const Eigen::Matrix<double, 3, 4> g = r.gradient();
    for (int e = 0; e < 4; ++e)
      for (int c = 0; c < 3; ++c) {
        std::array<Vector3, 4> xp = x, xm = x;
        xp[e][c] += kGradientStep;
        xm[e][c] -= kGradientStep;
        const double fd = (segment_distance(xp[0], xp[1], xp[2], xp[3]).distance -
                           segment_distance(xm[0], xm[1], xm[2], xm[3]).distance) /
                          (2 * kGradientStep);
        ASSERT_NEAR(g(c, e), fd, kGradientTol) << "endpoint " << e << " coordinate " << c << " case " << k;
      }
  }
  // Each kind of closest pair is exercised: both inside, one on an end, two ends.
  EXPECT_GT(interior, 20);
  EXPECT_GT(edge, 20);
  EXPECT_GT(corner, 20);
}

}  // namespace
}  // namespace motopt
