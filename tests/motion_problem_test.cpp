// The NLP's analytic gradients and Jacobian against central finite differences, per family and for
// the criterion, including the tf column; the declared sparsity covers every nonzero.
#include <gtest/gtest.h>

#include <random>

#include "dynamics/rnea.hpp"
#include "problem/motion_problem.hpp"
#include "solver/solve.hpp"
#include "problem_checks.hpp"
#include "test_util.hpp"

namespace motopt::problem {
namespace {

std::string study_path(const std::string& f) { return std::string(MOTOPT_SOURCE_DIR) + "/studies/" + f; }

struct Fixture {
  Case c;
  Model model;
  explicit Fixture(const std::vector<std::string>& overrides = {})
      : c(load_case(study_path("kick.toml"), overrides)), model(solver::load_case_model(c)) {}
};

TEST(MotionProblem, KickGradientsMatchFiniteDifferencesAndSparsityIsExact) {
  Fixture f;
  MotionProblem p(f.c, f.model);
  std::mt19937 rng(11);
  for (int trial = 0; trial < 2; ++trial) check_derivatives(p, random_point(p, rng));
}

TEST(MotionProblem, TorqueSquaredCriterionAndFixedTfGradients) {
  Fixture f({"criterion.type=\"torque_squared\"", "motion.tf_free=false", "motion.npj=7",
             "discretization.constraint_instants=7", "discretization.integration_points=31"});
  MotionProblem p(f.c, f.model);
  EXPECT_FALSE(p.tf_free());
  std::mt19937 rng(12);
  check_derivatives(p, random_point(p, rng));
}

// A CoM equality between two instants: one row per axis, value CoM(s_a) − CoM(s_b) computed here
// from the sampled motion, Jacobian over the union of both instants' live parameters (overlapping
// at s = 0.2 and 0.3) and nothing else.
TEST(MotionProblem, ComEqualityRowsCompareTheCentreOfMassAtTwoInstants) {
  const Case c = load_case(std::string(MOTOPT_SOURCE_DIR) + "/tests/data/cases/com_equal_only.toml");
  const Model model = solver::load_case_model(c);
  MotionProblem p(c, model);
  ASSERT_EQ(p.num_constraints(), 4);  // x, y, z for [0.2, 0.3]; z (the default) for [1, 0]
  std::mt19937 rng(5);
  const std::vector<double> x = random_point(p, rng);
  std::vector<double> g(4);
  p.constraints(x.data(), g.data());
  auto com_at = [&](double s) {
    InstantState st(model);
    const Eigen::MatrixXd P = p.params(x.data());
    trajectory::PointToPointSpline spline(c.npj);
    st.w = spline.weights(s);
    st.q.setZero();
    for (int l = 0; l < st.w.count; ++l) st.q += st.w.w[l] * P.row(st.w.index[l]).transpose();
    dynamics::forward_kinematics(model, st.data, st.q);
    return dynamics::center_of_mass(model, st.data);
  };
  const Vector3 d = com_at(0.2) - com_at(0.3);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(g[a], d[a], 1e-12);
  EXPECT_NEAR(g[3], com_at(1.0).z() - com_at(0.0).z(), 1e-12);
  EXPECT_GT(std::abs(g[3]), 1e-3);  // the random point does not satisfy it by accident
  check_derivatives(p, x);
}

TEST(MotionProblem, EveryFamilyHasRowsInTheKick) {
  Fixture f;
  MotionProblem p(f.c, f.model);
  std::set<std::string> seen;
  for (int r = 0; r < p.num_constraints(); ++r) seen.insert(p.row_family(r));
  for (const char* fam : {"joint_limits", "actuator", "velocity", "contact", "position", "half_space", "orientation"})
    EXPECT_TRUE(seen.count(fam)) << fam;
  // 30 joints × 5 parameters + tf (paper: 151 parameters).
  EXPECT_EQ(p.num_variables(), 151);
}

}  // namespace
}  // namespace motopt::problem

namespace motopt::problem {
namespace {

// The Lagrangian Hessian (differences of the analytic state gradients, spline locality, the exact
// q̈–q̈ block) against central differences of the analytic Lagrangian gradient assembled
// independently from objective_gradient and jacobian: the whole Lagrangian with 1 and 2 threads,
// then the criterion alone and each row family alone, so a small family's curvature is not hidden
// under the criterion's.
TEST(MotionProblem, LagrangianHessianMatchesDifferencesOfTheGradient) {
  Case c = load_case(std::string(MOTOPT_SOURCE_DIR) + "/studies/kick.toml",
                     {"motion.npj=7", "discretization.constraint_instants=5", "discretization.integration_points=21"});
  const Model model = solver::load_case_model(c);
  for (int threads : {1, 2}) {
    c.solver.threads = threads;
    MotionProblem p(c, model);
    std::mt19937 rng(21);
    const std::vector<double> x = random_point(p, rng), lambda = random_multipliers(p, rng);
    check_hessian(p, x, 0.7, lambda, "Lagrangian, threads " + std::to_string(threads));
    if (threads == 2) continue;
    check_hessian(p, x, 1.0, std::vector<double>(lambda.size(), 0.0), "criterion alone");
    for (const ConstraintEntry& e : constraint_registry()) {
      std::vector<double> only(lambda.size(), 0.0);
      int rows = 0;
      for (int r = 0; r < p.num_constraints(); ++r)
        if (std::string(p.row_family(r)) == e.name) only[r] = lambda[r], ++rows;
      if (rows == 0 || std::string(e.name) == "joint_limits") continue;  // none in the kick; linear rows
      check_hessian(p, x, 0.0, only, std::string(e.name) + " rows alone");
    }
  }
}

// The same check for ∫Σu² (no u·q̇ term, y = 2u) and for a fixed duration (no tf column).
TEST(MotionProblem, LagrangianHessianMatchesDifferencesForTorqueSquaredAndFixedTf) {
  for (const char* variant : {"criterion.type=\"torque_squared\"", "motion.tf_free=false"}) {
    Case c = load_case(std::string(MOTOPT_SOURCE_DIR) + "/studies/kick.toml",
                       {"motion.npj=7", "discretization.constraint_instants=5", "discretization.integration_points=21",
                        variant});
    const Model model = solver::load_case_model(c);
    MotionProblem p(c, model);
    std::mt19937 rng(23);
    const std::vector<double> x = random_point(p, rng), lambda = random_multipliers(p, rng);
    check_hessian(p, x, 0.7, lambda, std::string("Lagrangian, ") + variant);
    check_hessian(p, x, 1.0, std::vector<double>(lambda.size(), 0.0), std::string("criterion alone, ") + variant);
  }
}

// The study runner's 1-vs-2-worker results are bit for bit equal only if the Hessian does not
// depend on the number of threads.
TEST(MotionProblem, LagrangianHessianIsBitwiseTheSameWithOneAndTwoThreads) {
  Case c = load_case(std::string(MOTOPT_SOURCE_DIR) + "/studies/kick.toml");
  const Model model = solver::load_case_model(c);
  std::vector<std::vector<double>> H;
  for (int threads : {1, 2}) {
    c.solver.threads = threads;
    MotionProblem p(c, model);
    std::mt19937 rng(31);
    const std::vector<double> x = random_point(p, rng), lambda = random_multipliers(p, rng);
    H.emplace_back(p.num_hessian_nonzeros());
    p.lagrangian_hessian(x.data(), 0.7, lambda.data(), H.back().data());
  }
  EXPECT_TRUE(H[0] == H[1]);
}

}  // namespace
}  // namespace motopt::problem

namespace motopt::problem {
namespace {

// Joint limits on the control points: no rows, every spline parameter inside the joint's range, so
// q(t) is inside it at every t of a random feasible-box point (convex hull of the control points).
TEST(MotionProblem, JointLimitsOnControlPointsHoldAtEveryInstant) {
  const std::string kick = std::string(MOTOPT_SOURCE_DIR) + "/studies/kick.toml";
  const Case c = load_case(kick, {"constraints.joint_limits.at=control_points"});
  const Model model = solver::load_case_model(c);
  MotionProblem p(c, model);
  for (int r = 0; r < p.num_constraints(); ++r) ASSERT_NE(std::string(p.row_family(r)), "joint_limits");
  std::vector<double> lo(p.num_variables()), hi(p.num_variables()), x(p.num_variables());
  p.variable_bounds(lo.data(), hi.data());
  std::mt19937 rng(3);
  for (size_t i = 0; i < x.size(); ++i) x[i] = std::uniform_real_distribution<double>(lo[i], std::min(hi[i], lo[i] + 1e3))(rng);
  const int knee = model.joint_index("RLEG_JOINT3");
  const int np = p.num_params_per_joint();
  EXPECT_GE(lo[knee * np + np / 2], 20.0 * kDeg - 1e-12);  // an interior parameter, bounded like the ends
  for (const TrajectorySample& s : p.sample(x.data(), 1000.0))
    for (int j = 0; j < model.nq; ++j)
      if (std::isfinite(model.q_min[j])) {
        ASSERT_GE(s.q[j], lo[j * np] - 1e-12) << model.joint_names[j] << " at " << s.t;
      }
  EXPECT_THROW(load_case(kick, {"constraints.joint_limits.at=everywhere"}), InputError);
}


// A warm start from a neighbour with another knee limit: a joint whose end values leave the case's
// range has every parameter clamped into it (q(t) inside at every t, by the convex hull); a joint
// whose ends are inside keeps its parameters bit for bit, even an interior one beyond the range (a
// control point, not a joint value); a fixed joint takes its value; tf is clamped.
TEST(MotionProblem, FitToJointRangesMovesOnlyTheJointsOutsideTheirRange) {
  const std::string kick = std::string(MOTOPT_SOURCE_DIR) + "/studies/kick.toml";
  const Case c = load_case(kick, {"constraints.fixed_joints.value_deg.HEAD_JOINT0=3.0"});
  const Model model = solver::load_case_model(c);
  MotionProblem p(c, model);
  const int n = p.num_variables(), np = p.num_params_per_joint();
  const int knee = model.joint_index("RLEG_JOINT3"), other = model.joint_index("LLEG_JOINT3");
  const int head = model.joint_index("HEAD_JOINT0");
  std::vector<double> x(n);
  p.initial_point(x.data());
  const std::vector<double> knee_deg = {10.0, 15.0, 40.0, 19.0, 12.0};  // ends below the 20° limit
  ASSERT_EQ(np, static_cast<int>(knee_deg.size()));
  for (int l = 0; l < np; ++l) x[knee * np + l] = knee_deg[l] * kDeg;
  x[other * np + np / 2] = model.q_max[other] + 0.2;  // interior, beyond the range
  x[head * np + 1] = 0.1;
  x[n - 1] = 0.5;  // below tf_min = 0.8 s
  std::vector<double> fitted = x;
  EXPECT_EQ(p.fit_to_joint_ranges(fitted.data()), 2);  // the knee and the fixed head joint
  for (int j = 0; j < model.nq; ++j)
    for (int l = 0; l < np; ++l) {
      const double v = fitted[j * np + l];
      if (j == knee) EXPECT_EQ(v, std::max(knee_deg[l], 20.0) * kDeg) << l;
      else if (j == head) EXPECT_EQ(v, 3.0 * kDeg) << l;
      else EXPECT_EQ(v, x[j * np + l]) << model.joint_names[j] << " " << l;
    }
  EXPECT_EQ(fitted[n - 1], 0.8);
  for (const TrajectorySample& s : p.sample(fitted.data(), 1000.0)) ASSERT_GE(s.q[knee], 20.0 * kDeg - 1e-12) << s.t;
  // Already inside: nothing moves.
  std::vector<double> again = fitted;
  EXPECT_EQ(p.fit_to_joint_ranges(again.data()), 0);
  EXPECT_EQ(again, fitted);
  // An optimum at an active bound, within Ipopt's relaxation of it (1e-8 relative), is inside: its
  // interior control points below the limit stay; 1e-7 below, the joint is fitted.
  std::vector<double> at_bound = fitted;
  at_bound[knee * np] = 20.0 * kDeg - 1e-9, at_bound[knee * np + 1] = 15.0 * kDeg;
  std::vector<double> kept = at_bound;
  EXPECT_EQ(p.fit_to_joint_ranges(kept.data()), 0);
  EXPECT_EQ(kept, at_bound);
  at_bound[knee * np] = 20.0 * kDeg - 1e-7;
  EXPECT_EQ(p.fit_to_joint_ranges(at_bound.data()), 1);
  EXPECT_EQ(at_bound[knee * np + 1], 20.0 * kDeg);
}

// Velocity limits on the control points of q'(s): linear rows (two per control point with tf
// free), with exact derivatives; where they hold, |q̇| ≤ q̇_max at every t; slightly below the
// smallest tf they allow, a row is violated and so is the sampled velocity somewhere.
TEST(MotionProblem, VelocityLimitsOnControlPointsHoldAtEveryInstant) {
  const std::string kick = std::string(MOTOPT_SOURCE_DIR) + "/studies/kick.toml";
  const Case c = load_case(kick, {"constraints.actuator.velocity_limits_at=\"control_points\""});
  const Model model = solver::load_case_model(c);
  MotionProblem p(c, model);
  const int np = p.num_params_per_joint(), n = p.num_variables();
  int rows = 0;
  for (int r = 0; r < p.num_constraints(); ++r)
    if (std::string(p.row_family(r)) == "velocity") {
      ++rows;
      EXPECT_TRUE(p.row_is_linear(r));
    }
  EXPECT_EQ(rows, 2 * (np - 1) * model.nq);
  std::mt19937 rng(8);
  std::vector<double> x = random_point(p, rng);
  check_derivatives(p, x);
  // The smallest tf these parameters allow: max over joints and control points of |Q| / q̇_max.
  std::vector<double> g(p.num_constraints()), lo(p.num_constraints()), hi(p.num_constraints());
  p.constraint_bounds(lo.data(), hi.data());
  double tf_min = 0.0;
  x[n - 1] = 1.0;  // the upper rows are Q/q̇_max − tf, the lower ones Q/q̇_max + tf
  p.constraints(x.data(), g.data());
  for (int r = 0; r < p.num_constraints(); ++r)
    if (std::string(p.row_family(r)) == "velocity") tf_min = std::max(tf_min, std::abs(g[r] + (hi[r] == 0.0 ? 1.0 : -1.0)));
  ASSERT_GT(tf_min, 0.0);
  auto worst_ratio = [&](double tf) {
    x[n - 1] = tf;
    double worst = 0.0;
    for (const TrajectorySample& s : p.sample(x.data(), 2000.0))
      for (int j = 0; j < model.nq; ++j) worst = std::max(worst, std::abs(s.qd[j]) / model.qd_max[j]);
    return worst;
  };
  auto rows_hold = [&](double tf) {
    x[n - 1] = tf;
    p.constraints(x.data(), g.data());
    for (int r = 0; r < p.num_constraints(); ++r)
      if (std::string(p.row_family(r)) == "velocity" && (g[r] > hi[r] + 1e-12 || g[r] < lo[r] - 1e-12)) return false;
    return true;
  };
  EXPECT_TRUE(rows_hold(tf_min * (1 + 1e-9)));
  EXPECT_LE(worst_ratio(tf_min * (1 + 1e-9)), 1.0 + 1e-9);
  EXPECT_FALSE(rows_hold(tf_min * 0.999));
  EXPECT_GT(worst_ratio(0.5 * tf_min), 1.0);  // the bound is not vacuous
  const Violations v = p.violations(x.data(), 1000.0);
  bool reported = false;
  for (const FamilyViolation& f : v)
    if (f.family == "velocity") {
      reported = true;
      EXPECT_GT(f.dense, 0.0);
      EXPECT_GT(f.at_instants, 0.0);
    }
  EXPECT_TRUE(reported);
  EXPECT_THROW(load_case(kick, {"constraints.actuator.velocity_limits_at=\"everywhere\""}), InputError);
}

}  // namespace
}  // namespace motopt::problem
