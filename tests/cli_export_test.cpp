// `motopt export` (src/cli/cmd_export.cpp) run as a process: each --format from a stored case, the
// default rates, standard output, the energy of a really solved motion (tests/data/swing.toml)
// integrated again from the exported power, and one line on stderr with exit code 2 for a bad
// format, rate or path, leaving no file behind.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "cli_util.hpp"
#include "problem/motion_problem.hpp"
#include "solver/solve.hpp"
#include "store/database.hpp"
#include "study/study.hpp"

namespace motopt {
namespace {

namespace fs = std::filesystem;

using test::expect_one_line_error;
using test::run_motopt;
using test::RunResult;
using test::shell_quote;
using test::slurp;

using test::lines_of;
using test::split;

class CliExportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::fresh_dir("cli_export_test");
    db_ = (dir_ / "r.sqlite").string();
  }
  void TearDown() override { fs::remove_all(dir_); }

  /// The kick as a one-case study, "solved" with its initial point (id 1): what export reads.
  void store_kick() {
    const fs::path study_file = dir_ / "one.toml";
    std::ofstream(study_file) << "name = \"one\"\nbase = \"" MOTOPT_SOURCE_DIR
                                 "/studies/kick.toml\"\n"
                                 "[[grid]]\nname = \"cr\"\n[grid.axes]\n\"friction.cr\" = [50.0]\n";
    study_ = study::load_study(study_file.string());
    c_ = study::parse_case_text(study_.cases.at(0).case_toml, "test");
    model_ = solver::load_case_model(c_);
    problem::MotionProblem problem(c_, model_);
    solver::SolveResult r;
    r.status = "Solve_Succeeded";
    r.optimal = true;
    r.x.resize(problem.num_variables());
    problem.initial_point(r.x.data());
    r.tf = tf_ = problem.tf(r.x.data());
    r.energy = problem.energy(r.x.data());
    x_ = r.x;
    store::Database db = store::Database::open(db_, store::Access::kWrite);
    db.register_cases(db.begin_study(study_), study_);
    db.record_result(study_.cases[0].hash, r, model_.joint_names, c_.npj, "", 1.0);
  }
  std::vector<problem::TrajectorySample> kick_samples(double rate) const {
    problem::MotionProblem problem(c_, model_);
    return problem.sample(x_.data(), rate);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  fs::path dir_;
  std::string db_;
  study::Study study_;
  problem::Case c_;
  Model model_;
  std::vector<double> x_;
  double tf_ = 0.0;
};

TEST_F(CliExportTest, SeqplayWritesFourFilesAtTwoHundredHertzByDefault) {
  store_kick();
  const RunResult r = run_motopt("export " + db_ + " 1 --format seqplay --out " + path("kick"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("kick.pos, "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("200 Hz"), std::string::npos) << r.out;
  const size_t count = static_cast<size_t>(std::floor(tf_ * 200.0)) + 1;
  const auto s = kick_samples(200.0);
  ASSERT_EQ(s.size(), count);
  for (const char* ext : {".pos", ".zmp", ".waist", ".hip"}) {
    const auto rows = lines_of(slurp(path(std::string("kick") + ext)));
    ASSERT_EQ(rows.size(), count) << ext;
    EXPECT_EQ(std::stod(split(rows.back(), ' ').at(0)), static_cast<double>(count - 1) / 200.0) << ext;
  }
  // .pos: the time and every joint's angle in the URDF's order, as sampled.
  const auto last = split(lines_of(slurp(path("kick.pos"))).back(), ' ');
  ASSERT_EQ(static_cast<int>(last.size()), 1 + model_.nq);
  for (int k = 0; k < model_.nq; ++k) EXPECT_EQ(std::stod(last[1 + k]), s.back().q[model_.urdf_joint_order[k]]);
}

TEST_F(CliExportTest, JointTrajectoryGoesToAFileOrStandardOutput) {
  store_kick();
  const RunResult f = run_motopt("export " + db_ + " 1 --format joint-trajectory --out " + path("k.yaml") + " --rate 50");
  ASSERT_EQ(f.exit_code, 0) << f.err;
  const YAML::Node y = YAML::LoadFile(path("k.yaml"));
  ASSERT_EQ(y["points"].size(), static_cast<size_t>(std::floor(tf_ * 50.0)) + 1);
  EXPECT_EQ(y["joint_names"].size(), static_cast<size_t>(model_.nq));
  // On standard output the YAML alone; the report goes to stderr. Default rate 100 Hz.
  const RunResult o = run_motopt("export " + db_ + " 1 --format joint-trajectory --out -");
  ASSERT_EQ(o.exit_code, 0) << o.err;
  EXPECT_NE(o.err.find("standard output (joint-trajectory, "), std::string::npos) << o.err;
  const YAML::Node yo = YAML::Load(o.out);
  ASSERT_EQ(yo["points"].size(), kick_samples(100.0).size());
  const auto s = kick_samples(100.0);
  const auto effort = yo["points"][5]["effort"].as<std::vector<double>>();
  for (int k = 0; k < model_.nq; ++k) EXPECT_EQ(effort[k], s[5].u[model_.urdf_joint_order[k]]);
}

TEST_F(CliExportTest, CsvShorthandsAndOutCombine) {
  store_kick();
  const RunResult r = run_motopt("export " + db_ + " 1 --format seqplay --out " + path("p") + " --csv " + path("t.csv") +
                                 " --links " + path("l.csv"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // Each at its format's default rate: seqplay 200 Hz, csv and links 100 Hz.
  EXPECT_EQ(lines_of(slurp(path("p.pos"))).size(), kick_samples(200.0).size());
  EXPECT_EQ(lines_of(slurp(path("t.csv"))).size(), kick_samples(100.0).size() + 1);
  EXPECT_EQ(lines_of(slurp(path("l.csv"))).size(), kick_samples(100.0).size() + 1);
  EXPECT_TRUE(fs::exists(path("l.csv.parents.json")));
  const std::string header = lines_of(slurp(path("t.csv"))).at(0);
  EXPECT_TRUE(header.ends_with(",cop_x [m],cop_y [m],power [W]")) << header;
}

/// The swing (tests/data/swing.toml) solved by `motopt run`; its energy integrated again from the
/// exported power column at 1 kHz.
TEST_F(CliExportTest, ExportedPowerIntegratesToTheStoredEnergyOfASolvedMotion) {
  const RunResult run = run_motopt("run tests/data/swing.toml --db " + db_ + " --jobs 1 --quiet");
  ASSERT_EQ(run.exit_code, 0) << run.err << run.out;
  const RunResult q = run_motopt("query " + db_ + " \"SELECT energy, tf FROM case_results\" --format json");
  ASSERT_EQ(q.exit_code, 0) << q.err;
  const nlohmann::json row = nlohmann::json::parse(q.out).at(0);
  const double energy = row.at("energy").get<double>(), tf = row.at("tf").get<double>();
  ASSERT_EQ(tf, 1.2);  // swing.toml: a fixed tf, 41 integration points 0.03 s apart

  const RunResult e = run_motopt("export " + db_ + " 1 --rate 1000 --out -");
  ASSERT_EQ(e.exit_code, 0) << e.err;
  const auto rows = lines_of(e.out);
  ASSERT_EQ(rows.size(), 1201u + 1);
  const auto header = split(rows[0], ',');
  ASSERT_EQ(header.back(), "power [W]");
  std::vector<double> t, power;
  for (size_t i = 1; i < rows.size(); ++i) {
    const auto cells = split(rows[i], ',');
    t.push_back(std::stod(cells.front()));
    power.push_back(std::stod(cells.back()));
  }
  // The trapezoid over every `step`-th sample (h = step ms).
  auto trapezoid = [&](size_t step) {
    double sum = 0.0;
    for (size_t i = 0; i + step < t.size(); i += step) sum += 0.5 * (power[i] + power[i + step]) * (t[i + step] - t[i]);
    return sum;
  };
  // Every 30th sample is one of the solve's 41 integration points: the same quadrature, to rounding.
  EXPECT_NEAR(trapezoid(30), energy, 1e-9 * std::abs(energy));
  // At 1 kHz the trapezoid's error (∝ h²) is 900 times smaller than at h = 30 ms, so the stored
  // 41-point energy differs from it by its own quadrature error, (E(60 ms) − E(30 ms))/3 by
  // Richardson's estimate; allowed: that estimate's size, times 1.5.
  const double e30 = trapezoid(30), e60 = trapezoid(60), dense = trapezoid(1);
  const double richardson = (e60 - e30) / 3.0;
  EXPECT_LT(std::abs(energy - dense), 1.5 * std::abs(richardson) + 1e-12 * std::abs(energy))
      << "E_41 " << energy << " E_1kHz " << dense << " Richardson " << richardson;
  EXPECT_GT(energy, 0.0);
}

TEST_F(CliExportTest, BadFormatRateOrPathIsAOneLineErrorAndLeavesNoFile) {
  store_kick();
  expect_one_line_error(run_motopt("export " + db_ + " 1 --format xml --out " + path("x")), "xml");
  expect_one_line_error(run_motopt("export " + db_ + " 1 --format seqplay"), "--out");
  expect_one_line_error(run_motopt("export " + db_ + " 1 --format seqplay --out -"), "--out -");
  expect_one_line_error(run_motopt("export " + db_ + " 1 --format links --out -"), "--out -");
  expect_one_line_error(run_motopt("export " + db_ + " 1 --out - --csv -"), "standard output");
  expect_one_line_error(run_motopt("export " + db_ + " 1 --out " + path("t.csv") + " --csv " + path("./t.csv")),
                        "also written by --out");
  for (const char* rate : {"0", "-5", "20000", "nan", "inf"})
    expect_one_line_error(run_motopt("export " + db_ + " 1 --format seqplay --out " + path("p") + " --rate " + rate),
                          "--rate");
  expect_one_line_error(run_motopt("export " + db_ + " 1 --format joint-trajectory --out " + path("none/k.yaml")),
                        "none");
  // One file of the prefix cannot be written (a folder by that name): none of the others is left.
  fs::create_directories(path("p.hip"));
  expect_one_line_error(run_motopt("export " + db_ + " 1 --format seqplay --out " + path("p")), "p.hip");
  for (const char* ext : {".pos", ".zmp", ".waist"}) EXPECT_FALSE(fs::exists(path(std::string("p") + ext))) << ext;
  // Nor is a file that was there before touched.
  std::ofstream(path("p.pos")) << "kept\n";
  expect_one_line_error(run_motopt("export " + db_ + " 1 --format seqplay --out " + path("p")), "p.hip");
  EXPECT_EQ(slurp(path("p.pos")), "kept\n");
  // A bad second output stops the first too.
  expect_one_line_error(run_motopt("export " + db_ + " 1 --format seqplay --out " + path("q") + " --csv " +
                                   path("none/t.csv")),
                        "none");
  EXPECT_FALSE(fs::exists(path("q.pos")));
  for (const auto& e : fs::directory_iterator(dir_))
    EXPECT_TRUE(e.path().filename() == "r.sqlite" || e.path().filename() == "one.toml" ||
                e.path().filename() == "p.hip" || e.path().filename() == "p.pos")
        << e.path();
}

}  // namespace
}  // namespace motopt
