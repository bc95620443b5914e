// Case files: every malformed one gets one clear error naming the file, the line and the key.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "model/errors.hpp"
#include "problem/case.hpp"
#include "problem/constraints/half_space.hpp"
#include "problem/constraints/orientation.hpp"
#include "problem/constraints/position.hpp"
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
    quick.solver.max_iter = 0;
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
                      BadCase{"npj_too_small.toml", {":5:", "motion.npj", "must be an integer in [6, 200], got 3"}},
                      BadCase{"tf_bounds.toml", {"motion.tf_min", "tf_min ≤ tf_max"}},
                      BadCase{"negative_cr.toml", {":5:", "friction.cr", "must be in [0, 1e+06] s/rad"}},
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
  EXPECT_DOUBLE_EQ(c.constraint<PositionsSpec>()->positions[1].position.x(), 0.3);
  EXPECT_EQ(c.constraint<PositionsSpec>()->com_equalities[0].axes, "xz");
  EXPECT_EQ(c.solver.hessian, "lbfgs");  // a bare word is a string
  EXPECT_THROW(load_case(kick, {"friction.crr=1"}), InputError);
  EXPECT_THROW(load_case(kick, {"constraints.position[7].at=0.5"}), InputError);
  EXPECT_THROW(load_case(kick, {"no_equals_sign"}), InputError);
}

// ---------------------------------------------------------------------------------------------
// Numbers checked before use, sizes bounded (issue 9): inline cases written to temp files.

namespace fs = std::filesystem;

/// A temp file holding `text`, named after the test row (so messages can be checked to name it).
std::string temp_case(const std::string& name, const std::string& text) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("motopt_case_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path p = dir / (name + ".toml");
  std::ofstream(p, std::ios::binary) << text;
  return p.string();
}

const std::string kRobot = "[robot]\nurdf = \"" + std::string(MOTOPT_SOURCE_DIR) +
                           "/robots/hrp2.urdf\"\nsupport_link = \"RLEG_LINK5\"\n";

struct BadValue {
  std::string name;    // the temp file's stem
  std::string toml;    // after [robot]
  std::string key;     // the dotted key the message must name
  std::string what;    // and what it must say
};

void PrintTo(const BadValue& b, std::ostream* os) { *os << b.name; }

class CaseValue : public ::testing::TestWithParam<BadValue> {};

TEST_P(CaseValue, IsRejectedNamingFileAndKey) {
  const BadValue& b = GetParam();
  const std::string path = temp_case(b.name, kRobot + b.toml);
  try {
    load_case(path);
    FAIL() << b.name << " was accepted";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind(path + ":", 0), 0u) << "does not start with the file: " << msg;
    EXPECT_NE(msg.find("key '" + b.key + "'"), std::string::npos) << msg;
    EXPECT_NE(msg.find(b.what), std::string::npos) << "missing '" << b.what << "' in: " << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Table, CaseValue,
    ::testing::Values(
        // 64-bit values that narrowing to int turned into valid ones (4294967303 = 2^32 + 7).
        BadValue{"npj_wraps", "[motion]\nnpj = 4294967303\n", "motion.npj", "must be an integer in [6, 200], got 4294967303"},
        BadValue{"npj_fraction", "[motion]\nnpj = 7.5\n", "motion.npj", "must be an integer in [6, 200], got 7.5"},
        BadValue{"instants_wrap", "[discretization]\nconstraint_instants = 4294967309\n",
                 "discretization.constraint_instants", "must be an integer in [2, 2001], got 4294967309"},
        BadValue{"points_too_many", "[discretization]\nintegration_points = 15000\n", "discretization.integration_points",
                 "must be an integer in [2, 10001], got 15000"},
        BadValue{"history_wraps", "[solver]\nlbfgs_history = 4294967366\n", "solver.lbfgs_history",
                 "must be an integer in [1, 1000], got 4294967366"},
        BadValue{"lbfgs_iterations_wrap", "[solver]\nlbfgs_iterations = -4294967196\n", "solver.lbfgs_iterations",
                 "must be an integer in [0, 100000], got -4294967196"},
        BadValue{"max_iter_wraps", "[solver]\nmax_iter = 4294967296000\n", "solver.max_iter",
                 "must be an integer in [0, 100000], got 4294967296000"},
        BadValue{"max_iter_too_many", "[solver]\nmax_iter = 1000000\n", "solver.max_iter", "[0, 100000]"},
        BadValue{"threads_wrap", "[solver]\nthreads = 4294967297\n", "solver.threads", "must be an integer in [1, 256]"},
        // The dense check: its rate and its number of samples over the longest motion.
        BadValue{"dense_rate_huge", "[solver]\ndense_check_rate = 1e10\n", "solver.dense_check_rate",
                 "must be in [1000, 1e+05] Hz, got 1e+10"},
        BadValue{"dense_samples", "[motion]\ntf_max = 30.0\n[solver]\ndense_check_rate = 1e5\n", "solver.dense_check_rate",
                 "3e+06 samples exceed 1e+06"},
        BadValue{"tf_max_huge", "[motion]\ntf_max = 1e6\n", "motion.tf_max", "must be ≤ 600 s"},
        BadValue{"tf_fixed_huge", "[motion]\ntf = 1e6\ntf_free = false\n", "motion.tf", "must be ≤ 600 s"},
        // Ipopt options given as numbers: finite, and integers within Ipopt's 32-bit Index.
        BadValue{"ipopt_nan", "[solver.ipopt]\nbound_push = nan\n", "solver.ipopt.bound_push", "not a finite number"},
        BadValue{"ipopt_inf_text", "[solver.ipopt]\nbound_push = \"inf\"\n", "solver.ipopt.bound_push", "not a finite number"},
        BadValue{"ipopt_int_wraps", "[solver.ipopt]\nprint_level = 4294967301\n", "solver.ipopt.print_level",
                 "must be an integer in [-2147483648, 2147483647], got 4294967301"},
        BadValue{"ipopt_max_iter", "[solver.ipopt]\nmax_iter = 4294967303\n", "solver.ipopt.max_iter",
                 "must be an integer in [0, 100000]"},
        BadValue{"ipopt_max_iter_text", "[solver.ipopt]\nmax_iter = \"4294967303\"\n", "solver.ipopt.max_iter",
                 "must be an integer in [0, 100000]"}),
    [](const auto& info) { return info.param.name; });

TEST(Case, IpoptNumbersKeepEveryDigitAndHugeNormalsNormalize) {
  const Case c = load_case(temp_case("digits", kRobot + R"(
[[constraints.half_space]]
link = "LARM_LINK6"
normal = [1e200, 0.0, 0.0]
point = [0.0, 0.25, 0.0]
[solver.ipopt]
mu_init = 0.123456789
bound_push = 1e-10
)"));
  EXPECT_EQ(c.solver.ipopt_options.at("mu_init"), "0.123456789");  // was "0.123457"
  EXPECT_EQ(std::stod(c.solver.ipopt_options.at("bound_push")), 1e-10);
  ASSERT_EQ(c.constraint<HalfSpacesSpec>()->half_spaces.size(), 1u);
  EXPECT_EQ(c.constraint<HalfSpacesSpec>()->half_spaces[0].normal, Vector3::UnitX());  // Eigen's norm() overflowed to inf: a zero normal
}

TEST(Case, AFileThatIsADirectoryMissingOrEmptyIsOneErrorNamingIt) {
  const fs::path dir = fs::path(temp_case("placeholder", "x = 1\n")).parent_path() / "a_directory.toml";
  fs::create_directories(dir);
  const std::string empty = temp_case("empty", "");
  const std::string comments = temp_case("only_comments", "# nothing\n\n");
  for (const auto& [path, what] : std::vector<std::pair<std::string, std::string>>{
           {dir.string(), "is a directory"},
           {(dir.parent_path() / "no_such_case.toml").string(), "no such file"},
           {empty, "empty file"},
           {comments, "empty file"}}) {
    try {
      load_case(path);
      ADD_FAILURE() << path << " was accepted";
    } catch (const InputError& e) {
      const std::string msg = e.what();
      EXPECT_EQ(msg.rfind(path + ":", 0), 0u) << msg;
      EXPECT_NE(msg.find(what), std::string::npos) << msg;
      EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    }
  }
}

// --set KEY=VALUE: the key is parsed strictly and the value is TOML (or a bare word, a string);
// every error names the override.
class CaseOverride : public ::testing::TestWithParam<std::pair<std::string, std::string>> {};

TEST_P(CaseOverride, IsRejectedNamingTheOverride) {
  const auto& [assignment, what] = GetParam();
  try {
    load_case(std::string(MOTOPT_SOURCE_DIR) + "/studies/kick.toml", {assignment});
    FAIL() << "--set '" << assignment << "' was accepted";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind("--set '" + assignment + "': ", 0), 0u) << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << "missing '" << what << "' in: " << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Table, CaseOverride,
    ::testing::Values(
        std::pair<std::string, std::string>{"constraints.position[1junk].at=0.5", "non-negative decimal integer, got [1junk]"},
        std::pair<std::string, std::string>{"constraints.position[ 1].at=0.5", "non-negative decimal integer, got [ 1]"},
        std::pair<std::string, std::string>{"constraints.position[-1].at=0.5", "non-negative decimal integer, got [-1]"},
        std::pair<std::string, std::string>{"constraints.position[].at=0.5", "got []"},
        std::pair<std::string, std::string>{"constraints.position[1.at=0.5", "'[' without ']'"},
        std::pair<std::string, std::string>{"constraints.position[99999999999999999999].at=0.5", "too large"},
        std::pair<std::string, std::string>{"constraints.position[1][0].at=0.5", "unexpected '['"},
        std::pair<std::string, std::string>{"a]1[=1", "unexpected ']'"},
        std::pair<std::string, std::string>{"motion.npj.=7", "ends with '.'"},
        std::pair<std::string, std::string>{".motion.npj=7", "empty name at position 1"},
        std::pair<std::string, std::string>{"motion..npj=7", "empty name at position 8"},
        std::pair<std::string, std::string>{"motion.n pj=7", "character 32 is not allowed"},
        std::pair<std::string, std::string>{"motion.npj =7", "character 32 is not allowed"},
        std::pair<std::string, std::string>{"motion.npj\t=7", "character 9 is not allowed"},
        std::pair<std::string, std::string>{"=5", "empty key"},
        std::pair<std::string, std::string>{"motion.npj", "expected KEY=VALUE"},
        std::pair<std::string, std::string>{"", "expected KEY=VALUE"},
        std::pair<std::string, std::string>{"friction.cr=", "empty value"},
        std::pair<std::string, std::string>{"friction.cr=nan", "not a finite number"},
        std::pair<std::string, std::string>{"friction.cr=-inf", "not a finite number"},
        std::pair<std::string, std::string>{"friction.cr=1e999", "not a finite number"},
        std::pair<std::string, std::string>{"friction.cr=Infinity", "not a finite number"},
        std::pair<std::string, std::string>{"constraints.position[1].position=[0.3, nan, 0.2]", "not a finite number"},
        std::pair<std::string, std::string>{"friction.cr=1junk", "not a TOML value"},
        std::pair<std::string, std::string>{"constraints.position[1].position=[0.3, 0.2", "not a TOML value"},
        std::pair<std::string, std::string>{"motion.npj=4294967303", "must be an integer in [6, 200], got 4294967303"},
        std::pair<std::string, std::string>{"friction.crr=1", "unknown key"}),
    [](const auto& info) { return "override" + std::to_string(info.index); });

TEST(Case, OverridesTakeTomlValuesAndBareWordsAsStrings) {
  const std::string kick = std::string(MOTOPT_SOURCE_DIR) + "/studies/kick.toml";
  const Case c = load_case(kick, {"solver.hessian=lbfgs-then-exact", "robot.support_link=RLEG_LINK5",
                                  "motion.npj=11", "friction.cr=2e1", "solver.ipopt.linear_solver=mumps"});
  EXPECT_EQ(c.solver.hessian, "lbfgs-then-exact");
  EXPECT_EQ(c.support_link, "RLEG_LINK5");
  EXPECT_EQ(c.npj, 11);
  EXPECT_EQ(c.cr, 20.0);
  EXPECT_EQ(c.solver.ipopt_options.at("linear_solver"), "mumps");
  // A value of the wrong type is then the case parser's error, naming the file and key.
  try {
    load_case(kick, {"motion.npj=many"});
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("key 'motion.npj': expected an integer"), std::string::npos) << e.what();
  }
}

TEST(Case, ResolvedTableParsesBackToTheSameCase) {
  const Case c = load_case(std::string(MOTOPT_SOURCE_DIR) + "/studies/kick.toml");
  const Case again = parse_case(c.resolved, "<resolved>", std::string(MOTOPT_SOURCE_DIR) + "/studies");
  std::ostringstream a, b;
  a << c.resolved, b << again.resolved;
  EXPECT_EQ(a.str(), b.str());
  EXPECT_EQ(again.constraint<PositionsSpec>()->positions.size(), 2u);
  EXPECT_EQ(again.constraint<OrientationsSpec>()->orientations.size(), 2u);
  EXPECT_EQ(again.constraint<HalfSpacesSpec>()->half_spaces.size(), 4u);
}

}  // namespace
}  // namespace motopt::problem
