// Case files: every malformed one gets one clear error naming the file, the line and the key.
#include <gtest/gtest.h>

#include "model/errors.hpp"
#include "problem/case.hpp"
#include "problem/motion_problem.hpp"
#include "solver/solve.hpp"

namespace motopt::problem {
namespace {

std::string data(const std::string& f) { return std::string(MOTOPT_SOURCE_DIR) + "/tests/data/cases/" + f; }

struct BadCase {
  std::string file;
  std::vector<std::string> must_contain;  // besides the file name
};

class MalformedCase : public ::testing::TestWithParam<BadCase> {};

/// Loads the case, its model and its problem (where unknown joints and links are found) and, for
/// the Ipopt option, the solve; returns the InputError message.
std::string error_of(const std::string& path) {
  try {
    const Case c = load_case(path);
    const Model m = solver::load_case_model(c);
    MotionProblem p(c, m);
    Case quick = c;
    quick.max_iter = 0;
    solver::solve(quick, m);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST_P(MalformedCase, GetsOneClearErrorNamingFileAndKey) {
  const std::string msg = error_of(data(GetParam().file));
  ASSERT_FALSE(msg.empty()) << GetParam().file << " was accepted";
  EXPECT_NE(msg.find(GetParam().file), std::string::npos) << msg;
  EXPECT_EQ(msg.find('\n'), std::string::npos) << "more than one line: " << msg;
  for (const auto& s : GetParam().must_contain) EXPECT_NE(msg.find(s), std::string::npos) << "missing '" << s << "' in: " << msg;
}

INSTANTIATE_TEST_SUITE_P(
    Table, MalformedCase,
    ::testing::Values(BadCase{"unknown_section.toml", {":4:", "frobnicate", "unknown key"}},
                      BadCase{"wrong_type.toml", {":5:", "friction.cr", "expected a number"}},
                      BadCase{"unknown_key.toml", {":5:", "friction.crr", "unknown key"}},
                      BadCase{"npj_too_small.toml", {":5:", "motion.npj", "≥ 6"}},
                      BadCase{"tf_bounds.toml", {"motion.tf_min", "tf_min ≤ tf_max"}},
                      BadCase{"negative_cr.toml", {":5:", "friction.cr", "≥ 0"}},
                      BadCase{"unknown_joint.toml", {"motion.initial_deg.RLEG_JOINT9", "unknown joint"}},
                      BadCase{"unknown_link.toml", {"constraints.position[0].link", "unknown link 'LLEG_FOOT'"}},
                      BadCase{"at_out_of_range.toml", {":6:", "constraints.position[0].at", "[0, 1]"}},
                      BadCase{"short_vector.toml", {":7:", "constraints.position[0].position", "3 numbers"}},
                      BadCase{"empty_joint_range.toml", {"RLEG_JOINT3", "empty range"}},
                      BadCase{"bad_ipopt_option.toml", {"solver.ipopt.no_such_option", "Ipopt rejects"}},
                      BadCase{"syntax_error.toml", {":4:", "TOML syntax error"}},
                      BadCase{"com_equal_same_instant.toml", {":5:", "constraints.com_equal[0].at", "two different"}},
                      BadCase{"com_equal_bad_axes.toml", {":6:", "constraints.com_equal[0].axes", "subset of"}},
                      BadCase{"missing_urdf.toml", {"robot.urdf", "no such file", "none.urdf"}},
                      BadCase{"unknown_support.toml", {"robot.support_link", "NOT_A_LINK", "is not a link"}}),
    [](const auto& info) {
      std::string n = info.param.file.substr(0, info.param.file.find('.'));
      return n;
    });

TEST(Case, OverridesSetAnyKeyByDottedPathAndRejectTypos) {
  const std::string kick = std::string(MOTOPT_SOURCE_DIR) + "/studies/kick.toml";
  const Case c = load_case(kick, {"friction.cr=12.5", "constraints.position[1].position=[0.3, 0.19, 0.22]",
                                  "constraints.com_equal[0].axes=\"xz\"", "solver.hessian=lbfgs"});
  EXPECT_DOUBLE_EQ(c.cr, 12.5);
  EXPECT_DOUBLE_EQ(c.positions[1].position.x(), 0.3);
  EXPECT_EQ(c.com_equalities[0].axes, "xz");
  EXPECT_EQ(c.hessian, "lbfgs");  // a bare word is a string
  EXPECT_THROW(load_case(kick, {"friction.crr=1"}), InputError);
  EXPECT_THROW(load_case(kick, {"constraints.position[7].at=0.5"}), InputError);
  EXPECT_THROW(load_case(kick, {"no_equals_sign"}), InputError);
}

TEST(Case, ResolvedTableParsesBackToTheSameCase) {
  const Case c = load_case(std::string(MOTOPT_SOURCE_DIR) + "/studies/kick.toml");
  const Case again = parse_case(c.resolved, "<resolved>", std::string(MOTOPT_SOURCE_DIR) + "/studies");
  std::ostringstream a, b;
  a << c.resolved, b << again.resolved;
  EXPECT_EQ(a.str(), b.str());
  EXPECT_EQ(again.positions.size(), 2u);
  EXPECT_EQ(again.orientations.size(), 2u);
  EXPECT_EQ(again.half_spaces.size(), 4u);
}

}  // namespace
}  // namespace motopt::problem
