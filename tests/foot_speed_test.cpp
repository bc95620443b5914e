// The foot_speed criterion and family and the time criterion: the speed is the time derivative of
// the point's path, the time criterion is tf, and malformed keys give one InputError naming the key.
// Their derivatives and Hessians are checked by the shared fixture (family_fixture_test.cpp).
#include <gtest/gtest.h>

#include <filesystem>
#include <random>

#include "dynamics/kinematics.hpp"
#include "dynamics/rnea.hpp"
#include "model/errors.hpp"
#include "model/toml_util.hpp"
#include "problem/case.hpp"
#include "problem/motion_problem.hpp"
#include "problem_checks.hpp"
#include "solver/solve.hpp"

namespace motopt::problem {
namespace {

std::string data(const std::string& rel) { return std::string(MOTOPT_SOURCE_DIR) + "/tests/data/" + rel; }

/// The case file with the overrides applied (KEY=VALUE) and the keys in `erase` removed, parsed
/// directly (load_case would wrap an error in the overrides' text).
Case case_with(const std::string& rel, const std::vector<std::string>& overrides, const std::vector<std::string>& erase = {}) {
  const std::string path = data(rel);
  toml::table doc = toml_util::parse_file(path);
  for (const std::string& o : overrides) apply_override(doc, o, "test");
  for (const std::string& key : erase) {  // "criterion.link", "constraints.foot_speed[0].min"
    const size_t dot = key.rfind('.');
    toml::node* parent = doc.at_path(key.substr(0, dot)).node();
    if (!parent || !parent->as_table()) throw std::logic_error("case_with: no table for " + key);
    parent->as_table()->erase(key.substr(dot + 1));
  }
  return parse_case(doc, path, std::filesystem::path(path).parent_path().string());
}

/// d·(p(t + h) − p(t − h)) / 2h at t = at·tf for the point p_link of `link`, from the motion's
/// samples at 1/h Hz (at·tf a whole number of samples) and forward kinematics.
double speed_by_differences(const MotionProblem& p, const std::vector<double>& x, const std::string& link,
                            const Vector3& p_link, const Vector3& d, double at) {
  const double h = 1e-4, tf = p.tf(x.data());
  const auto samples = p.sample(x.data(), 1.0 / h);
  const long i = std::lround(at * tf / h);
  EXPECT_NEAR(samples.at(i).t, at * tf, 1e-12);
  const Model& model = p.model();
  dynamics::Data dd(model);
  const int l = model.link_index(link);
  auto position = [&](long k) {
    dynamics::forward_kinematics(model, dd, samples.at(k).q);
    return dynamics::point_position(model, dd, l, p_link);
  };
  return d.dot(position(i + 1) - position(i - 1)) / (2 * h);
}

TEST(FootSpeed, CriterionIsMinusTheDerivativeOfThePointsPath) {
  // tf fixed at 1 s so that s = 0.7 is the sample t = 0.7 s exactly.
  const Case c = case_with("criteria/foot_speed.toml", {"motion.tf_free=false", "motion.tf=1.0"});
  const Model model = solver::load_case_model(c);
  MotionProblem p(c, model);
  std::mt19937 rng(7);
  const std::vector<double> x = random_point(p, rng);
  const Vector3 d = Vector3(1.0, 0.0, 0.3).normalized();
  const double speed = speed_by_differences(p, x, "LLEG_LINK5", Vector3(0.05, 0.02, -0.1), d, 0.7);
  EXPECT_GT(std::abs(speed), 0.1) << "the random motion should move the foot";
  // Central differences of a cubic spline's path: truncation h²/6 · |d³p/dt³| ≈ 1e-8 · O(10) m/s³.
  EXPECT_NEAR(p.objective(x.data()), -speed, 1e-6);
}

TEST(FootSpeed, CriterionScalesWithOneOverTf) {
  // The same spline over twice the duration: q̇ halves at every s, and so does the speed.
  const Case c = load_case(data("criteria/foot_speed.toml"));
  const Model model = solver::load_case_model(c);
  MotionProblem p(c, model);
  ASSERT_TRUE(p.tf_free());
  std::mt19937 rng(8);
  std::vector<double> x = random_point(p, rng);
  x.back() = 1.0;
  const double f1 = p.objective(x.data());
  x.back() = 2.0;
  EXPECT_NEAR(p.objective(x.data()), 0.5 * f1, 1e-14 * std::abs(f1));
  EXPECT_NE(f1, 0.0);
}

TEST(FootSpeed, FamilyRowsAreThePointsSpeeds) {
  const Case c = case_with("families/foot_speed.toml", {"motion.tf_free=false", "motion.tf=1.0"});
  const Model model = solver::load_case_model(c);
  MotionProblem p(c, model);
  std::mt19937 rng(9);
  const std::vector<double> x = random_point(p, rng);
  std::vector<double> g(p.num_constraints()), lo(g.size()), hi(g.size());
  p.constraints(x.data(), g.data());
  p.constraint_bounds(lo.data(), hi.data());
  std::vector<int> rows;
  for (int r = 0; r < p.num_constraints(); ++r)
    if (std::string(p.row_family(r)) == "foot_speed") rows.push_back(r);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_NEAR(g[rows[0]], speed_by_differences(p, x, "LLEG_LINK5", Vector3(0.05, 0.0, -0.1), Vector3::UnitX(), 0.6), 1e-6);
  EXPECT_NEAR(g[rows[1]],
              speed_by_differences(p, x, "LARM_LINK6", Vector3::Zero(), Vector3(0.0, 1.0, 1.0).normalized(), 0.3), 1e-6);
  EXPECT_EQ(lo[rows[0]], 0.5);
  EXPECT_EQ(hi[rows[0]], kIpoptInf);  // no max: no upper bound
  EXPECT_EQ(lo[rows[1]], -1.0);
  EXPECT_EQ(hi[rows[1]], 2.0);
}

TEST(FootSpeed, DirectionIsWrittenNormalized) {
  const Case c = load_case(data("families/foot_speed.toml"));
  const toml::array* d = c.resolved.at_path("constraints.foot_speed[1].direction").as_array();
  ASSERT_NE(d, nullptr);
  EXPECT_DOUBLE_EQ(*(*d)[0].value<double>(), 0.0);
  EXPECT_DOUBLE_EQ(*(*d)[1].value<double>(), std::sqrt(0.5));
  EXPECT_DOUBLE_EQ(*(*d)[2].value<double>(), std::sqrt(0.5));
  const Case k = load_case(data("criteria/foot_speed.toml"));
  const toml::array* dk = k.resolved.at_path("criterion.direction").as_array();
  ASSERT_NE(dk, nullptr);
  EXPECT_DOUBLE_EQ(*(*dk)[2].value<double>(), 0.3 / std::sqrt(1.09));
}

TEST(Time, ObjectiveIsTfAndItsGradientTheTfAxis) {
  const Case c = load_case(data("criteria/time.toml"));
  const Model model = solver::load_case_model(c);
  MotionProblem p(c, model);
  ASSERT_TRUE(p.tf_free());
  std::mt19937 rng(10);
  std::vector<double> x = random_point(p, rng);
  for (const double tf : {0.7, 1.3, 3.9}) {
    x.back() = tf;
    EXPECT_EQ(p.objective(x.data()), tf);
    std::vector<double> grad(x.size());
    p.objective_gradient(x.data(), grad.data());
    for (size_t i = 0; i + 1 < x.size(); ++i) ASSERT_EQ(grad[i], 0.0) << i;
    EXPECT_EQ(grad.back(), 1.0);
  }
}

struct BadKeys {
  std::string file;
  std::vector<std::string> overrides, erase;
  std::string key;  // the key the one error names
};

class FootSpeedMalformed : public ::testing::TestWithParam<BadKeys> {};

TEST_P(FootSpeedMalformed, OneInputErrorNamingTheKey) {
  const BadKeys& b = GetParam();
  try {
    const Case c = case_with(b.file, b.overrides, b.erase);
    const Model model = solver::load_case_model(c);
    MotionProblem p(c, model);  // links are resolved here
    FAIL() << b.key << ": accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), b.key) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(b.file), std::string::npos) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(
    Table, FootSpeedMalformed,
    ::testing::Values(
        BadKeys{"criteria/foot_speed.toml", {"criterion.at=1.0"}, {}, "criterion.at"},
        BadKeys{"criteria/foot_speed.toml", {"criterion.at=0.0"}, {}, "criterion.at"},
        BadKeys{"criteria/foot_speed.toml", {"criterion.at=\"late\""}, {}, "criterion.at"},
        BadKeys{"criteria/foot_speed.toml", {}, {"criterion.at"}, "criterion.at"},
        BadKeys{"criteria/foot_speed.toml", {"criterion.direction=[0.0, 0.0, 0.0]"}, {}, "criterion.direction"},
        BadKeys{"criteria/foot_speed.toml", {}, {"criterion.direction"}, "criterion.direction"},
        BadKeys{"criteria/foot_speed.toml", {"criterion.point=[0.1, 0.2]"}, {}, "criterion.point"},
        BadKeys{"criteria/foot_speed.toml", {"criterion.point=[0.1, 0.2, 1e4]"}, {}, "criterion.point"},
        BadKeys{"criteria/foot_speed.toml", {}, {"criterion.link"}, "criterion.link"},
        BadKeys{"criteria/foot_speed.toml", {"criterion.link=NO_SUCH_LINK"}, {}, "criterion.link"},
        BadKeys{"criteria/foot_speed.toml", {"criterion.link=RLEG_LINK5"}, {}, "criterion.link"},  // the support
        BadKeys{"criteria/foot_speed.toml", {"criterion.speed=1.0"}, {}, "criterion.speed"},
        BadKeys{"criteria/energy.toml", {"criterion.link=LLEG_LINK5"}, {}, "criterion.link"},  // not the energy's
        BadKeys{"criteria/time.toml", {"motion.tf_free=false"}, {}, "criterion.type"},
        BadKeys{"families/foot_speed.toml", {"constraints.foot_speed[0].max=0.1"}, {}, "constraints.foot_speed[0].max"},
        BadKeys{"families/foot_speed.toml", {}, {"constraints.foot_speed[0].min"}, "constraints.foot_speed[0].min"},
        BadKeys{"families/foot_speed.toml", {"constraints.foot_speed[0].min=1e9"}, {}, "constraints.foot_speed[0].min"},
        BadKeys{"families/foot_speed.toml", {"constraints.foot_speed[1].at=1.0"}, {}, "constraints.foot_speed[1].at"},
        BadKeys{"families/foot_speed.toml", {"constraints.foot_speed[1].direction=[0.0, 0.0, 0.0]"}, {},
                "constraints.foot_speed[1].direction"},
        BadKeys{"families/foot_speed.toml", {"constraints.foot_speed[1].link=NOPE"}, {}, "constraints.foot_speed[1].link"},
        BadKeys{"families/foot_speed.toml", {"constraints.foot_speed[0].speed=1.0"}, {}, "constraints.foot_speed[0].speed"}));

}  // namespace
}  // namespace motopt::problem
