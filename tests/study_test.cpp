// Study files (src/study/study.cpp): axes (list, range, linspace, logspace), the Cartesian product
// and its order, zipped fields, several grids, `set`, content hashes that do not depend on where
// the robot files were found, resolved cases that read back, and one clear InputError for every
// malformed study (tests/data/studies/*.toml).
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "model/errors.hpp"
#include "problem/case.hpp"
#include "study/study.hpp"

namespace motopt::study {
namespace {

namespace fs = std::filesystem;

const std::string kSource = MOTOPT_SOURCE_DIR;
const std::string kKick = kSource + "/studies/kick.toml";
const std::string kStudies = kSource + "/tests/data/studies/";

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_file(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
  ASSERT_TRUE(out.good()) << p;
}

/// A fresh directory per test, removed afterwards unless the test failed.
class StudyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    static int counter = 0;
    dir_ = fs::path(::testing::TempDir()) /
           ("motopt_study_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }

  /// Writes a study file into the test's directory; `body` follows a base line naming kick.toml by
  /// its absolute path.
  std::string study(const std::string& body, const std::string& name = "s.toml") {
    const fs::path p = dir_ / name;
    write_file(p, "base = \"" + kKick + "\"\n" + body);
    return p.string();
  }

  fs::path dir_;
};

Study load(const std::string& path) {
  try {
    return load_study(path);
  } catch (const std::exception& e) {
    ADD_FAILURE() << "load_study(" << path << ") threw: " << e.what();
    return {};
  }
}

problem::Case case_of(const StudyCase& c) { return parse_case_text(c.case_toml, "case " + std::to_string(c.index)); }

/// The value of a dotted key in a case's resolved TOML.
toml::node_view<const toml::node> value_at(const toml::table& t, const std::string& dotted) {
  return t.at_path(dotted);
}

// ---------------------------------------------------------------------------------------------
// axes

TEST_F(StudyTest, ACaseFileIsAStudyOfOneCaseItself) {
  const Study s = load(kKick);
  ASSERT_EQ(s.cases.size(), 1u);
  EXPECT_EQ(s.name, "kick");
  EXPECT_EQ(case_of(s.cases[0]).npj, problem::load_case(kKick).npj);
}

TEST_F(StudyTest, ListAxisGivesItsValuesInFileOrder) {
  const Study s = load(study(R"(
[[grid]]
name = "cr"
[grid.axes]
"friction.cr" = [20.0, 5, 1000.0, 0.5]
)"));
  ASSERT_EQ(s.cases.size(), 4u);
  const std::vector<double> want = {20.0, 5.0, 1000.0, 0.5};
  for (size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(case_of(s.cases[i]).cr, want[i]) << i;
    ASSERT_EQ(s.cases[i].fields.size(), 1u);
    EXPECT_EQ(s.cases[i].fields[0].first, "friction.cr");
  }
  EXPECT_EQ(s.cases[1].fields[0].second, "5");  // as written in the study
  EXPECT_EQ(s.swept_fields, std::vector<std::string>{"friction.cr"});
}

TEST_F(StudyTest, IntegerRangeStaysIntegerAndIncludesItsStop) {
  const Study s = load(study(R"(
[[grid]]
name = "npj"
[grid.axes]
"motion.npj" = { range = [7, 13, 2] }
)"));
  ASSERT_EQ(s.cases.size(), 4u);
  const std::vector<int> want = {7, 9, 11, 13};
  for (size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(s.cases[i].fields[0].second, std::to_string(want[i])) << "an integer prints without '.0'";
    const toml::table t = toml::parse(s.cases[i].case_toml);
    EXPECT_TRUE(value_at(t, "motion.npj").is_integer()) << s.cases[i].case_toml;
    EXPECT_EQ(value_at(t, "motion.npj").value_or(int64_t{-1}), want[i]);
    EXPECT_EQ(case_of(s.cases[i]).npj, want[i]);
  }
}

TEST_F(StudyTest, RangeStopsBeforeAStopItDoesNotReachAndCanGoDown) {
  const Study up = load(study(R"(
[[grid]]
name = "npj"
[grid.axes]
"motion.npj" = { range = [7, 12, 2] }
)", "up.toml"));
  ASSERT_EQ(up.cases.size(), 3u);  // 7, 9, 11: 13 is past the stop
  EXPECT_EQ(case_of(up.cases[2]).npj, 11);
  const Study down = load(study(R"(
[[grid]]
name = "npj"
[grid.axes]
"motion.npj" = { range = [13, 7, -3] }
)", "down.toml"));
  ASSERT_EQ(down.cases.size(), 3u);
  EXPECT_EQ(case_of(down.cases[0]).npj, 13);
  EXPECT_EQ(case_of(down.cases[1]).npj, 10);
  EXPECT_EQ(case_of(down.cases[2]).npj, 7);
}

TEST_F(StudyTest, FloatRangeGivesFloatsAndIncludesAStopReachedUpToRounding) {
  const Study s = load(study(R"(
[[grid]]
name = "ud"
[grid.axes]
"friction.ud_scale" = { range = [0.1, 0.5, 0.1] }
"friction.cr" = { range = [10.0, 20.0, 5.0] }
)"));
  // (0.5 − 0.1) / 0.1 is 4.000000000000001 and the float cr range is 10, 15, 20.
  ASSERT_EQ(s.cases.size(), 5u * 3u);
  for (size_t i = 0; i < s.cases.size(); ++i) {
    const problem::Case c = case_of(s.cases[i]);
    EXPECT_EQ(c.cr, 10.0 + 5.0 * static_cast<double>(i % 3)) << i;  // axes in file order: ud_scale, then cr fastest
    EXPECT_NEAR(c.ud_scale, 0.1 * static_cast<double>(i / 3 + 1), 1e-12) << i;
    const toml::table t = toml::parse(s.cases[i].case_toml);
    EXPECT_TRUE(value_at(t, "friction.cr").is_floating_point());
  }
  EXPECT_EQ(s.cases[0].fields[0].first, "friction.ud_scale");
  EXPECT_EQ(s.cases[0].fields[1].first, "friction.cr");
  EXPECT_EQ(s.cases[0].fields[1].second, "10.0");
  EXPECT_EQ(case_of(s.cases[12]).ud_scale, 0.5);  // the stop as written
}

// BUG (src/study/study.cpp:73, axis_values): a float range computes start + i·step, so its inclusive
// stop is not the stop written in the study: { range = [0.1, 0.3, 0.1] } ends at 0.30000000000000004,
// and `WHERE "friction.ud_scale" = 0.3` finds nothing. Enable when the last value is snapped to stop.
TEST_F(StudyTest, FloatRangeEndsExactlyAtItsStop) {
  const Study s = load(study(R"(
[[grid]]
name = "ud"
[grid.axes]
"friction.ud_scale" = { range = [0.1, 0.3, 0.1] }
)"));
  ASSERT_EQ(s.cases.size(), 3u);
  EXPECT_EQ(case_of(s.cases[2]).ud_scale, 0.3) << std::setprecision(17) << case_of(s.cases[2]).ud_scale;
}

TEST_F(StudyTest, LinspaceGivesEvenlySpacedValuesFromStartToStop) {
  const Study s = load(study(R"(
[[grid]]
name = "ud"
[grid.axes]
"friction.ud_scale" = { linspace = [0.0, 1.0, 5] }
)"));
  ASSERT_EQ(s.cases.size(), 5u);
  const std::vector<double> want = {0.0, 0.25, 0.5, 0.75, 1.0};
  for (size_t i = 0; i < want.size(); ++i) EXPECT_EQ(case_of(s.cases[i]).ud_scale, want[i]) << i;

  const Study one = load(study(R"(
[[grid]]
name = "ud"
[grid.axes]
"friction.ud_scale" = { linspace = [0.3, 0.7, 1] }
)", "one.toml"));
  ASSERT_EQ(one.cases.size(), 1u);
  EXPECT_EQ(case_of(one.cases[0]).ud_scale, 0.3);
}

// BUG (src/study/study.cpp:84, axis_values): linspace computes a + f·(b − a), which at f = 1 is not
// always b: { linspace = [0.2, 0.9, 3] } ends at 0.8999999999999999, not 0.9 (numpy.linspace gives
// 0.9). Enable when the last value is the stop itself (or a·(1 − f) + b·f is used).
TEST_F(StudyTest, LinspaceEndsExactlyAtItsStop) {
  const Study s = load(study(R"(
[[grid]]
name = "ud"
[grid.axes]
"friction.ud_scale" = { linspace = [0.2, 0.9, 3] }
)"));
  ASSERT_EQ(s.cases.size(), 3u);
  EXPECT_EQ(case_of(s.cases[0]).ud_scale, 0.2);
  EXPECT_EQ(case_of(s.cases[2]).ud_scale, 0.9) << std::setprecision(17) << case_of(s.cases[2]).ud_scale;
}

TEST_F(StudyTest, LogspaceGivesPowersOfTenFromStartToStop) {
  const Study s = load(study(R"(
[[grid]]
name = "cr"
[grid.axes]
"friction.cr" = { logspace = [1.0, 3.0, 5] }
)"));
  ASSERT_EQ(s.cases.size(), 5u);
  const std::vector<double> want = {10.0, std::pow(10.0, 1.5), 100.0, std::pow(10.0, 2.5), 1000.0};
  for (size_t i = 0; i < want.size(); ++i) EXPECT_DOUBLE_EQ(case_of(s.cases[i]).cr, want[i]) << i;
  EXPECT_EQ(case_of(s.cases[0]).cr, 10.0);
  EXPECT_EQ(case_of(s.cases[4]).cr, 1000.0);
}

// ---------------------------------------------------------------------------------------------
// products, zips, grids, set

TEST_F(StudyTest, CartesianProductHasEveryCombinationWithTheLastAxisFastest) {
  // Keys in alphabetical order, so that file order and key order agree (see the disabled test below).
  const Study s = load(study(R"(
[[grid]]
name = "g"
[grid.axes]
"friction.cr" = [10.0, 20.0, 30.0]
"friction.ud_scale" = [0.5, 1.0]
"motion.npj" = [7, 8]
)"));
  ASSERT_EQ(s.cases.size(), 3u * 2u * 2u);
  std::set<std::tuple<double, double, int>> seen;
  for (size_t i = 0; i < s.cases.size(); ++i) {
    const StudyCase& sc = s.cases[i];
    EXPECT_EQ(sc.index, static_cast<int>(i));
    EXPECT_EQ(sc.grid, "g");
    const int a = static_cast<int>(i / 4), b = static_cast<int>(i / 2 % 2), c = static_cast<int>(i % 2);
    EXPECT_EQ(sc.position, (std::vector<double>{a / 2.0, b * 1.0, c * 1.0})) << i;  // each axis by its values' range
    const problem::Case pc = case_of(sc);
    EXPECT_EQ(pc.cr, 10.0 * (a + 1)) << i;
    EXPECT_EQ(pc.ud_scale, b == 0 ? 0.5 : 1.0) << i;
    EXPECT_EQ(pc.npj, 7 + c) << i;
    seen.insert({pc.cr, pc.ud_scale, pc.npj});
    ASSERT_EQ(sc.fields.size(), 3u);
    EXPECT_EQ(sc.fields[0].first, "friction.cr");
    EXPECT_EQ(sc.fields[2].first, "motion.npj");
  }
  EXPECT_EQ(seen.size(), s.cases.size());
  EXPECT_EQ(s.swept_fields, (std::vector<std::string>{"friction.cr", "friction.ud_scale", "motion.npj"}));
}

// BUG (src/study/study.cpp:210, load_study "for (… : *at)"): toml++ tables are sorted by key, so the
// axes of [grid.axes] are taken in alphabetical order, not in the order the study file lists them, and
// "last axis fastest" means the alphabetically last key. studies/ci-small.toml lists friction.cr
// first, yet `motopt plan` varies friction.cr fastest. swept_fields ("in first-seen order") is
// alphabetical too. Enable when the axes keep the file order (e.g. sort the keys by
// node.source().begin).
TEST_F(StudyTest, AxesKeepTheOrderOfTheStudyFile) {
  const Study s = load(study(R"(
[[grid]]
name = "g"
[grid.axes]
"motion.npj" = [7, 8]
"friction.cr" = [10.0, 20.0, 30.0]
)"));
  ASSERT_EQ(s.cases.size(), 6u);
  EXPECT_EQ(s.swept_fields, (std::vector<std::string>{"motion.npj", "friction.cr"}));
  for (size_t i = 0; i < s.cases.size(); ++i) {
    const problem::Case pc = case_of(s.cases[i]);
    EXPECT_EQ(pc.npj, 7 + static_cast<int>(i / 3)) << i;     // first axis slowest
    EXPECT_EQ(pc.cr, 10.0 * static_cast<double>(i % 3 + 1)) << i;  // last axis fastest
  }
}

TEST_F(StudyTest, ZipVariesItsFieldsTogetherAsOneAxisAfterTheOthers) {
  const Study s = load(study(R"(
[[grid]]
name = "disc"
[grid.axes]
"friction.cr" = [20.0, 50.0]
[[grid.zip]]
"discretization.constraint_instants" = [7, 13, 25]
"discretization.integration_points" = [31, 61, 121]
)"));
  ASSERT_EQ(s.cases.size(), 2u * 3u);  // not 2 × 3 × 3
  const std::vector<std::pair<int, int>> pairs = {{7, 31}, {13, 61}, {25, 121}};
  for (size_t i = 0; i < s.cases.size(); ++i) {
    const problem::Case pc = case_of(s.cases[i]);
    EXPECT_EQ(pc.cr, i < 3 ? 20.0 : 50.0) << i;
    EXPECT_EQ(pc.constraint_instants, pairs[i % 3].first) << i;
    EXPECT_EQ(pc.integration_points, pairs[i % 3].second) << i;
    EXPECT_EQ(s.cases[i].position, (std::vector<double>{static_cast<double>(i / 3), static_cast<double>(i % 3) / 2.0}));
  }
  EXPECT_EQ(s.swept_fields.size(), 3u);
}

TEST_F(StudyTest, SeveralNamedGridsConcatenateInFileOrder) {
  const Study s = load(study(R"(
[[grid]]
name = "zeta"
[grid.axes]
"friction.cr" = [20.0, 50.0]

[[grid]]
name = "alpha"
[grid.axes]
"friction.ud_scale" = [0.0, 0.5, 1.0]
)"));
  ASSERT_EQ(s.cases.size(), 5u);
  for (size_t i = 0; i < s.cases.size(); ++i) {
    EXPECT_EQ(s.cases[i].index, static_cast<int>(i));
    EXPECT_EQ(s.cases[i].grid, i < 2 ? "zeta" : "alpha") << i;
  }
  EXPECT_EQ(case_of(s.cases[1]).cr, 50.0);
  EXPECT_EQ(case_of(s.cases[1]).ud_scale, 1.0);   // kick.toml's value: grid zeta does not sweep it
  EXPECT_EQ(case_of(s.cases[3]).ud_scale, 0.5);
  EXPECT_EQ(case_of(s.cases[3]).cr, 50.0);        // kick.toml's value
  EXPECT_EQ(s.cases[3].position, std::vector<double>{0.5});
  EXPECT_EQ(s.swept_fields, (std::vector<std::string>{"friction.cr", "friction.ud_scale"}));
}

TEST_F(StudyTest, NoGridIsTheBaseCaseAlone) {
  const Study s = load(study("name = \"alone\"\ndescription = \"just the base\"\n"));
  ASSERT_EQ(s.cases.size(), 1u);
  EXPECT_EQ(s.name, "alone");
  EXPECT_EQ(s.description, "just the base");
  EXPECT_TRUE(s.cases[0].fields.empty());
  EXPECT_EQ(case_of(s.cases[0]).npj, 9);  // kick.toml
  const Study unnamed = load(study("", "my_study.toml"));
  EXPECT_EQ(unnamed.name, "my_study");  // default: the file stem
}

TEST_F(StudyTest, SetAppliesToEveryCaseAndAnAxisOverridesIt) {
  const Study s = load(study(R"(
set = { "motion.npj" = 7, "friction.ud_scale" = 0.5, "friction.cr" = 10.0 }
[[grid]]
name = "a"
[grid.axes]
"friction.cr" = [20.0, 30.0]

[[grid]]
name = "b"
[grid.axes]
"discretization.constraint_instants" = [7, 9]
)"));
  ASSERT_EQ(s.cases.size(), 4u);
  for (const StudyCase& sc : s.cases) {
    const problem::Case pc = case_of(sc);
    EXPECT_EQ(pc.npj, 7) << sc.index;
    EXPECT_EQ(pc.ud_scale, 0.5) << sc.index;
  }
  EXPECT_EQ(case_of(s.cases[0]).cr, 20.0);
  EXPECT_EQ(case_of(s.cases[1]).cr, 30.0);
  EXPECT_EQ(case_of(s.cases[2]).cr, 10.0);  // grid b does not sweep cr: the set value
  EXPECT_EQ(case_of(s.cases[3]).constraint_instants, 9);
}

// ---------------------------------------------------------------------------------------------
// hashes

TEST_F(StudyTest, IdenticalCasesHashEquallyAndAChangedValueHashesDifferently) {
  // kick.toml has cr = 50.0: the base, cr = 50 (an integer) and cr = 50.0 are one case.
  const Study s = load(study(R"(
[[grid]]
name = "float"
[grid.axes]
"friction.cr" = [50.0, 50.000001, 20.0]

[[grid]]
name = "integer"
[grid.axes]
"friction.cr" = [50]

[[grid]]
name = "base"
)"));
  ASSERT_EQ(s.cases.size(), 5u);
  for (const StudyCase& sc : s.cases) {
    EXPECT_EQ(sc.hash.size(), 32u);
    EXPECT_EQ(sc.hash.find_first_not_of("0123456789abcdef"), std::string::npos) << sc.hash;
  }
  EXPECT_EQ(s.cases[0].hash, s.cases[3].hash);
  EXPECT_EQ(s.cases[0].hash, s.cases[4].hash);
  EXPECT_EQ(s.cases[0].case_toml, s.cases[4].case_toml);
  EXPECT_NE(s.cases[0].hash, s.cases[1].hash);
  EXPECT_NE(s.cases[0].hash, s.cases[2].hash);
  EXPECT_NE(s.cases[1].hash, s.cases[2].hash);

  // The same study loaded twice hashes the same.
  const Study again = load(study(slurp(dir_ / "s.toml").substr(slurp(dir_ / "s.toml").find('\n') + 1), "again.toml"));
  ASSERT_EQ(again.cases.size(), s.cases.size());
  for (size_t i = 0; i < s.cases.size(); ++i) EXPECT_EQ(again.cases[i].hash, s.cases[i].hash) << i;
}

TEST_F(StudyTest, ThreadCountIsNotPartOfTheHashButStaysInTheCase) {
  // solver.threads changes no result: a sweep over it is one case (plan counts it once); a
  // changed friction.cr is another case.
  const Study s = load(study(R"(
[[grid]]
name = "threads"
[grid.axes]
"solver.threads" = [1, 2, 7]

[[grid]]
name = "cr"
[grid.axes]
"friction.cr" = [20.0]
)"));
  ASSERT_EQ(s.cases.size(), 4u);
  EXPECT_EQ(s.cases[0].hash, s.cases[1].hash);
  EXPECT_EQ(s.cases[0].hash, s.cases[2].hash);
  EXPECT_NE(s.cases[0].hash, s.cases[3].hash);
  EXPECT_EQ(case_of(s.cases[1]).solver.threads, 2);  // kept in the resolved case
  EXPECT_EQ(case_of(s.cases[2]).solver.threads, 7);
  std::set<std::string> distinct;
  for (const auto& c : s.cases) distinct.insert(c.hash);
  EXPECT_EQ(distinct.size(), 2u);
  // The same through case_hash directly.
  problem::Case a = case_of(s.cases[0]), b = a;
  b.resolved["solver"].as_table()->insert_or_assign("threads", 16);
  EXPECT_EQ(case_hash(a), case_hash(b));
  b.resolved["friction"].as_table()->insert_or_assign("cr", 21.0);
  EXPECT_NE(case_hash(a), case_hash(b));
}

TEST_F(StudyTest, AxisAtMaxCasesIsAcceptedAndOneMoreIsNot) {
  const Study ok = load(study("max_cases = 3\n[[grid]]\nname = \"cr\"\n[grid.axes]\n\"friction.cr\" = { linspace = [1.0, 3.0, 3] }\n", "ok.toml"));
  EXPECT_EQ(ok.cases.size(), 3u);
  const std::string p = study("max_cases = 3\n[[grid]]\nname = \"cr\"\n[grid.axes]\n\"friction.cr\" = { range = [1.0, 4.0, 1.0] }\n", "four.toml");
  try {
    load_study(p);
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("4 values exceed max_cases = 3"), std::string::npos) << e.what();
  }
}

TEST_F(StudyTest, CiSmallHasFourDistinctCases) {
  const Study s = load("studies/ci-small.toml");
  ASSERT_EQ(s.cases.size(), 4u);
  std::set<std::string> hashes;
  for (const auto& c : s.cases) hashes.insert(c.hash);
  EXPECT_EQ(hashes.size(), 4u);
}

TEST_F(StudyTest, HashDoesNotDependOnThePathToTheRobotFiles) {
  const std::string grid = R"(
set = { "motion.npj" = 7 }
[[grid]]
name = "cr"
[grid.axes]
"friction.cr" = [20.0, 50.0]
)";
  std::string kick = slurp(kKick);
  const std::string rel = "urdf = \"../robots/hrp2.urdf\"";
  ASSERT_NE(kick.find(rel), std::string::npos) << "studies/kick.toml changed: update this test";

  // 1. The repository's kick.toml (robot at ../robots/hrp2.urdf relative to it), named absolutely.
  const Study a = load(study(grid, "a.toml"));
  // 2. A copy of kick.toml elsewhere naming the robot by its absolute path.
  fs::create_directories(dir_ / "abs");
  std::string kick_abs = kick;
  kick_abs.replace(kick_abs.find(rel), rel.size(), "urdf = \"" + kSource + "/robots/hrp2.urdf\"");
  write_file(dir_ / "abs" / "kick.toml", kick_abs);
  write_file(dir_ / "abs" / "s.toml", "base = \"kick.toml\"\n" + grid);
  const Study b = load((dir_ / "abs" / "s.toml").string());
  // 3. Copies of the robot files (URDF and its actuator sidecar) at another relative path.
  fs::create_directories(dir_ / "copy" / "cases");
  fs::create_directories(dir_ / "copy" / "my_robots");
  for (const char* f : {"hrp2.urdf", "hrp2.actuators.toml"})
    fs::copy_file(kSource + "/robots/" + f, dir_ / "copy" / "my_robots" / f);
  std::string kick_copy = kick;
  kick_copy.replace(kick_copy.find(rel), rel.size(), "urdf = \"../my_robots/hrp2.urdf\"");
  write_file(dir_ / "copy" / "cases" / "kick.toml", kick_copy);
  write_file(dir_ / "copy" / "s.toml", "base = \"cases/kick.toml\"\n" + grid);
  const Study c = load((dir_ / "copy" / "s.toml").string());
  // 4. An inline [base] table (kick.toml's tables under base.) naming the robot absolutely.
  {
    std::string tables;
    std::istringstream in(kick_abs.substr(kick_abs.find("[robot]")));
    for (std::string line; std::getline(in, line);) {
      if (line.rfind("[[", 0) == 0) line = "[[base." + line.substr(2);
      else if (line.rfind("[", 0) == 0) line = "[base." + line.substr(1);
      tables += line + "\n";
    }
    write_file(dir_ / "inline.toml", grid + tables);  // set and [[grid]] first, then [base.*]
  }
  const Study d = load((dir_ / "inline.toml").string());

  ASSERT_EQ(a.cases.size(), 2u);
  for (const Study* other : {&b, &c, &d}) {
    ASSERT_EQ(other->cases.size(), 2u);
    for (size_t i = 0; i < 2; ++i) EXPECT_EQ(other->cases[i].hash, a.cases[i].hash) << i;
  }
  EXPECT_NE(a.cases[0].hash, a.cases[1].hash);
  // The resolved cases name the robot absolutely, each where it was found.
  EXPECT_EQ(case_of(a.cases[0]).urdf, kSource + "/robots/hrp2.urdf");
  EXPECT_EQ(case_of(c.cases[0]).urdf, (dir_ / "copy" / "my_robots" / "hrp2.urdf").lexically_normal().string());

  // Control: the hash follows the robot's contents. One byte more in the copied URDF, or no
  // actuator sidecar next to it, is another case.
  {
    std::ofstream(dir_ / "copy" / "my_robots" / "hrp2.urdf", std::ios::app) << "\n";
  }
  const Study changed = load((dir_ / "copy" / "s.toml").string());
  ASSERT_EQ(changed.cases.size(), 2u);
  EXPECT_NE(changed.cases[0].hash, a.cases[0].hash);
  fs::copy_file(kSource + "/robots/hrp2.urdf", dir_ / "copy" / "my_robots" / "hrp2.urdf",
                fs::copy_options::overwrite_existing);
  fs::remove(dir_ / "copy" / "my_robots" / "hrp2.actuators.toml");
  const Study no_actuators = load((dir_ / "copy" / "s.toml").string());
  ASSERT_EQ(no_actuators.cases.size(), 2u);
  EXPECT_NE(no_actuators.cases[0].hash, a.cases[0].hash);
}

TEST_F(StudyTest, HashDoesNotDependOnHowTheStudyFileIsNamed) {
  const Study rel = load("studies/ci-small.toml");  // tests run in the source directory
  const Study abs = load(kSource + "/studies/ci-small.toml");
  const Study dotted = load(kSource + "/tests/../studies/./ci-small.toml");
  ASSERT_EQ(rel.cases.size(), 4u);
  ASSERT_EQ(abs.cases.size(), 4u);
  ASSERT_EQ(dotted.cases.size(), 4u);
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(rel.cases[i].hash, abs.cases[i].hash);
    EXPECT_EQ(rel.cases[i].hash, dotted.cases[i].hash);
    EXPECT_EQ(rel.cases[i].case_toml, abs.cases[i].case_toml);
  }
}

// BUG (src/study/study.cpp:167-171 and 177/263, load_study): only the base's robot paths are made
// absolute. A robot.urdf given in `set` or in an axis stays relative and is read relative to the
// current directory, not the study file: load_study throws "my_robots/hrp2.urdf: cannot open (needed
// for the case hash)" here; when the path happens to exist under the current directory, that other
// file is hashed, and the stored case keeps the relative path, which the worker (running in the temp
// directory) cannot open: "worker exited with status 3 without a result: motopt worker:
// robots/hrp2.urdf: cannot open URDF file". Enable when `set` and axis values of robot.urdf /
// robot.actuators resolve against the study file's directory.
TEST_F(StudyTest, RobotPathInSetOrAxisIsRelativeToTheStudyFile) {
  // my_robots/ exists next to the study only, not in the current directory.
  fs::create_directories(dir_ / "my_robots");
  for (const char* f : {"hrp2.urdf", "hrp2.actuators.toml"})
    fs::copy_file(kSource + "/robots/" + f, dir_ / "my_robots" / f);
  ASSERT_FALSE(fs::exists("my_robots"));
  const std::string want = (dir_ / "my_robots" / "hrp2.urdf").lexically_normal().string();
  const Study base = load(study("", "base.toml"));
  const Study set = load(study("set = { \"robot.urdf\" = \"my_robots/hrp2.urdf\" }\n", "set.toml"));
  const Study axis =
      load(study("[[grid]]\nname = \"r\"\n[grid.axes]\n\"robot.urdf\" = [\"my_robots/hrp2.urdf\"]\n", "axis.toml"));
  ASSERT_EQ(set.cases.size(), 1u);
  ASSERT_EQ(axis.cases.size(), 1u);
  EXPECT_EQ(case_of(set.cases[0]).urdf, want);
  EXPECT_EQ(case_of(axis.cases[0]).urdf, want);
  EXPECT_EQ(set.cases[0].hash, base.cases[0].hash);  // same contents as robots/hrp2.urdf
  EXPECT_EQ(axis.cases[0].hash, base.cases[0].hash);
}

// ---------------------------------------------------------------------------------------------
// resolved cases

/// The stored case reads back to itself: same text, same hash, absolute existing robot path, and
/// the swept fields hold the values the grid gave them.
void expect_round_trip(const Study& s) {
  for (const StudyCase& sc : s.cases) {
    SCOPED_TRACE(s.name + " #" + std::to_string(sc.index));
    problem::Case pc;
    ASSERT_NO_THROW(pc = parse_case_text(sc.case_toml, "stored")) << sc.case_toml;
    std::ostringstream again;
    again << pc.resolved;
    EXPECT_EQ(again.str(), sc.case_toml);
    EXPECT_EQ(case_hash(pc), sc.hash);
    EXPECT_TRUE(fs::path(pc.urdf).is_absolute()) << pc.urdf;
    EXPECT_TRUE(fs::exists(pc.urdf)) << pc.urdf;
    const toml::table t = toml::parse(sc.case_toml);
    for (const auto& [key, text] : sc.fields) {
      const toml::table f = toml::parse("v = " + text);
      ASSERT_TRUE(value_at(t, key)) << key;
      // The field's value as the grid set it is what the case holds (up to int → float).
      const double stored = value_at(t, key).value_or(NAN), given = f["v"].value_or(NAN);
      EXPECT_EQ(stored, given) << key << " = " << text;
    }
  }
}

TEST_F(StudyTest, ResolvedCaseTomlRoundTripsThroughParseCaseText) {
  const Study ci = load("studies/ci-small.toml");
  ASSERT_EQ(ci.cases.size(), 4u);
  expect_round_trip(ci);
  // Values that are not round in decimal.
  const Study odd = load(study(R"(
set = { "motion.tf" = 1.2345678901234567, "contact.mu" = 0.123456789 }
[[grid]]
name = "odd"
[grid.axes]
"friction.cr" = { logspace = [0.1, 2.9, 3] }
"friction.uv" = { linspace = [0.0, 0.3, 4] }
)"));
  ASSERT_EQ(odd.cases.size(), 12u);
  expect_round_trip(odd);
}

// BUG (src/problem/case.cpp:88, to_table): an orientation target is stored as rpy_deg recomputed from
// the rotation matrix (eulerAngles), which is not a fixed point: rpy_deg = [10, -20, 30] is stored as
// [9.9999999999999964, -19.999999999999996, 29.999999999999996], and reading that back stores
// 9.9999999999999929. So the case the worker solves (parsed from case_toml) is not the case that was
// hashed, and case_hash(parse_case_text(case_toml)) != the stored hash. Enable when the resolved table
// keeps the rpy_deg as given (or the round trip is otherwise exact).
TEST_F(StudyTest, RotatedOrientationTargetRoundTripsThroughParseCaseText) {
  const Study s = load(study(R"(
set = { "constraints.orientation[1].rpy_deg" = [10.0, -20.0, 30.0] }
)"));
  ASSERT_EQ(s.cases.size(), 1u);
  expect_round_trip(s);
  const toml::table t = toml::parse(s.cases[0].case_toml);
  EXPECT_EQ(t.at_path("constraints.orientation[1].rpy_deg[0]").value_or(0.0), 10.0) << s.cases[0].case_toml;
}

TEST_F(StudyTest, ParseCaseTextReportsAStoredCaseThatDoesNotParse) {
  try {
    parse_case_text("[robot\nurdf = 1\n", "db.sqlite case 3");
    FAIL() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("db.sqlite case 3"), std::string::npos) << e.what();
  }
}

TEST_F(StudyTest, StudyKeepsItsFileText) {
  const std::string p = study("name = \"t\"\n");
  const Study s = load(p);
  EXPECT_EQ(s.text, slurp(p));
  EXPECT_EQ(s.file, p);
}

// ---------------------------------------------------------------------------------------------
// malformed study files

struct Malformed {
  std::string file;      // in tests/data/studies/
  std::string key;       // the offending key the message must name ("" for a syntax error)
  std::string problem;   // what the message must say is wrong
  std::string line;      // ":N:" when the message must name the line, else ""
};

void PrintTo(const Malformed& m, std::ostream* os) { *os << m.file; }

class MalformedStudyTest : public ::testing::TestWithParam<Malformed> {};

TEST_P(MalformedStudyTest, ThrowsInputErrorNamingFileKeyAndProblem) {
  const Malformed& m = GetParam();
  const std::string path = kStudies + m.file;
  ASSERT_TRUE(fs::exists(path)) << path;
  try {
    load_study(path);
    FAIL() << path << ": no InputError";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind(path, 0), 0u) << "message does not start with the file: " << msg;
    if (!m.key.empty()) {
      EXPECT_NE(msg.find(m.key), std::string::npos) << "key " << m.key << " not in: " << msg;
    }
    EXPECT_NE(msg.find(m.problem), std::string::npos) << "'" << m.problem << "' not in: " << msg;
    if (!m.line.empty()) {
      EXPECT_EQ(msg.rfind(path + m.line, 0), 0u) << "line " << m.line << " not named: " << msg;
    }
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "one line: " << msg;
  } catch (const std::exception& e) {
    FAIL() << path << ": not an InputError: " << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(
    Files, MalformedStudyTest,
    ::testing::Values(Malformed{"unknown_top_key.toml", "'max_case'", "unknown key", ":3:"},
                      Malformed{"unknown_case_field.toml", "'friction.crr'", "unknown key", ""},
                      Malformed{"empty_axis.toml", "friction.cr'", "empty axis", ""},
                      Malformed{"wrong_type.toml", "'friction.cr'", "expected a number", ""},
                      Malformed{"negative_cr.toml", "'friction.cr'", "must be in [0, 1e+06] s/rad", ""},
                      Malformed{"npj_too_small.toml", "'motion.npj'", "must be an integer in [6, 200]", ""},
                      Malformed{"range_wrong_sign.toml", "motion.npj'", "step of the direction of stop", ""},
                      Malformed{"zip_unequal.toml", "discretization.integration_points'", "equal lengths (2 vs 3)", ""},
                      Malformed{"duplicate_grid.toml", "grid[1].name", "duplicate grid name 'cr'", ""},
                      Malformed{"too_many_cases.toml", "max_cases", "exceed max_cases = 3", ""},
                      Malformed{"missing_base.toml", "'base'", "no such case file", ":2:"},
                      Malformed{"syntax_error.toml", "", "TOML syntax error", ":5:"},
                      Malformed{"unknown_axis_kind.toml", "friction.cr'", "unknown axis kind 'geomspace'", ""},
                      Malformed{"linspace_zero_count.toml", "friction.ud_scale'", "integer count ≥ 1", ""},
                      Malformed{"swept_twice.toml", "'friction.cr'", "twice", ""},
                      Malformed{"set_unknown_field.toml", "motion.npjj", "unknown key", ":3:"},
                      // Axis specs that would exhaust memory or give non-finite values (issue 9).
                      Malformed{"range_tiny_step.toml", "'grid[0].axes.friction.cr'", "1000000000001 values exceed max_cases = 10000", ":7:"},
                      Malformed{"range_overflowing_span.toml", "'grid[0].axes.friction.cr'", "inf values exceed max_cases", ":7:"},
                      Malformed{"range_huge_integers.toml", "'grid[0].axes.motion.npj'", "beyond ±2^53", ":7:"},
                      Malformed{"linspace_huge_count.toml", "'grid[0].axes.friction.ud_scale'", "1e+19 values exceed max_cases", ":7:"},
                      Malformed{"logspace_overflow.toml", "'grid[0].axes.friction.cr'", "value 2 (10^400) is not a finite non-zero double", ":7:"},
                      Malformed{"logspace_underflow.toml", "'grid[0].axes.friction.cr'", "value 0 (10^-400) is not a finite non-zero double", ":7:"},
                      Malformed{"max_cases_huge.toml", "'max_cases'", "must be an integer in [1, 100000], got 4294967297", ":3:"},
                      // A base that is not a case file.
                      Malformed{"base_is_directory.toml", "'base'", "is a directory, not a case file", ":2:"},
                      Malformed{"base_is_itself.toml", "'base'", "names the study file itself", ":2:"},
                      Malformed{"base_is_study.toml", "'base'", "ci-two.toml is a study file, not a case file", ":2:"},
                      Malformed{"base_is_empty.toml", "'base'", "empty.toml: empty file", ":2:"},
                      Malformed{"empty.toml", "", "empty file", ""},
                      // set and axis keys parsed strictly, their values checked as case keys.
                      Malformed{"set_bad_key.toml", "'set.motion.npj.'", "bad key 'motion.npj.': ends with '.'", ":3:"},
                      Malformed{"set_npj_wraps.toml", "'motion.npj'", "must be an integer in [6, 200], got 4294967303", ":3:"},
                      Malformed{"axis_bad_index.toml", "axis 'constraints.position[1junk].at'", "got [1junk]", ""},
                      Malformed{"axis_npj_wraps.toml", "(motion.npj = 4294967303)", "key 'motion.npj': must be an integer in [6, 200], got 4294967303", ":4:"},
                      Malformed{"axis_nan.toml", "(friction.cr = nan)", "key 'friction.cr': not a finite number", ":4:"}),
    [](const ::testing::TestParamInfo<Malformed>& info) {
      std::string n = info.param.file.substr(0, info.param.file.find('.'));
      for (char& ch : n)
        if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
      return n;
    });

// BUG (src/study/study.cpp:194, load_study): the [[grid]] tables are copied
// (grid_tables.push_back(*g.as_table())) and toml++ does not copy source positions, so no error inside
// a grid names its line, although load_study promises "the file, the line and the key" (study.hpp).
// E.g. "empty_axis.toml: key 'grid[0].axes.friction.cr': empty axis" without ":7". Enable when the
// grids are used in place.
TEST(MalformedStudyLineTest, ErrorsInsideAGridNameTheLine) {
  for (const auto& [file, line] : std::vector<std::pair<std::string, int>>{
           {"empty_axis.toml", 7}, {"range_wrong_sign.toml", 7}, {"duplicate_grid.toml", 10}, {"zip_unequal.toml", 8}}) {
    const std::string path = kStudies + file;
    try {
      load_study(path);
      ADD_FAILURE() << path << ": no InputError";
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()).rfind(path + ":" + std::to_string(line) + ":", 0), 0u) << e.what();
    }
  }
}

TEST(MalformedStudyFileTest, StudyFileThatIsADirectoryIsAnInputErrorNamingIt) {
  const std::string path = kStudies;  // the data directory itself
  try {
    load_study(path);
    FAIL() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": cannot open file (it is a directory)");
  }
}

TEST(MalformedStudyFileTest, MissingStudyFileIsAnInputErrorNamingIt) {
  const std::string path = kStudies + "no_such_study.toml";
  try {
    load_study(path);
    FAIL() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path, 0), 0u) << e.what();
  }
}

}  // namespace
}  // namespace motopt::study
