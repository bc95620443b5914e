// Whole solves: closed-form physics, the static energy, Ipopt's derivative checker, and the kick.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include <Eigen/Eigenvalues>
#include <unsupported/Eigen/MatrixFunctions>

#include "dynamics/rnea.hpp"
#include "problem/motion_problem.hpp"
#include "solver/ipopt_adapter.hpp"
#include "solver/solve.hpp"
#include "test_util.hpp"

namespace motopt::solver {
namespace {

std::string src(const std::string& f) { return std::string(MOTOPT_SOURCE_DIR) + "/" + f; }

TEST(Solve, RotorRestToRestConvergesToTheContinuousOptimumFromAbove) {
  // Uniform knot vectors with 4, 8, 16 intervals are nested: the optimal cost cannot increase.
  const double I = 0.26, delta = 1.0, T = 1.0;
  const double exact = 12.0 * I * I * delta * delta / (T * T * T);
  double previous = INFINITY, previous_error = INFINITY;
  for (int npj : {7, 11, 19, 35}) {
    const problem::Case c = problem::load_case(src("tests/data/turntable.toml"), {"motion.npj=" + std::to_string(npj)});
    const Model model = load_case_model(c);
    const SolveResult r = solve(c, model);
    ASSERT_TRUE(r.optimal) << r.status;
    const double error = r.objective - exact;
    EXPECT_GT(error, -1e-6 * exact) << "npj " << npj;          // never below the continuous optimum
    EXPECT_LE(r.objective, previous + 1e-9) << "npj " << npj;  // nested spaces
    EXPECT_LT(error, 0.6 * previous_error) << "npj " << npj;   // and converging
    std::printf("rotor npj %d: cost %.6f, continuous optimum %.6f, error %.3e\n", npj, r.objective, exact, error);
    previous = r.objective, previous_error = error;
  }
  // First order: the rest conditions q̈(0) = q̈(T) = 0 leave a boundary layer of width T/m, so the
  // error halves when the intervals double (measured 0.225, 0.098, 0.046 for m = 8, 16, 32).
  EXPECT_LT(previous_error, 0.06 * exact);
}

// The coarse kick of the adapter tests (npj 7, 5 instants, 9 points) at its initial point moved by
// x_spread · U(−1, 1) on every spline parameter, with multipliers U(−1, 1).
struct CoarseKick {
  problem::Case c = problem::load_case(src("studies/kick.toml"), {"motion.npj=7", "discretization.constraint_instants=5",
                                                                  "discretization.integration_points=9"});
  Model model = load_case_model(c);
  problem::MotionProblem p{c, model};
  int n = p.num_variables(), m = p.num_constraints(), nnz = p.num_hessian_nonzeros();
  std::vector<double> x = std::vector<double>(n), lambda = std::vector<double>(m);
  CoarseKick(unsigned seed, double x_spread) {
    p.initial_point(x.data());
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    if (x_spread > 0.0)
      for (int i = 0; i + 1 < n; ++i) x[i] += x_spread * u(rng);
    for (double& l : lambda) l = u(rng);
  }
};

TEST(IpoptAdapter, CarriesTheInertiaCorrectionOnTheHessianDiagonalAndLetsItDecay) {
  CoarseKick k(5, 0.0);
  problem::MotionProblem& p = k.p;
  const int n = k.n, m = k.m, nnz = k.nnz;
  std::vector<double>& x = k.x, &lambda = k.lambda;
  std::vector<Ipopt::Index> rows(nnz), cols(nnz);
  // Iterations at μ = 1e-2, then optionally one at μ = 1e-5 (below which nothing is carried).
  auto hessian_after = [&](IpoptAdapter& a, const std::vector<double>& regularizations, bool small_mu = false) {
    std::vector<double> h(nnz);
    a.eval_h(n, x.data(), true, 0.7, m, lambda.data(), true, nnz, rows.data(), cols.data(), nullptr);
    for (size_t k = 0; k < regularizations.size(); ++k)
      a.intermediate_callback(Ipopt::RegularMode, static_cast<int>(k), 0, 0, 0, 1e-2, 0, regularizations[k], 0, 0, 0,
                              nullptr, nullptr);
    if (small_mu)
      a.intermediate_callback(Ipopt::RegularMode, static_cast<int>(regularizations.size()), 0, 0, 0, 1e-5, 0, 0.2, 0,
                              0, 0, nullptr, nullptr);
    a.eval_h(n, x.data(), true, 0.7, m, lambda.data(), true, nnz, nullptr, nullptr, h.data());
    return h;
  };
  SolveOptions o;
  SolveResult r;
  IpoptAdapter plain(p, o, r, true, 0, 0.0, 0.0, false, false);
  const std::vector<double> exact = hessian_after(plain, {0.0, 0.3, 0.2});  // no carry: the problem's Hessian
  std::vector<double> direct(nnz);
  p.lagrangian_hessian(x.data(), 0.7, lambda.data(), direct.data());
  EXPECT_EQ(exact, direct);
  // Iteration 0 reports no step; then δ = 0.3 (carried 0.3), none (0.15), 0.2 on top (0.35), none (0.175).
  const std::vector<std::pair<std::vector<double>, double>> cases = {
      {{0.9}, 0.0},
      {{0.9, 0.3}, 0.3},
      {{0.9, 0.3, 0.0}, 0.3 * 0.5},
      {{0.9, 0.3, 0.0, 0.2}, 0.3 * 0.5 + 0.2},
      {{0.9, 0.3, 0.0, 0.2, 0.0}, (0.3 * 0.5 + 0.2) * 0.5}};
  for (const auto& [regularizations, carried] : cases) {
    IpoptAdapter a(p, o, r, true, 0, 0.0, 0.5, false, false);
    const std::vector<double> h = hessian_after(a, regularizations);
    for (int e = 0; e < nnz; ++e)
      ASSERT_EQ(h[e], rows[e] == cols[e] ? exact[e] + carried : exact[e])
          << "entry (" << rows[e] << ", " << cols[e] << ") after " << regularizations.size() << " iterations";
  }
  IpoptAdapter a(p, o, r, true, 0, 0.0, 0.5, false, false);
  EXPECT_EQ(hessian_after(a, {0.9, 0.3}, true), exact) << "a correction carried below μ = 1e-4";
  IpoptAdapter b(p, o, r, true, 0, 0.0, 0.5, false, false);
  b.eval_h(n, x.data(), true, 0.7, m, lambda.data(), true, nnz, rows.data(), cols.data(), nullptr);
  b.intermediate_callback(Ipopt::RegularMode, 1, 0, 0, 0, 1e-2, 0, 0.3, 0, 0, 0, nullptr, nullptr);
  b.intermediate_callback(Ipopt::RestorationPhaseMode, 2, 0, 0, 0, 1e-2, 0, 0.3, 0, 0, 0, nullptr, nullptr);
  std::vector<double> h(nnz);
  b.eval_h(n, x.data(), true, 0.7, m, lambda.data(), true, nnz, nullptr, nullptr, h.data());
  EXPECT_EQ(h, exact) << "a correction carried into the restoration phase";
}

TEST(IpoptAdapter, UsesTheConvexFrictionCurvatureWhileMuIsLargeAndOutsideRestoration) {
  CoarseKick k(6, 0.3);  // a moving motion: q̇ ≠ 0 at the instants
  problem::MotionProblem& p = k.p;
  const int n = k.n, m = k.m, nnz = k.nnz;
  std::vector<double>& x = k.x, &lambda = k.lambda;
  std::vector<double> exact(nnz), convex(nnz);
  p.lagrangian_hessian(x.data(), 0.7, lambda.data(), exact.data());
  p.lagrangian_hessian(x.data(), 0.7, lambda.data(), convex.data(), dynamics::FrictionCurvature::kConvex);
  ASSERT_NE(exact, convex) << "no friction on its concave side at this x: the test checks nothing";
  std::vector<Ipopt::Index> rows(nnz), cols(nnz);
  SolveOptions o;
  SolveResult r;
  auto hessian_at = [&](IpoptAdapter& a, Ipopt::AlgorithmMode mode, double mu) {
    std::vector<double> h(nnz);
    a.eval_h(n, x.data(), true, 0.7, m, lambda.data(), true, nnz, rows.data(), cols.data(), nullptr);
    a.intermediate_callback(mode, 1, 0, 0, 0, mu, 0, 0, 0, 0, 0, nullptr, nullptr);
    a.eval_h(n, x.data(), true, 0.7, m, lambda.data(), true, nnz, nullptr, nullptr, h.data());
    return h;
  };
  IpoptAdapter early(p, o, r, true, 0, 0.0, 0.0, true, false);
  EXPECT_EQ(hessian_at(early, Ipopt::RegularMode, 1e-2), convex) << "μ = 1e-2";
  EXPECT_EQ(hessian_at(early, Ipopt::RegularMode, 1e-5), exact) << "μ = 1e-5";
  EXPECT_EQ(hessian_at(early, Ipopt::RestorationPhaseMode, 1e-2), exact) << "restoration";
  IpoptAdapter off(p, o, r, true, 0, 0.0, 0.0, false, false);
  EXPECT_EQ(hessian_at(off, Ipopt::RegularMode, 1e-2), exact) << "friction_curvature = exact";
}

TEST(IpoptAdapter, ReflectsTheNegativeCurvatureOfTheRunsFirstHessianOnly) {
  CoarseKick k(7, 0.3);
  problem::MotionProblem& p = k.p;
  const int n = k.n, m = k.m, nnz = k.nnz;
  std::vector<double>& x = k.x, &lambda = k.lambda;
  std::vector<double> exact(nnz);
  p.lagrangian_hessian(x.data(), 0.7, lambda.data(), exact.data());
  std::vector<Ipopt::Index> rows(nnz), cols(nnz);
  p.hessian_structure(rows.data(), cols.data());
  auto dense = [&](const std::vector<double>& v) {
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
    for (int e = 0; e < nnz; ++e) H(rows[e], cols[e]) = H(cols[e], rows[e]) = v[e];
    return H;
  };
  const Eigen::MatrixXd H = dense(exact);
  const Eigen::VectorXd lambda_H = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(H).eigenvalues();
  ASSERT_LT(lambda_H.minCoeff(), -1e-3 * lambda_H.maxCoeff()) << "a positive Hessian at this x: the test checks nothing";
  SolveOptions o;
  SolveResult r;
  IpoptAdapter reflecting(p, o, r, true, 0, 0.0, 0.0, false, true);
  std::vector<double> first(nnz), second(nnz);
  reflecting.eval_h(n, x.data(), true, 0.7, m, lambda.data(), true, nnz, rows.data(), cols.data(), nullptr);
  reflecting.eval_h(n, x.data(), true, 0.7, m, lambda.data(), true, nnz, nullptr, nullptr, first.data());
  reflecting.intermediate_callback(Ipopt::RegularMode, 0, 0, 0, 0, 1e-2, 0, 0, 0, 0, 0, nullptr, nullptr);
  reflecting.eval_h(n, x.data(), true, 0.7, m, lambda.data(), true, nnz, nullptr, nullptr, second.data());
  // |H| = (H²)^½, by the Schur method of Eigen's matrix functions: no eigen-decomposition of H.
  const Eigen::MatrixXd abs_H = (H * H).sqrt();
  EXPECT_LT((dense(first) - abs_H).cwiseAbs().maxCoeff(), 1e-8 * abs_H.cwiseAbs().maxCoeff());
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(dense(first)).eigenvalues().minCoeff(),
            -1e-10 * lambda_H.cwiseAbs().maxCoeff());
  EXPECT_EQ(second, exact) << "the second Hessian";
  IpoptAdapter plain(p, o, r, true, 0, 0.0, 0.0, false, false);
  plain.eval_h(n, x.data(), true, 0.7, m, lambda.data(), true, nnz, rows.data(), cols.data(), nullptr);
  plain.eval_h(n, x.data(), true, 0.7, m, lambda.data(), true, nnz, nullptr, nullptr, first.data());
  EXPECT_EQ(first, exact) << "initial_curvature = exact";
}

// solver.deferred_family: the swing arm with its actuator rows, where they are active (tf 0.45 s)
// and where the optimum without them already satisfies them at the constraint instants (0.6 s).
TEST(Solve, ADeferredFamilyGivesAnOptimumOfTheFullProblem) {
  const std::string file = src("tests/data/swing.toml");
  auto solved = [&](double tf, const std::string& deferred, const std::optional<WarmStart>& warm = std::nullopt) {
    const problem::Case c = problem::load_case(file, {"constraints.actuator.enabled=true", "motion.tf=" + std::to_string(tf),
                                                      "solver.deferred_family=\"" + deferred + "\""});
    const Model model = load_case_model(c);
    problem::MotionProblem p(c, model);
    SolveOptions o;
    o.warm_start = warm;
    SolveResult r = solve(c, model, o);
    EXPECT_TRUE(r.optimal) << r.status << " tf " << tf << " " << deferred;
    EXPECT_EQ(static_cast<int>(r.lambda.size()), p.num_constraints());
    double actuator_multipliers = 0.0, actuator_violation = 0.0;
    std::vector<double> g(p.num_constraints()), lo(p.num_constraints()), hi(p.num_constraints());
    p.constraints(r.x.data(), g.data());
    p.constraint_bounds(lo.data(), hi.data());
    for (int k = 0; k < p.num_constraints(); ++k)
      if (std::string(p.row_family(k)) == "actuator") {
        actuator_multipliers += std::abs(r.lambda[k]);
        actuator_violation = std::max({actuator_violation, g[k] - hi[k], lo[k] - g[k]});
      }
    EXPECT_LE(actuator_violation, 1e-6) << "tf " << tf << " " << deferred;
    return std::make_tuple(r, actuator_multipliers);
  };
  // Active: the deferred solve adds the rows and ends where the full solve does, with their multipliers.
  const auto [full, full_l] = solved(0.45, "none");
  const auto [deferred, deferred_l] = solved(0.45, "actuator");
  EXPECT_NEAR(deferred.energy, full.energy, 1e-6 * full.energy);
  EXPECT_GT(full_l, 0.0);
  EXPECT_NEAR(deferred_l, full_l, 1e-3 * full_l);
  // Inactive at the instants: the optimum of the case without the family is kept (the same Ipopt
  // run, so the same x to the bit), with multipliers 0 on the rows it satisfies.
  const auto [full6, full6_l] = solved(0.6, "none");
  const auto [deferred6, deferred6_l] = solved(0.6, "actuator");
  EXPECT_EQ(deferred6_l, 0.0);
  const problem::Case without = problem::load_case(file, {"constraints.actuator.enabled=false", "motion.tf=0.6"});
  const SolveResult r_without = solve(without, load_case_model(without));
  EXPECT_EQ(deferred6.x, r_without.x);
  EXPECT_EQ(deferred6.iterations, r_without.iterations);
  // A warm start from a neighbour's full result (its multipliers on every row).
  const auto [warm, warm_l] = solved(0.45, "actuator", WarmStart{full6.x, full6.z_L, full6.z_U, full6.lambda});
  EXPECT_NEAR(warm.energy, full.energy, 1e-6 * full.energy);
}

TEST(Solve, WarmStartFromANeighbourWithOtherRowsOrVariablesStillSolves) {
  // A study's nearest neighbour may have other constraint instants (other rows: its x is usable,
  // its multipliers are not) or another npj (other variables: nothing is usable).
  const std::string file = src("tests/data/turntable.toml");
  const problem::Case coarse = problem::load_case(file);
  const Model model = load_case_model(coarse);
  const SolveResult from = solve(coarse, model);
  ASSERT_TRUE(from.optimal) << from.status;
  SolveOptions o;
  o.warm_start = WarmStart{from.x, from.z_L, from.z_U, from.lambda};

  const problem::Case finer = problem::load_case(file, {"discretization.constraint_instants=9"});
  const SolveResult cold = solve(finer, model);
  const SolveResult warm = solve(finer, model, o);
  ASSERT_NE(from.m, cold.m);
  ASSERT_TRUE(warm.optimal) << warm.status;
  EXPECT_NEAR(warm.objective, cold.objective, 1e-7 * cold.objective);
  EXPECT_LT(warm.iterations, cold.iterations);  // it did start from the neighbour's x

  const problem::Case other_npj = problem::load_case(file, {"motion.npj=9"});
  const SolveResult cold9 = solve(other_npj, model);
  const SolveResult warm9 = solve(other_npj, model, o);
  ASSERT_NE(from.n, cold9.n);
  EXPECT_EQ(warm9.iterations, cold9.iterations);  // a cold start, bitwise
  EXPECT_EQ(warm9.objective, cold9.objective);
}

TEST(Solve, StandingStillCostsExactlyItsStaticJouleEnergy) {
  // Initial guess of the kick = half-sitting held still: u is the static torque at every instant,
  // q̇ = 0, so eq. (20) is tf · Σ R/Kem² u_static² and the trapezoid rule is exact.
  const problem::Case c = problem::load_case(src("studies/kick.toml"), {"motion.tf_free=false", "motion.tf=1.3"});
  const Model model = load_case_model(c);
  problem::MotionProblem p(c, model);
  std::vector<double> x(p.num_variables());
  p.initial_point(x.data());
  Eigen::VectorXd q(model.nq);
  for (int k = 0; k < model.nq; ++k) q[k] = x[k * p.num_params_per_joint()];
  dynamics::Data d(model);
  const auto fr = dynamics::JointFriction::from_model(model, c.cr);
  dynamics::rnea(model, d, fr, q, Eigen::VectorXd::Zero(model.nq), Eigen::VectorXd::Zero(model.nq));
  double joule = 0;
  for (int k = 0; k < model.nq; ++k) {
    const Actuator& a = model.actuators[k];
    joule += a.winding_resistance / (a.kem() * a.kem()) * d.tau[k] * d.tau[k];
  }
  EXPECT_NEAR(p.energy(x.data()), 1.3 * joule, 1e-12 * joule);
  EXPECT_GT(joule, 0.0);
}

TEST(Solve, IpoptDerivativeCheckerFindsNoErrorAtARandomPoint) {
  // Ipopt's own first-order checker (forward differences) on a coarse kick, started at a random
  // moving point. Its default step 1e-8 on an objective of ~100 J leaves ~1e-5 of round-off in
  // each difference, above the 1e-4 relative test on gradient entries of ~0.1 (measured; central
  // differences confirm those entries to 1e-8): a step of 1e-6 keeps the checker meaningful.
  const std::string log = ::testing::TempDir() + "/derivative_checker.txt";
  const problem::Case c = problem::load_case(
      src("studies/kick.toml"),
      {"motion.npj=7", "discretization.constraint_instants=5", "discretization.integration_points=21",
       "solver.hessian=\"lbfgs\"", "solver.max_iter=0", "solver.ipopt.derivative_test=\"first-order\"",
       "solver.ipopt.derivative_test_tol=1e-4", "solver.ipopt.derivative_test_perturbation=1e-6", "solver.ipopt.output_file=\"" + log + "\"",
       "solver.ipopt.file_print_level=4"});
  const Model model = load_case_model(c);
  problem::MotionProblem p(c, model);
  WarmStart ws;
  ws.x.resize(p.num_variables());
  p.initial_point(ws.x.data());
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  for (size_t i = 0; i + 1 < ws.x.size(); ++i) ws.x[i] += u(rng);
  ws.z_L.assign(ws.x.size(), 0.0), ws.z_U.assign(ws.x.size(), 0.0), ws.lambda.assign(p.num_constraints(), 0.0);
  SolveOptions o;
  o.warm_start = ws;
  solve(c, model, o);
  std::ifstream in(log);
  std::stringstream text;
  text << in.rdbuf();
  ASSERT_NE(text.str().find("Starting derivative checker"), std::string::npos) << "checker did not run";
  EXPECT_NE(text.str().find("No errors detected by derivative checker"), std::string::npos) << text.str().substr(0, 3000);
}

struct KickOutcome {
  SolveResult bent, straight;
};

const KickOutcome& kick_outcome() {
  static const KickOutcome k = [] {
    const problem::Case bent = problem::load_case(src("studies/kick.toml"));
    const problem::Case straight =
        problem::load_case(src("studies/kick.toml"), {"constraints.joint_limits.lower_deg.RLEG_JOINT3=-2.0"});
    const Model model = load_case_model(bent);
    return KickOutcome{solve(bent, model), solve(straight, model)};
  }();
  return k;
}

TEST(Solve, KickWithAndWithoutKneeBendConvergesToOptimalSolutionFound) {
  const auto& k = kick_outcome();
  EXPECT_EQ(k.bent.status, "Solve_Succeeded");
  EXPECT_EQ(k.straight.status, "Solve_Succeeded");
  EXPECT_LT(k.bent.primal_infeasibility, 1e-6);
  EXPECT_LT(k.straight.primal_infeasibility, 1e-6);
  // Lifting a lower bound can only widen the feasible set: the straight-knee optimum is no worse
  // (up to solver tolerance and local minima, which would show here).
  EXPECT_LE(k.straight.energy, k.bent.energy * (1 + 1e-4));
  // A straight support leg carries the weight through its joint axes; bent by 20°, the knee motor
  // holds the body's weight on a lever of ~0.05 m, which the Joule term of eq. (20) pays for over the
  // whole motion (paper: ≈3× the energy). Clearly more here means at least 30% more.
  EXPECT_GT(k.bent.energy, 1.3 * k.straight.energy);
  std::printf("kick energy: knee >= 20 deg %.4f J (%d it, %.2f s), free knee %.4f J (%d it, %.2f s)\n", k.bent.energy,
              k.bent.iterations, k.bent.time_total, k.straight.energy, k.straight.iterations, k.straight.time_total);
}

TEST(Solve, ASolveAfterOthersInOneProcessIsBitwiseItsFirst) {
  // MUMPS orders with SCOTCH, whose random state would otherwise carry over from the two solves of
  // kick_outcome() and order this one otherwise (src/problem/README.md §12).
  const auto& k = kick_outcome();
  const problem::Case bent = problem::load_case(src("studies/kick.toml"));
  const SolveResult again = solve(bent, load_case_model(bent));
  EXPECT_EQ(again.iterations, k.bent.iterations);
  EXPECT_EQ(again.x, k.bent.x);
  EXPECT_EQ(again.lambda, k.bent.lambda);
}

TEST(Solve, KickDenseCheckShowsSmallViolationsBetweenInstants) {
  const auto& k = kick_outcome();
  for (const SolveResult* r : {&k.bent, &k.straight}) {
    EXPECT_EQ(r->violations.size(), 7u);  // every family of the kick with rows
    for (const problem::FamilyViolation& v : r->violations) {
      EXPECT_LT(v.at_instants, 1e-6) << v.family;
      // Between the 13 instants the constraints may be violated; for this kick by < 1e-2 of their
      // scale (rad, fraction of the actuator envelope, m, wrench/weight).
      EXPECT_LT(v.dense, 1e-2) << v.family;
    }
  }
}

}  // namespace
}  // namespace motopt::solver
