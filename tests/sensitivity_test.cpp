// Post-optimal sensitivities (src/solver/sensitivity.cpp, src/problem/README.md §14): dJ*/dθ from
// the Lagrangian at the optimum against central differences of optima solved again at θ ± Δ
// (warm-started from the optimum at θ, tol 1e-12), on a two-link arm with joint friction
// (tests/data/swing.toml): friction scales and cr (through f and the rows), an active joint-limit
// bound (through the rows' bounds alone), a fixed tf, tf_max (a variable bound) and a fixed
// joint's value (a fixed variable, whose multiplier Ipopt does not return); then the one-sided
// difference, the fields without a value, the regularity flags, and the way from `motopt worker`
// to the database and `motopt solve --sensitivity`.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_util.hpp"
#include "problem/case.hpp"
#include "problem/motion_problem.hpp"
#include "solver/result_json.hpp"
#include "solver/sensitivity.hpp"
#include "solver/solve.hpp"
#include "store/database.hpp"
#include "study/executor.hpp"
#include "study/study.hpp"

namespace motopt::solver {
namespace {

namespace fs = std::filesystem;

const std::string kSwing = std::string(MOTOPT_SOURCE_DIR) + "/tests/data/swing.toml";

/// J* of case `c` with `field` = value, solved from `from` (its optimum at the field's own value)
/// to tol 1e-12.
double objective_at(const problem::Case& c, const Model& model, const std::string& field, double value,
                    const SolveResult& from) {
  toml::table doc = c.resolved;
  problem::set_path(doc, field, toml::value<double>(value), "test");
  problem::set_path(doc, "solver.tol", toml::value<double>(1e-12), "test");
  problem::set_path(doc, "solver.constr_viol_tol", toml::value<double>(1e-12), "test");
  const problem::Case pc = problem::parse_case(doc, c.file, c.base_dir);
  SolveOptions o;
  o.warm_start = WarmStart{from.x, from.z_L, from.z_U, from.lambda};
  const SolveResult r = solve(pc, model, o);
  EXPECT_TRUE(r.optimal) << field << " = " << value << ": " << r.status;
  return r.objective;
}

/// dJ*/dθ from optima solved again: central differences D(Δ) = (J*(θ + Δ) − J*(θ − Δ)) / 2Δ at Δ
/// and Δ/2, extrapolated (4 D(Δ/2) − D(Δ)) / 3 to O(Δ⁴) (D(Δ) alone is off by O(Δ²): measured
/// 3.4e-5 relative for tf at Δ = 1e-3 tf, falling 4× per halving towards the Lagrangian value).
double resolved_derivative(const problem::Case& c, const Model& model, const std::string& field, double delta,
                           const SolveResult& at) {
  const double theta = *c.resolved.at_path(field).value<double>();
  const auto d = [&](double step) {
    return (objective_at(c, model, field, theta + step, at) - objective_at(c, model, field, theta - step, at)) /
           (2.0 * step);
  };
  return (4.0 * d(delta / 2) - d(delta)) / 3.0;
}

const Sensitivity& find(const std::vector<Sensitivity>& all, const std::string& field) {
  for (const Sensitivity& s : all)
    if (s.field == field) return s;
  throw std::logic_error("no sensitivity for " + field);
}

struct Check {
  std::string field;
  double delta;  // of the re-solves, in the field's unit
};

/// Every field's Lagrangian derivative against the re-solved one, within 1e-6 relative.
void expect_match(const problem::Case& c, const std::vector<Check>& checks) {
  const Model model = load_case_model(c);
  const SolveResult r = solve(c, model);
  ASSERT_TRUE(r.optimal) << r.status;
  std::vector<std::string> fields;
  for (const Check& k : checks) fields.push_back(k.field);
  const std::vector<Sensitivity> s = sensitivities(c, model, r, fields);
  ASSERT_EQ(s.size(), checks.size());
  for (const Check& k : checks) {
    const Sensitivity& x = find(s, k.field);
    const double resolved = resolved_derivative(c, model, k.field, k.delta, r);
    std::printf("%-44s Lagrangian %+.10e  re-solved %+.10e  rel %.1e\n", k.field.c_str(), x.value, resolved,
                std::abs(x.value - resolved) / std::max(std::abs(resolved), 1e-300));
    EXPECT_EQ(x.method, kCentralDifference) << k.field;
    EXPECT_TRUE(x.regular) << k.field << ": " << x.note;
    // Δ ≈ 1e-3 of θ: the extrapolated re-solves are good to O(Δ⁴) and ~1e-12 / Δ of solver noise,
    // the Lagrangian difference to O(h²) ≈ 4e-11; measured 3e-12 … 5e-9 relative.
    EXPECT_NEAR(x.value, resolved, 1e-6 * std::abs(resolved) + 1e-9) << k.field;
  }
}

TEST(Sensitivity, FrictionCrActiveJointLimitAndFixedTfMatchReSolvedOptima) {
  // The elbow's lower limit of 9° holds the free optimum's dip to 7.3° (rows at the interior
  // instants with λ ≈ −2.3 J/rad): its derivative is −λ ∂b/∂θ alone (the row q_2 itself does not
  // move with the limit).
  const problem::Case c = problem::load_case(kSwing, {"constraints.joint_limits.lower_deg.joint2=9.0"});
  expect_match(c, {{"friction.ud_scale", 1e-3},
                   {"friction.uv_scale", 1e-3},
                   {"friction.cr", 2e-2},
                   {"constraints.joint_limits.lower_deg.joint2", 1e-2},
                   {"motion.tf", 1.2e-3}});
}

TEST(Sensitivity, AnActiveTfBoundEntersThroughItsMultiplier) {
  // Free tf wants 1.17 s; tf_max = 0.9 s holds it: dJ*/dtf_max = −z_U of tf (≈ −19 J/s).
  const problem::Case c = problem::load_case(
      kSwing, {"motion.tf_free=true", "motion.tf=0.6", "motion.tf_min=0.5", "motion.tf_max=0.9"});
  expect_match(c, {{"motion.tf_max", 1e-3}, {"friction.ud_scale", 1e-3}});
}

TEST(Sensitivity, AFixedJointsValueUsesItsStationarityMultiplier) {
  // The elbow held at 20°, the tip's x given at both ends: the elbow's spline parameters are fixed
  // variables (x_L = x_U), which Ipopt takes out of its problem and returns no multiplier for.
  const problem::Case c = problem::load_case(kSwing, {"constraints.fixed_joints.value_deg.joint2=20.0",
                                                      "constraints.position[0].axes=\"x\"",
                                                      "constraints.position[1].axes=\"x\""});
  expect_match(c, {{"constraints.fixed_joints.value_deg.joint2", 1e-2}});
}

TEST(Sensitivity, AFieldThatChangesNothingGivesExactlyZero) {
  // An initial-guess posture and the friction cone's μ of a case without contact rows change
  // neither f, nor a row, nor a bound at x*.
  const problem::Case c = problem::load_case(kSwing);
  const Model model = load_case_model(c);
  const SolveResult r = solve(c, model);
  const std::vector<Sensitivity> s = sensitivities(c, model, r, {"motion.initial_deg.joint1", "contact.mu"});
  for (const Sensitivity& x : s) {
    EXPECT_EQ(x.value, 0.0) << x.field;
    EXPECT_EQ(x.method, kCentralDifference) << x.field;
  }
}

TEST(Sensitivity, AScaleAtZeroTakesTheOneSidedDifference) {
  // ud_scale = 0: the case refuses −h, so (−3 L(0) + 4 L(h) − L(2h)) / 2h, against the same
  // second-order stencil over optima solved again at 0, Δ, 2Δ.
  const problem::Case c = problem::load_case(kSwing, {"friction.ud_scale=0.0"});
  const Model model = load_case_model(c);
  const SolveResult r = solve(c, model);
  ASSERT_TRUE(r.optimal) << r.status;
  const Sensitivity x = sensitivities(c, model, r, {"friction.ud_scale"}).at(0);
  EXPECT_EQ(x.method, kOneSidedDifference);
  EXPECT_TRUE(x.regular) << x.note;
  EXPECT_NE(x.note.find("is refused"), std::string::npos) << x.note;
  const double j0 = objective_at(c, model, "friction.ud_scale", 0.0, r);
  const auto one_sided = [&](double d) {
    return (-3 * j0 + 4 * objective_at(c, model, "friction.ud_scale", d, r) -
            objective_at(c, model, "friction.ud_scale", 2 * d, r)) / (2 * d);
  };
  const double resolved = (4 * one_sided(5e-4) - one_sided(1e-3)) / 3;  // O(Δ²) extrapolated away
  EXPECT_NEAR(x.value, resolved, 1e-6 * std::abs(resolved));
  EXPECT_GT(x.value, 0.0);  // dry friction only costs
}

TEST(Sensitivity, FieldsWithoutAValueSayWhy) {
  const problem::Case c = problem::load_case(kSwing);
  const Model model = load_case_model(c);
  const SolveResult r = solve(c, model);
  const std::vector<Sensitivity> s =
      sensitivities(c, model, r,
                    {"motion.npj", "friction.nope", "robot.urdf", "friction..cr", "constraints.position[1].at",
                     "motion.npj"});
  ASSERT_EQ(s.size(), 5u);  // the repeated field once
  for (const Sensitivity& x : s) {
    if (x.field == "constraints.position[1].at") continue;
    EXPECT_TRUE(std::isnan(x.value)) << x.field;
    EXPECT_TRUE(x.method.empty()) << x.field;
    EXPECT_FALSE(x.regular) << x.field;
  }
  EXPECT_NE(find(s, "motion.npj").note.find("not a floating-point number"), std::string::npos);
  EXPECT_NE(find(s, "friction.nope").note.find("not a key of the resolved case"), std::string::npos);
  EXPECT_NE(find(s, "robot.urdf").note.find("not a floating-point number"), std::string::npos);
  EXPECT_NE(find(s, "friction..cr").note.find("bad key"), std::string::npos) << find(s, "friction..cr").note;
  // The end position on the knot s = 0.4 of the spline (npj = 8: knots at k/5): at 0.4 ± h its
  // rows touch the parameters of one interval or of the other, not those at the knot.
  const problem::Case on_knot = problem::load_case(kSwing, {"constraints.position[1].at=0.4"});
  const SolveResult rk = solve(on_knot, model);
  const Sensitivity k = sensitivities(on_knot, model, rk, {"constraints.position[1].at"}).at(0);
  EXPECT_TRUE(std::isnan(k.value));
  EXPECT_NE(k.note.find("another Jacobian structure"), std::string::npos) << k.note;
  // At s = 1 it can move (back: 1 + h is refused) with the same structure.
  EXPECT_EQ(find(s, "constraints.position[1].at").method, kOneSidedDifference);
  EXPECT_TRUE(sensitivity_field_problem(c, "friction.cr") == std::nullopt);
}

TEST(Sensitivity, NotRegularWhenIpoptDidNotSucceedOrABoundIsWeaklyActive) {
  {
    const problem::Case c = problem::load_case(kSwing, {"solver.max_iter=2"});
    const Model model = load_case_model(c);
    const SolveResult r = solve(c, model);
    ASSERT_EQ(r.status, "Maximum_Iterations_Exceeded");
    const Sensitivity x = sensitivities(c, model, r, {"friction.cr"}).at(0);
    EXPECT_FALSE(x.regular);
    EXPECT_NE(x.note.find("Ipopt ended with Maximum_Iterations_Exceeded"), std::string::npos) << x.note;
  }
  // The elbow's lower limit set to the free optimum's lowest value at the interior instants: that
  // row is at its bound with a zero multiplier (the limit neither holds nor is clear).
  const problem::Case free = problem::load_case(kSwing);
  const Model model = load_case_model(free);
  const SolveResult rf = solve(free, model);
  ASSERT_TRUE(rf.optimal);
  EXPECT_TRUE(sensitivities(free, model, rf, {"friction.cr"}).at(0).regular);
  problem::MotionProblem p(free, model);
  std::vector<double> g(p.num_constraints());
  p.constraints(rf.x.data(), g.data());
  double lowest = INFINITY;  // the joint-limit rows hold q_1 ≥ 17° and q_2 ≥ 7.3°: the least is q_2's
  for (int i = 0; i < p.num_constraints(); ++i)
    if (std::string(p.row_family(i)) == "joint_limits") lowest = std::min(lowest, g[i]);
  ASSERT_LT(lowest, 0.2);
  const problem::Case c = problem::load_case(
      kSwing, {"constraints.joint_limits.lower_deg.joint2=" + std::to_string(lowest / problem::kDeg)});
  const SolveResult r = solve(c, model);
  ASSERT_TRUE(r.optimal) << r.status;
  const Sensitivity x = sensitivities(c, model, r, {"friction.cr"}).at(0);
  EXPECT_FALSE(x.regular);
  EXPECT_NE(x.note.find("weakly active bound"), std::string::npos) << x.note;
  EXPECT_NE(x.note.find("joint_limits 1"), std::string::npos) << x.note;
  EXPECT_FALSE(std::isnan(x.value));  // still a value: J* is C¹ there (README §14)
}

// ---------------------------------------------------------------------------------------------
// From `motopt worker` to the database, and `motopt solve --sensitivity`

class Collect : public study::ResultSink {
 public:
  void started(const study::StudyCase&) override {}
  void finished(const study::StudyCase& c, const SolveResult& r, const std::string&, double) override {
    results.emplace_back(c.hash, r);
  }
  void failed(const study::StudyCase& c, const std::string& reason, double) override {
    ADD_FAILURE() << c.hash << ": " << reason;
  }
  void interrupted(const study::StudyCase&) override {}
  std::optional<WarmStart> warm_start(const std::string&) override { return std::nullopt; }
  std::vector<std::pair<std::string, SolveResult>> results;
};

TEST(Sensitivity, TheWorkerSendsThemAndTheDatabaseKeepsThem) {
  study::Study s = study::load_study(kSwing);
  ASSERT_EQ(s.cases.size(), 1u);
  const std::vector<std::string> fields = {"friction.cr", "motion.tf", "friction.ud_scale"};
  s.cases[0].sensitivity_fields = fields;
  study::RunOptions o;
  o.worker_executable = MOTOPT_BINARY;
  o.progress = false;
  Collect sink;
  study::local_executor(o)->run(s, {0}, {}, sink);
  ASSERT_EQ(sink.results.size(), 1u);
  const SolveResult& from_worker = sink.results[0].second;
  ASSERT_EQ(from_worker.sensitivities.size(), 3u);

  // The same solve and evaluation in this process, through the JSON line: the same doubles.
  const problem::Case c = study::parse_case_text(s.cases[0].case_toml, "test");
  const Model model = load_case_model(c);
  const SolveResult here = solve(c, model);
  const std::vector<Sensitivity> expected = sensitivities(c, model, here, fields);
  for (size_t k = 0; k < fields.size(); ++k) {
    EXPECT_EQ(from_worker.sensitivities[k].field, fields[k]);
    EXPECT_EQ(from_worker.sensitivities[k].value, expected[k].value) << fields[k];
    EXPECT_EQ(from_worker.sensitivities[k].method, expected[k].method);
    EXPECT_EQ(from_worker.sensitivities[k].regular, expected[k].regular);
    EXPECT_EQ(from_worker.sensitivities[k].note, expected[k].note);
  }

  const fs::path dir = fs::temp_directory_path() / ("motopt_sensitivity_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string db_path = (dir / "swing.sqlite").string();
  {
    store::Database db = store::Database::open(db_path, store::Access::kWrite);
    db.register_cases(db.begin_study(s), s);
    db.record_result(s.cases[0].hash, from_worker, model.joint_names, c.npj, "", 1.0);
  }
  const test::RunResult show = test::run_motopt("show " + test::shell_quote(db_path) + " 1");
  EXPECT_EQ(show.exit_code, 0) << show.err;
  for (const std::string& f : fields) EXPECT_NE(show.out.find(f), std::string::npos) << show.out;
  EXPECT_NE(show.out.find("central"), std::string::npos) << show.out;
  const test::RunResult q = test::run_motopt("query " + test::shell_quote(db_path) +
                                             " \"SELECT field, value FROM sensitivities ORDER BY field\" --format json");
  ASSERT_EQ(q.exit_code, 0) << q.err;
  const nlohmann::json rows = nlohmann::json::parse(q.out);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0]["field"], "friction.cr");
  EXPECT_EQ(rows[0]["value"].get<double>(), expected[0].value);  // REALs print in the shortest exact form
  fs::remove_all(dir);
}

TEST(Sensitivity, SolveCommandPrintsThemAndWritesThemIntoResultJson) {
  const fs::path dir = fs::temp_directory_path() / ("motopt_sensitivity_cli_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const test::RunResult r = test::run_motopt("solve tests/data/swing.toml --quiet --threads 1 --out " +
                                             test::shell_quote(dir.string()) +
                                             " --sensitivity friction.cr --sensitivity motion.initial_deg.joint1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("dJ*/dθ"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("motion.initial_deg.joint1"), std::string::npos) << r.out;
  const nlohmann::json j = nlohmann::json::parse(test::slurp(dir / "result.json"));
  const auto& s = j.at("result").at("sensitivities");
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].at("field"), "friction.cr");
  EXPECT_EQ(s[0].at("method"), kCentralDifference);
  EXPECT_EQ(s[1].at("value").get<double>(), 0.0);
  const SolveResult back = result_from_json(j.at("result"));
  ASSERT_EQ(back.sensitivities.size(), 2u);
  EXPECT_EQ(back.sensitivities[0].value, s[0].at("value").get<double>());
  fs::remove_all(dir);

  // A field that cannot have a value is refused before the solve.
  test::expect_one_line_error(
      test::run_motopt("solve tests/data/swing.toml --quiet --out " + test::shell_quote(dir.string()) +
                       " --sensitivity motion.npj"),
      "--sensitivity motion.npj: 'motion.npj' is not a floating-point number in the resolved case");
  EXPECT_FALSE(fs::exists(dir));
}

}  // namespace
}  // namespace motopt::solver
