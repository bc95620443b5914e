// `motopt query`, `show` and `export` (src/cli/cmd_store.cpp) run as a process on databases the
// tests fill through the store API: output formats, the summary, a resampled stored case, and one
// line on stderr with exit code 2 for bad SQL, unknown cases and files that are not ours.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>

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
using test::slurp;

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}


/// A fresh directory per test holding a database with one hand-made study of three cases: two
/// done (one not optimal), one failed.
class CliStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    static int counter = 0;
    dir_ = fs::temp_directory_path() /
           ("motopt_cli_store_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    db_path_ = (dir_ / "r.sqlite").string();
  }
  void TearDown() override { fs::remove_all(dir_); }

  void fill_fake_database() {
    study::Study s;
    s.file = "studies/fake.toml";
    s.name = "fake";
    s.text = "name = \"fake\"\n";
    s.swept_fields = {"friction.cr"};
    const double crs[] = {10.0, 100.0, 1000.0};
    for (int k = 0; k < 3; ++k) {
      study::StudyCase c;
      c.grid = "cr";
      c.index = k;
      c.fields = {{"friction.cr", std::to_string(crs[k])}};
      c.case_toml = "[friction]\ncr = " + std::to_string(crs[k]) + "\n";
      c.hash = "abcdef00000000000000000000000" + std::to_string(100 + k);
      s.cases.push_back(c);
    }
    store::Database db = store::Database::open(db_path_, store::Access::kWrite);
    db.register_cases(db.begin_study(s), s);
    for (int k = 0; k < 2; ++k) {
      solver::SolveResult r;
      r.status = k == 0 ? "Solve_Succeeded" : "Maximum_Iterations_Exceeded";
      r.status_code = k == 0 ? 0 : -1;
      r.optimal = k == 0;
      r.iterations = 100 * (k + 1);
      r.energy = r.objective = 80.0 + k;
      r.tf = 1.5;
      r.time_total = 10.0 * (k + 1);
      r.x = {0.1, 0.2};
      db.record_result(s.cases[k].hash, r, {"J0"}, 9, "", 1.0);
    }
    db.record_failure(s.cases[2].hash, "timeout, after 900 s", 900.0);
  }

  fs::path dir_;
  std::string db_path_;
};

TEST_F(CliStoreTest, QueryPrintsAnAlignedTableWithAHeader) {
  fill_fake_database();
  const RunResult r = run_motopt("query " + db_path_ +
                                 " \"SELECT id, \\\"friction.cr\\\", status, energy FROM case_results ORDER BY id\"");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto lines = lines_of(r.out);
  ASSERT_EQ(lines.size(), 6u) << r.out;  // header, rule, 3 rows, row count
  EXPECT_EQ(lines[0], "id  friction.cr  status  energy");
  EXPECT_EQ(lines[1], "--  -----------  ------  ------");
  EXPECT_EQ(lines[2], " 1           10  done        80");
  EXPECT_EQ(lines[4], " 3         1000  failed    NULL");
  EXPECT_EQ(lines[5], "(3 rows)");
}

TEST_F(CliStoreTest, QueryCsvQuotesFieldsPerRfc4180) {
  fill_fake_database();
  const RunResult r =
      run_motopt("query " + db_path_ +
                 " \"SELECT id, reason, 'say \\\"hi\\\"' AS q, energy FROM case_results ORDER BY id\" --format csv");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto lines = lines_of(r.out);
  ASSERT_EQ(lines.size(), 4u) << r.out;
  EXPECT_EQ(lines[0], "id,reason,q,energy");
  EXPECT_EQ(lines[1], "1,,\"say \"\"hi\"\"\",80");
  EXPECT_EQ(lines[3], "3,\"timeout, after 900 s\",\"say \"\"hi\"\"\",");
}

TEST_F(CliStoreTest, QueryJsonIsAnArrayOfObjectsWithTypedValues) {
  fill_fake_database();
  const RunResult r =
      run_motopt("query " + db_path_ +
                 " \"SELECT id, hash, \\\"friction.cr\\\" AS cr, energy FROM case_results ORDER BY id\" --format json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j.is_array());
  ASSERT_EQ(j.size(), 3u);
  EXPECT_EQ(j[0].at("id").get<int>(), 1);
  EXPECT_TRUE(j[0].at("hash").is_string());
  EXPECT_DOUBLE_EQ(j[1].at("cr").get<double>(), 100.0);
  EXPECT_DOUBLE_EQ(j[1].at("energy").get<double>(), 81.0);
  EXPECT_TRUE(j[2].at("energy").is_null());
  const RunResult empty = run_motopt("query " + db_path_ + " \"SELECT * FROM cases WHERE 0\" --format json");
  EXPECT_EQ(nlohmann::json::parse(empty.out), nlohmann::json::array());
}

TEST_F(CliStoreTest, QueryWithBadSqlIsAOneLineError) {
  fill_fake_database();
  expect_one_line_error(run_motopt("query " + db_path_ + " \"SELECT * FROM nowhere\""), "no such table: nowhere");
  expect_one_line_error(run_motopt("query " + db_path_ + " \"SELEC 1\""), "SQL error");
  expect_one_line_error(run_motopt("query " + db_path_ + " \"SELECT 1\" --format xml"), "--format");
}

TEST_F(CliStoreTest, ShowSummarizesEachStudy) {
  fill_fake_database();
  const RunResult r = run_motopt("show " + db_path_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* s : {"1 study, 3 cases", "study 1  fake  (studies/fake.toml)", "cases        3: 2 done, 1 failed",
                        "optimal      1 of 2 done", "min 80 / median 80.5 / max 81 J", "iterations   median 150",
                        "time total   median 15 s", "motopt "})
    EXPECT_NE(r.out.find(s), std::string::npos) << "missing '" << s << "' in:\n" << r.out;
}

TEST_F(CliStoreTest, ExportOfAnUnknownOrAmbiguousCaseIsAOneLineError) {
  fill_fake_database();
  const std::string csv = (dir_ / "t.csv").string();
  expect_one_line_error(run_motopt("export " + db_path_ + " 99 --csv " + csv), "no case with id or hash prefix '99'");
  expect_one_line_error(run_motopt("export " + db_path_ + " abcdef --csv " + csv), "ambiguous");
  expect_one_line_error(run_motopt("export " + db_path_ + " abc --csv " + csv), "at least 6 hex digits");
  expect_one_line_error(run_motopt("export " + db_path_ + " 3 --csv " + csv), "is failed: it has no stored trajectory");
  EXPECT_FALSE(fs::exists(csv));
}

TEST_F(CliStoreTest, FilesThatAreNotResultsDatabasesAreOneLineErrors) {
  const std::string corrupt = (dir_ / "corrupt.sqlite").string();
  {
    std::mt19937 rng(3);
    std::ofstream out(corrupt, std::ios::binary);
    for (int k = 0; k < 4096; ++k) out.put(static_cast<char>(rng() & 0xff));
  }
  expect_one_line_error(run_motopt("query " + corrupt + " \"SELECT 1\""), corrupt + ": not a motopt results database");
  expect_one_line_error(run_motopt("show " + corrupt), corrupt + ": not a motopt results database");
  expect_one_line_error(run_motopt("export " + corrupt + " 1 --csv " + (dir_ / "t.csv").string()),
                        corrupt + ": not a motopt results database");
  expect_one_line_error(run_motopt("show " + (dir_ / "missing.sqlite").string()), "no such results database");
}

/// The kick case as a one-case study, "solved" with the initial point: enough to check that export
/// rebuilds the problem from the stored case and resamples the stored variables.
struct KickCase {
  study::Study study;
  problem::Case c;
  Model model;
  solver::SolveResult r;
};

KickCase store_kick_case(const fs::path& dir, const std::string& db_path) {
  const fs::path study_file = dir / "one.toml";
  std::ofstream(study_file) << "name = \"one\"\nbase = \"" MOTOPT_SOURCE_DIR
                               "/studies/kick.toml\"\n"
                               "[[grid]]\nname = \"cr\"\n[grid.axes]\n\"friction.cr\" = [50.0]\n";
  KickCase k;
  k.study = study::load_study(study_file.string());
  k.c = study::parse_case_text(k.study.cases.at(0).case_toml, "test");
  k.model = solver::load_case_model(k.c);
  problem::MotionProblem problem(k.c, k.model);
  k.r.status = "Solve_Succeeded";
  k.r.optimal = true;
  k.r.x.resize(problem.num_variables());
  problem.initial_point(k.r.x.data());
  k.r.tf = problem.tf(k.r.x.data());
  k.r.energy = problem.energy(k.r.x.data());
  store::Database db = store::Database::open(db_path, store::Access::kWrite);
  db.register_cases(db.begin_study(k.study), k.study);
  db.record_result(k.study.cases[0].hash, k.r, k.model.joint_names, k.c.npj, "", 1.0);
  return k;
}

TEST_F(CliStoreTest, ExportResamplesAStoredCaseAtTheRequestedRate) {
  const KickCase k = store_kick_case(dir_, db_path_);
  const study::Study& s = k.study;
  const problem::Case& c = k.c;
  const Model& model = k.model;
  const solver::SolveResult& r = k.r;
  const double rate = 40.0;
  const std::string csv = (dir_ / "t.csv").string(), links = (dir_ / "links.csv").string();
  const RunResult run = run_motopt("export " + db_path_ + " " + s.cases[0].hash.substr(0, 8) + " --csv " + csv +
                                   " --links " + links + " --rate 40");
  ASSERT_EQ(run.exit_code, 0) << run.err;

  const auto rows = lines_of(slurp(csv));
  const size_t samples = static_cast<size_t>(std::ceil(r.tf * rate)) + 1;
  ASSERT_EQ(rows.size(), samples + 1);  // + header
  std::string header = "t";
  for (const char* prefix : {"q_", "qd_", "qdd_", "u_"})
    for (const auto& n : model.joint_names) header += "," + std::string(prefix) + n;
  header += ",f_x,f_y,f_z,m_x,m_y,m_z,cop_x,cop_y";
  EXPECT_EQ(rows[0], header);
  EXPECT_EQ(rows[1].substr(0, 2), "0,");
  EXPECT_NEAR(std::stod(rows.back().substr(0, rows.back().find(','))), r.tf, 1e-9);

  // Links: t and three coordinates per link; the support link is the world origin.
  const auto link_rows = lines_of(slurp(links));
  ASSERT_EQ(link_rows.size(), samples + 1);
  EXPECT_EQ(std::count(link_rows[0].begin(), link_rows[0].end(), ','), static_cast<long>(3 * model.links.size()));
  const size_t support = static_cast<size_t>(model.link_index(c.support_link));
  std::vector<std::string> cells;
  std::stringstream row(link_rows[1]);
  for (std::string cell; std::getline(row, cell, ',');) cells.push_back(cell);
  for (int k = 1; k <= 3; ++k) EXPECT_NEAR(std::stod(cells[1 + 3 * support + (k - 1)]), 0.0, 1e-12);
  const nlohmann::json parents = nlohmann::json::parse(slurp(links + ".parents.json"));
  EXPECT_EQ(parents.size(), model.links.size());
  EXPECT_EQ(parents.at("LLEG_LINK5").get<std::string>(), "LLEG_LINK4");
  EXPECT_EQ(parents.at("LLEG_LINK0").get<std::string>(), "BODY");
}

/// The analysis scripts (analysis/*.py, Debian's Python) run on a database the store wrote and
/// draw their PNGs; the filmstrip goes through `motopt export --links`.
TEST_F(CliStoreTest, AnalysisScriptsDrawFiguresFromADatabase) {
  fill_fake_database();
  const std::string out = (dir_ / "figures").string();
  auto python = [&](const std::string& args) {
    const std::string cmd = "cd '" MOTOPT_SOURCE_DIR "' && /usr/bin/python3 analysis/" + args + " >'" +
                            (dir_ / "py.log").string() + "' 2>&1";
    const int status = std::system(cmd.c_str());
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << args << ":\n" << slurp(dir_ / "py.log");
  };
  python("plot_energy.py " + db_path_ + " --out " + out);
  python("plot_status.py " + db_path_ + " --out " + out);
  EXPECT_TRUE(fs::exists(fs::path(out) / "energy_fake_cr_friction.cr.png"));
  EXPECT_TRUE(fs::exists(fs::path(out) / "status_fake_cr_friction.cr.png"));

  const std::string kick_db = (dir_ / "kick.sqlite").string();
  store_kick_case(dir_, kick_db);
  python("plot_filmstrip.py " + kick_db + " 1 --frames 3 --trace LLEG_LINK5 --motopt '" MOTOPT_BINARY "' --out " + out +
         "/film.png");
  EXPECT_TRUE(fs::exists(fs::path(out) / "film.png"));
}

}  // namespace
}  // namespace motopt
