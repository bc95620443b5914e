// Study designs beyond the grid (src/study/design.hpp, src/study/designs/): the unit-cube samplers
// (Sobol's known first points, one Latin-hypercube point per stratum and axis, determinism for a
// seed), their mapping onto uniform, log-uniform, integer and choice axes, explicit points from a
// CSV file, the same content hash for the same point whatever design gave it, positions for warm
// starts, the fields whose sensitivities are stored, and one error naming file, line and key for
// each malformed input.
#include <gtest/gtest.h>

#include <unistd.h>

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "model/errors.hpp"
#include "problem/case.hpp"
#include "study/designs/sample.hpp"
#include "study/study.hpp"

namespace motopt::study {
namespace {

namespace fs = std::filesystem;

const std::string kKick = std::string(MOTOPT_SOURCE_DIR) + "/studies/kick.toml";

class DesignTest : public ::testing::Test {
 protected:
  void SetUp() override {
    static int counter = 0;
    dir_ = fs::path(::testing::TempDir()) / ("motopt_design_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  std::string write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
  }
  /// A study on kick.toml with `body` after its base line.
  std::string study(const std::string& body, const std::string& name = "s.toml") {
    return write(name, "base = \"" + kKick + "\"\n" + body);
  }
  /// The InputError text load_study throws (a failure if it throws nothing).
  std::string error_of(const std::string& path) {
    try {
      load_study(path);
    } catch (const InputError& e) {
      return e.what();
    }
    ADD_FAILURE() << path << " loaded without an error";
    return "";
  }
  fs::path dir_;
};

double value_of(const StudyCase& c, const std::string& field) {
  const toml::table t = toml::parse(c.case_toml);
  return t.at_path(field).value<double>().value_or(NAN);
}

std::string shortest(double x) {
  char buf[64];
  return std::string(buf, std::to_chars(buf, buf + sizeof buf, x).ptr);
}

// ---------------------------------------------------------------------------------------------
// the unit-cube samplers

TEST(UnitSample, SobolGivesTheKnownFirstPoints) {
  // Joe & Kuo's direction numbers in Gray-code order (Bratley & Fox, ACM TOMS 659), the point 0
  // left out: dimension 1 is the van der Corput sequence, dimension 2 has m = (1), 3 has m = (1, 3).
  const std::vector<std::vector<double>> want = {
      {0.5, 0.5, 0.5},     {0.75, 0.25, 0.25},   {0.25, 0.75, 0.75},  {0.375, 0.375, 0.625},
      {0.875, 0.875, 0.125}, {0.625, 0.125, 0.875}, {0.125, 0.625, 0.375}, {0.1875, 0.3125, 0.9375}};
  const auto u = unit_sample("sobol", 8, 3, 0);
  ASSERT_EQ(u.size(), want.size());
  for (size_t i = 0; i < want.size(); ++i) EXPECT_EQ(u[i], want[i]) << "point " << i + 1;
}

TEST(UnitSample, SobolFirstPowerOfTwoPointsFillEveryDyadicInterval) {
  // With the point 0, the first 2^m points of each coordinate are the multiples of 2^-m: without
  // it, 0 is the one missing.
  const int m = 6, n = 1 << m;
  const auto u = unit_sample("sobol", n - 1, 5, 0);
  for (int k = 0; k < 5; ++k) {
    std::set<int> cells;
    for (const auto& p : u) {
      const double scaled = p[static_cast<size_t>(k)] * n;
      EXPECT_EQ(scaled, std::floor(scaled)) << "a multiple of 2^-m";
      cells.insert(static_cast<int>(scaled));
    }
    EXPECT_EQ(cells.size(), static_cast<size_t>(n - 1)) << "axis " << k;
    EXPECT_FALSE(cells.count(0)) << "axis " << k;
  }
}

TEST(UnitSample, LatinHypercubeHasOnePointPerStratumOnEveryAxis) {
  for (unsigned long long seed : {0ull, 1ull, 12345ull}) {
    for (int n : {1, 2, 17, 64}) {
      const int d = 5;
      const auto u = unit_sample("latin_hypercube", n, d, seed);
      ASSERT_EQ(u.size(), static_cast<size_t>(n));
      for (int k = 0; k < d; ++k) {
        std::set<int> strata;
        for (const auto& p : u) {
          const double x = p[static_cast<size_t>(k)];
          ASSERT_GE(x, 0.0);
          ASSERT_LT(x, 1.0);
          strata.insert(static_cast<int>(std::floor(x * n)));
        }
        EXPECT_EQ(strata.size(), static_cast<size_t>(n)) << "seed " << seed << " n " << n << " axis " << k;
      }
    }
  }
}

TEST(UnitSample, RandomAndLatinHypercubeAreDeterministicForASeedAndDifferAcrossSeeds) {
  for (const std::string method : {"random", "latin_hypercube"}) {
    const auto a = unit_sample(method, 20, 3, 7), b = unit_sample(method, 20, 3, 7), c = unit_sample(method, 20, 3, 8);
    EXPECT_EQ(a, b) << method;
    EXPECT_NE(a, c) << method;
    for (const auto& p : a)
      for (double x : p) EXPECT_TRUE(x >= 0.0 && x < 1.0) << method;
  }
  // Random points are independent per coordinate: the sample mean of 4000 uniforms is 0.5 ± 0.0046 (1σ).
  const auto r = unit_sample("random", 4000, 2, 3);
  double mean = 0;
  for (const auto& p : r) mean += p[0] / 4000.0;
  EXPECT_NEAR(mean, 0.5, 0.02);
}

// ---------------------------------------------------------------------------------------------
// sampled studies

TEST_F(DesignTest, SampledAxesMapTheUnitCubeOntoTheirRanges) {
  const Study s = load_study(study(R"(
[[grid]]
name = "lhs"
kind = "sample"
method = "latin_hypercube"
samples = 40
seed = 3
[grid.axes]
"friction.ud_scale" = { uniform = [0.5, 1.5] }
"friction.cr" = { log_uniform = [10.0, 1000.0] }
"motion.npj" = { integer = [7, 10] }
"criterion.type" = ["energy", "torque_squared"]
)"));
  ASSERT_EQ(s.cases.size(), 40u);
  EXPECT_EQ(s.swept_fields, (std::vector<std::string>{"friction.ud_scale", "friction.cr", "motion.npj", "criterion.type"}));
  std::set<int64_t> npjs;
  std::set<std::string> types;
  for (const auto& c : s.cases) {
    ASSERT_EQ(c.position.size(), 4u);
    const double u0 = c.position[0], u1 = c.position[1], u2 = c.position[2], u3 = c.position[3];
    EXPECT_DOUBLE_EQ(value_of(c, "friction.ud_scale"), 0.5 + u0);
    EXPECT_NEAR(std::log10(value_of(c, "friction.cr")), 1.0 + 2.0 * u1, 1e-12);
    const toml::table t = toml::parse(c.case_toml);
    ASSERT_TRUE(t.at_path("motion.npj").is_integer());
    const int64_t npj = *t.at_path("motion.npj").value<int64_t>();
    EXPECT_EQ(npj, 7 + static_cast<int64_t>(std::floor(u2 * 4))) << u2;
    npjs.insert(npj);
    const std::string type = *t.at_path("criterion.type").value<std::string>();
    EXPECT_EQ(type, u3 < 0.5 ? "energy" : "torque_squared");
    types.insert(type);
    // Sensitivities: the floating-point fields the grid sweeps, not npj or the criterion.
    EXPECT_EQ(c.sensitivity_fields, (std::vector<std::string>{"friction.ud_scale", "friction.cr"}));
  }
  EXPECT_EQ(npjs, (std::set<int64_t>{7, 8, 9, 10})) << "both ends of an integer range are drawn";
  EXPECT_EQ(types.size(), 2u);
}

TEST_F(DesignTest, TheSamePointHasTheSameHashWhicheverDesignGaveIt) {
  const Study sampled = load_study(study(R"(
[[grid]]
name = "sobol"
kind = "sample"
method = "sobol"
samples = 4
[grid.axes]
"friction.ud_scale" = { uniform = [0.5, 1.5] }
"friction.cr" = { log_uniform = [10.0, 1000.0] }
)", "sampled.toml"));
  ASSERT_EQ(sampled.cases.size(), 4u);
  // The same values as a zipped grid, and as a points file, in the shortest text that reads back.
  std::string ud, cr, csv = "friction.ud_scale,friction.cr\n";
  for (const auto& c : sampled.cases) {
    const std::string a = shortest(value_of(c, "friction.ud_scale")), b = shortest(value_of(c, "friction.cr"));
    ud += (ud.empty() ? "" : ", ") + (a.find_first_of(".e") == std::string::npos ? a + ".0" : a);
    cr += (cr.empty() ? "" : ", ") + (b.find_first_of(".e") == std::string::npos ? b + ".0" : b);
    csv += a + "," + b + "\n";
  }
  write("design.csv", csv);
  const Study grid = load_study(study("[[grid]]\nname = \"zip\"\n[[grid.zip]]\n\"friction.ud_scale\" = [" + ud +
                                      "]\n\"friction.cr\" = [" + cr + "]\n", "grid.toml"));
  const Study points = load_study(study("[[grid]]\nname = \"pts\"\npoints = \"design.csv\"\n", "points.toml"));
  ASSERT_EQ(grid.cases.size(), 4u);
  ASSERT_EQ(points.cases.size(), 4u);
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(sampled.cases[i].hash, grid.cases[i].hash) << i;
    EXPECT_EQ(sampled.cases[i].hash, points.cases[i].hash) << i;
    EXPECT_EQ(sampled.cases[i].case_toml, points.cases[i].case_toml) << i;
  }
  // And a different point hashes differently.
  EXPECT_NE(sampled.cases[0].hash, sampled.cases[1].hash);
}

TEST_F(DesignTest, SamplesAreDeterministicForTheirSeed) {
  auto with_seed = [&](int seed) {
    return load_study(study("[[grid]]\nname = \"r\"\nkind = \"sample\"\nmethod = \"random\"\nsamples = 5\nseed = " +
                                std::to_string(seed) + "\n[grid.axes]\n\"friction.cr\" = { uniform = [10.0, 100.0] }\n",
                            "seed" + std::to_string(seed) + ".toml"));
  };
  const Study a = with_seed(4), b = with_seed(4), c = with_seed(5);
  for (size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(a.cases[i].hash, b.cases[i].hash);
    EXPECT_NE(a.cases[i].hash, c.cases[i].hash);
  }
}

TEST_F(DesignTest, PointsFileGivesItsRowsInOrderWithTheirTypes) {
  write("pts.csv", "# a comment line\n friction.cr , motion.npj,constraints.actuator.velocity_limits\n"
                   "20,7,true\n\n35.5,9,false\n1e2,11,true\n");
  const Study s = load_study(study("[[grid]]\nname = \"p\"\npoints = \"pts.csv\"\n"));
  ASSERT_EQ(s.cases.size(), 3u);
  const std::vector<double> cr = {20, 35.5, 100};
  const std::vector<int> npj = {7, 9, 11};
  for (size_t i = 0; i < 3; ++i) {
    const problem::Case c = parse_case_text(s.cases[i].case_toml, "case");
    EXPECT_EQ(c.cr, cr[i]);
    EXPECT_EQ(c.npj, npj[i]);
    // friction.cr is floating-point in the resolved case even where the CSV wrote 20.
    EXPECT_EQ(s.cases[i].sensitivity_fields, std::vector<std::string>{"friction.cr"});
  }
  // Positions scale each column by its range.
  EXPECT_EQ(s.cases[0].position, (std::vector<double>{0.0, 0.0, 1.0}));
  EXPECT_EQ(s.cases[2].position, (std::vector<double>{1.0, 1.0, 1.0}));
  EXPECT_DOUBLE_EQ(s.cases[1].position[0], 15.5 / 80.0);
}

TEST_F(DesignTest, GridPositionsScaleTheAxesByTheirValues) {
  const Study s = load_study(study(R"(
[[grid]]
name = "g"
[grid.axes]
"friction.ud_scale" = [0.0, 0.1, 1.0]
"friction.cr" = { logspace = [1.0, 3.0, 3] }
)"));
  ASSERT_EQ(s.cases.size(), 9u);
  EXPECT_EQ(s.cases[0].position, (std::vector<double>{0.0, 0.0}));
  EXPECT_NEAR(s.cases[4].position[0], 0.1, 1e-15);  // unevenly spaced: by value, not by index
  EXPECT_NEAR(s.cases[4].position[1], 0.5, 1e-15);  // 10^2 halfway in log10
  EXPECT_EQ(s.cases[8].position, (std::vector<double>{1.0, 1.0}));
}

TEST_F(DesignTest, ListedSensitivitiesAreAddedToEveryCaseAndMustBeContinuous) {
  const Study s = load_study(study(R"(
sensitivities = ["contact.mu", "friction.cr"]
[[grid]]
name = "g"
[grid.axes]
"friction.cr" = [20.0, 50.0]
"motion.npj" = [8, 9]
)"));
  ASSERT_EQ(s.cases.size(), 4u);
  for (const auto& c : s.cases) EXPECT_EQ(c.sensitivity_fields, (std::vector<std::string>{"friction.cr", "contact.mu"}));
  EXPECT_EQ(s.sensitivity_fields, (std::vector<std::string>{"contact.mu", "friction.cr"}));
  const std::string e = error_of(study("sensitivities = [\"motion.npj\"]\n", "int.toml"));
  EXPECT_NE(e.find("int.toml:2: key 'sensitivities': 'motion.npj' is not a floating-point field"), std::string::npos) << e;
  const std::string u = error_of(study("sensitivities = [\"friction.crr\"]\n", "unknown.toml"));
  EXPECT_NE(u.find("unknown.toml:2: key 'sensitivities': 'friction.crr' is not a key"), std::string::npos) << u;
}

// ---------------------------------------------------------------------------------------------
// malformed designs: one error naming file, line and key

struct BadDesign {
  const char* name;
  const char* grid;      // the [[grid]] table's body
  const char* expected;  // in what()
};

TEST_F(DesignTest, MalformedSamplesAreOneErrorNamingFileLineAndKey) {
  const std::vector<BadDesign> cases = {
      {"zero", "kind = \"sample\"\nmethod = \"random\"\nsamples = 0\n[grid.axes]\n\"friction.cr\" = { uniform = [1.0, 2.0] }\n",
       ":7: key 'grid[0].samples': 0: at least 1 point"},
      {"missing", "kind = \"sample\"\nmethod = \"random\"\n[grid.axes]\n\"friction.cr\" = { uniform = [1.0, 2.0] }\n",
       "key 'grid[0].samples': missing"},
      {"lo_above_hi", "kind = \"sample\"\nmethod = \"random\"\nsamples = 3\n[grid.axes]\n\"friction.cr\" = { uniform = [2.0, 1.0] }\n",
       ":9: key 'grid[0].axes.friction.cr.uniform': lo = 2 must be below hi = 1"},
      {"log_of_zero", "kind = \"sample\"\nmethod = \"sobol\"\nsamples = 3\n[grid.axes]\n\"friction.cr\" = { log_uniform = [0.0, 10.0] }\n",
       ":9: key 'grid[0].axes.friction.cr.log_uniform': the log of lo = 0: a log-uniform range needs 0 < lo"},
      {"log_of_negative", "kind = \"sample\"\nmethod = \"sobol\"\nsamples = 3\n[grid.axes]\n\"friction.cr\" = { log_uniform = [-1.0, 10.0] }\n",
       "the log of lo = -1"},
      {"integer_floats", "kind = \"sample\"\nmethod = \"random\"\nsamples = 3\n[grid.axes]\n\"motion.npj\" = { integer = [7.0, 9.0] }\n",
       ":9: key 'grid[0].axes.motion.npj.integer': expected two integers [lo, hi]"},
      {"sobol_seed", "kind = \"sample\"\nmethod = \"sobol\"\nsamples = 3\nseed = 2\n[grid.axes]\n\"friction.cr\" = { uniform = [1.0, 2.0] }\n",
       ":8: key 'grid[0].seed': the Sobol sequence is deterministic"},
      {"method", "kind = \"sample\"\nmethod = \"halton\"\nsamples = 3\n[grid.axes]\n\"friction.cr\" = { uniform = [1.0, 2.0] }\n",
       ":6: key 'grid[0].method': 'halton': expected \"random\", \"latin_hypercube\" or \"sobol\""},
      {"kind", "kind = \"factorial\"\n", ":5: key 'grid[0].kind': unknown design kind 'factorial' (expected one of: grid, sample, points)"},
      {"grid_range_in_sample", "kind = \"sample\"\nmethod = \"random\"\nsamples = 3\n[grid.axes]\n\"friction.cr\" = { linspace = [1.0, 2.0, 3] }\n",
       "'linspace' lists grid values; a sample draws from {uniform|log_uniform|integer = [lo, hi]}"},
      {"sample_range_in_grid", "[grid.axes]\n\"friction.cr\" = { uniform = [1.0, 2.0] }\n",
       "'uniform' is a sampled range: it needs kind = \"sample\""},
      {"grid_key_in_sample", "kind = \"sample\"\nmethod = \"random\"\nsamples = 3\n[[grid.zip]]\n\"friction.cr\" = [1.0]\n",
       "key 'grid[0].zip': unknown key"},
      {"too_many", "kind = \"sample\"\nmethod = \"random\"\nsamples = 20000\n[grid.axes]\n\"friction.cr\" = { uniform = [1.0, 2.0] }\n",
       ":7: key 'grid[0].samples': 20000 makes the study exceed max_cases = 10000"},
      {"out_of_case_range", "kind = \"sample\"\nmethod = \"random\"\nsamples = 3\n[grid.axes]\n\"friction.cr\" = { uniform = [-2.0, -1.0] }\n",
       "key 'grid[0]': grid 'g' case 0 (friction.cr = -"},
  };
  for (const auto& c : cases) {
    const std::string file = std::string(c.name) + ".toml";
    const std::string e = error_of(study("\n[[grid]]\nname = \"g\"\n" + std::string(c.grid), file));
    EXPECT_NE(e.find(file), std::string::npos) << c.name << ": " << e;
    EXPECT_NE(e.find(c.expected), std::string::npos) << c.name << ": " << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << c.name << ": one line: " << e;
  }
}

TEST_F(DesignTest, MalformedPointsFilesAreOneErrorNamingFileLineAndColumn) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"friction.cr,friction.crr\n20.0,1.0\n", "bad.csv:1: column 'friction.crr': not a case key (unknown key"},
      {"friction.cr,motion.npj\n20.0,7\n30.0\n", "bad.csv:3: 1 values for 2 columns"},
      {"friction.cr\n", "bad.csv: no design points below the header"},
      {"# nothing\n\n", "bad.csv: no header row"},
      {"friction.cr,friction.cr\n1.0,2.0\n", "bad.csv:1: column 'friction.cr' appears twice"},
      {"friction.cr,\n1.0,2.0\n", "bad.csv:1: an empty column name"},
      {"friction.cr\nnan\n", "bad.csv:2: column 'friction.cr': 'nan' is not a finite double"},
      {"friction.cr\n1e999\n", "bad.csv:2: column 'friction.cr': '1e999' is not a finite double"},
      {"friction.cr\n20.0\n-5.0\n", "bad.csv:3: point (friction.cr = -5.0): "},
      {"friction.cr\n\"20.0\n", "bad.csv:2: not a CSV line"},
  };
  int i = 0;
  for (const auto& [csv, expected] : cases) {
    write("bad.csv", csv);
    const std::string e = error_of(study("[[grid]]\nname = \"p\"\npoints = \"bad.csv\"\n", "p" + std::to_string(i++) + ".toml"));
    EXPECT_NE(e.find(expected), std::string::npos) << csv << "→ " << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  }
  const std::string missing = error_of(study("[[grid]]\nname = \"p\"\npoints = \"none.csv\"\n", "missing.toml"));
  EXPECT_NE(missing.find("missing.toml:4: key 'grid[0].points': "), std::string::npos) << missing;
  EXPECT_NE(missing.find("none.csv"), std::string::npos) << missing;
}

}  // namespace
}  // namespace motopt::study
