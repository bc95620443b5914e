// `motopt query`, `show` and `export` (src/cli/cmd_store.cpp) run as a process on databases the
// tests fill through the store API: output formats, the summary, a resampled stored case, and one
// line on stderr with exit code 2 for bad SQL, unknown cases and files that are not ours.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <regex>
#include <sqlite3.h>
#include <sstream>
#include <string>

#include "cli_util.hpp"
#include "test_util.hpp"
#include "problem/motion_problem.hpp"
#include "solver/solve.hpp"
#include "store/database.hpp"
#include "store/runner_lock.hpp"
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

/// A fresh directory per test holding a database with one hand-made study of three cases: two
/// done (one not optimal), one failed.
class CliStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::fresh_dir("cli_store_test");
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
  // Samples at t = k/rate exactly, k = 0 … ⌊tf·rate⌋.
  const size_t samples = static_cast<size_t>(std::floor(r.tf * rate)) + 1;
  ASSERT_EQ(rows.size(), samples + 1);  // + header
  std::string header = "t [s]";
  for (const auto& [prefix, unit] : {std::pair{"q_", "rad"}, {"qd_", "rad/s"}, {"qdd_", "rad/s^2"}, {"u_", "N.m"}})
    for (int j : model.urdf_joint_order) header += "," + std::string(prefix) + model.joint_names[j] + " [" + unit + "]";
  header += ",f_x [N],f_y [N],f_z [N],m_x [N.m],m_y [N.m],m_z [N.m],cop_x [m],cop_y [m],power [W]";
  EXPECT_EQ(rows[0], header);
  // The URDF's joint order, read from the file itself (the model's order starts at the support foot).
  std::vector<std::string> urdf_order;
  const std::string urdf_text = slurp(c.urdf);
  const std::regex joint_re(R"re(<joint\s+name="([^"]+)"\s+type="([a-z]+)")re");
  for (auto it = std::sregex_iterator(urdf_text.begin(), urdf_text.end(), joint_re); it != std::sregex_iterator(); ++it)
    if ((*it)[2] != "fixed") urdf_order.push_back((*it)[1]);
  ASSERT_EQ(urdf_order.size(), static_cast<size_t>(model.nq));
  for (int k = 0; k < model.nq; ++k) EXPECT_EQ(model.joint_names[model.urdf_joint_order[k]], urdf_order[k]);
  EXPECT_NE(model.joint_names.front(), urdf_order.front());  // so the check above has something to check
  for (size_t k = 0; k < samples; ++k)
    EXPECT_NEAR(std::stod(rows[1 + k].substr(0, rows[1 + k].find(','))), static_cast<double>(k) / rate, 1e-12);
  EXPECT_LE(std::stod(rows.back().substr(0, rows.back().find(','))), r.tf);
  EXPECT_GT(std::stod(rows.back().substr(0, rows.back().find(','))), r.tf - 1.0 / rate);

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


// ---------------------------------------------------------------------------------------------
// A database is never changed by query, show or export

/// Every file in `dir` with its bytes.
std::map<std::string, std::string> files_in(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) out[e.path().string()] = slurp(e.path());
  return out;
}

TEST_F(CliStoreTest, QueryRefusesEveryStatementThatIsNotOneReadOnlySelect) {
  fill_fake_database();
  const std::string other = (dir_ / "other.sqlite").string(), copy = (dir_ / "copy.sqlite").string();
  const std::vector<std::string> hostile = test::hostile_sql(other, copy);
  const auto before = files_in(dir_);
  for (const auto& sql : hostile) {
    SCOPED_TRACE(sql);
    std::string quoted;  // the SQL as one shell word
    for (char c : sql) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
    expect_one_line_error(run_motopt("query " + db_path_ + " '" + quoted + "'"), db_path_ + ": ");
    EXPECT_EQ(files_in(dir_), before);  // the database's bytes, and no -wal, -shm, -journal, copy
  }
  const RunResult ok = run_motopt("query " + db_path_ + " \"SELECT count(*) AS n FROM cases; -- done\"");
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_EQ(lines_of(ok.out).at(2), "3");
  EXPECT_EQ(files_in(dir_), before);
}

TEST_F(CliStoreTest, QueryTimeoutAndRowLimitAreOneLineErrors) {
  fill_fake_database();
  const std::string endless =
      " \"WITH RECURSIVE c(x) AS (SELECT 1 UNION ALL SELECT x + 1 FROM c) SELECT count(*) FROM c\"";
  expect_one_line_error(run_motopt("query " + db_path_ + endless + " --timeout 0.3"),
                        db_path_ + ": query stopped after the 0.3 s limit (--timeout)");
  expect_one_line_error(run_motopt("query " + db_path_ + " \"SELECT * FROM cases\" --max-rows 2"),
                        db_path_ + ": query returns more than 2 rows (--max-rows");
  const RunResult three = run_motopt("query " + db_path_ + " \"SELECT id FROM cases\" --max-rows 3 --format csv");
  ASSERT_EQ(three.exit_code, 0) << three.err;
  EXPECT_EQ(lines_of(three.out).size(), 4u);
  expect_one_line_error(run_motopt("query " + db_path_ + " \"SELECT 1\" --timeout 0"), "--timeout");
  expect_one_line_error(run_motopt("query " + db_path_ + " \"SELECT 1\" --max-rows 0"), "--max-rows");
  const RunResult help = run_motopt("query --help");
  EXPECT_NE(help.out.find("--timeout"), std::string::npos) << help.out;
  EXPECT_NE(help.out.find("--max-rows"), std::string::npos) << help.out;
}

/// Runs `PREFIX motopt ARGS` as run_motopt does (PREFIX: e.g. a command that drops privileges).
RunResult run_motopt_under(const std::string& prefix, const std::string& args) {
  const fs::path err = fs::temp_directory_path() / ("motopt_cli_store_under_" + std::to_string(::getpid()));
  const std::string cmd = "cd " + shell_quote(MOTOPT_SOURCE_DIR) + " && " + prefix + " " + shell_quote(MOTOPT_BINARY) +
                          " " + args + " >" + shell_quote(err.string() + ".out") + " 2>" +
                          shell_quote(err.string() + ".err") + " </dev/null";
  const int status = std::system(cmd.c_str());
  RunResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(err.string() + ".out");
  r.err = slurp(err.string() + ".err");
  fs::remove(err.string() + ".out");
  fs::remove(err.string() + ".err");
  return r;
}

/// A WAL database with no -wal and no -shm (its writer closed it), file 0444 in a folder 0555:
/// SQLite cannot make the -shm a WAL reader needs. Root ignores permissions, so as root motopt runs
/// under setpriv without the capabilities that override them.
TEST_F(CliStoreTest, ReadOnlyDatabaseInAReadOnlyFolderCanBeQueriedShownAndExported) {
  std::string prefix;
  if (::geteuid() == 0) {
    if (std::system("setpriv --bounding-set=-dac_override,-dac_read_search -- true >/dev/null 2>&1") != 0)
      GTEST_SKIP() << "root, and setpriv cannot drop CAP_DAC_OVERRIDE here";
    prefix = "setpriv --bounding-set=-dac_override,-dac_read_search --";
  }
  const fs::path ro = dir_ / "ro";
  fs::create_directories(ro);
  const std::string db = (ro / "kick.sqlite").string();
  const KickCase k = store_kick_case(dir_, db);
  ASSERT_FALSE(fs::exists(db + "-wal"));
  ::chmod(db.c_str(), 0444);
  ::chmod(ro.c_str(), 0555);
  const std::string probe = prefix + " touch " + shell_quote((ro / "probe").string()) + " 2>/dev/null";
  ASSERT_NE(std::system(probe.c_str()), 0) << "the folder is writable: the test would prove nothing";
  const std::string before = slurp(db);

  const RunResult q = run_motopt_under(prefix, "query " + db + " \"SELECT status FROM cases\" --format csv");
  EXPECT_EQ(q.exit_code, 0) << q.err;
  EXPECT_EQ(q.out, "status\ndone\n");
  const RunResult show = run_motopt_under(prefix, "show " + db);
  EXPECT_EQ(show.exit_code, 0) << show.err;
  EXPECT_NE(show.out.find("1 study, 1 case (1 done)"), std::string::npos) << show.out;
  const std::string csv = (dir_ / "t.csv").string();
  const RunResult ex = run_motopt_under(prefix, "export " + db + " 1 --csv " + csv);
  EXPECT_EQ(ex.exit_code, 0) << ex.err;
  EXPECT_TRUE(fs::exists(csv));
  expect_one_line_error(run_motopt_under(prefix, "query " + db + " \"DELETE FROM cases\""), db + ": query refused");
  EXPECT_EQ(slurp(db), before);
  EXPECT_EQ(std::vector<fs::path>(fs::directory_iterator(ro), fs::directory_iterator()).size(), 1u);
  ::chmod(ro.c_str(), 0755);
  (void)k;
}

TEST_F(CliStoreTest, FilesThatAreNoResultsDatabaseAreRefusedUnchangedByEveryCommand) {
  // Each file in its own folder, to see that nothing appears next to it.
  auto in_dir = [&](const std::string& name) {
    fs::create_directories(dir_ / name);
    return (dir_ / name / (name + ".sqlite")).string();
  };
  std::vector<std::pair<std::string, std::string>> files;  // path, phrase
  files.emplace_back(in_dir("missing"), "no such results database");
  const std::string folder = in_dir("folder");
  fs::create_directories(folder);
  files.emplace_back(folder, "is a directory");
  const std::string empty = in_dir("empty");
  std::ofstream(empty).close();
  files.emplace_back(empty, "not a motopt results database (empty file)");
  const std::string text = in_dir("text");
  std::ofstream(text) << "name = \"not a database\"\n";
  files.emplace_back(text, "not a motopt results database");
  const std::string truncated = in_dir("truncated");
  {
    store_kick_case(dir_ / "truncated", truncated);
    const std::string full = slurp(truncated);
    std::ofstream(truncated, std::ios::binary | std::ios::trunc) << full.substr(0, full.size() / 2);
  }
  files.emplace_back(truncated, "not a motopt results database");
  const std::string header = in_dir("header");  // the first 100 bytes of one: a header, no pages
  {
    store_kick_case(dir_ / "header", header);
    const std::string full = slurp(header);
    std::ofstream(header, std::ios::binary | std::ios::trunc) << full.substr(0, 100);
  }
  files.emplace_back(header, "not a motopt results database");
  for (const char* mode : {"DELETE", "WAL"}) {
    const std::string foreign = in_dir(std::string("foreign_") + mode);
    sqlite3* raw = nullptr;
    ASSERT_EQ(sqlite3_open(foreign.c_str(), &raw), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(raw,
                           (std::string("PRAGMA journal_mode = ") + mode +
                            "; CREATE TABLE notes (a TEXT); INSERT INTO notes VALUES ('mine');")
                               .c_str(),
                           nullptr, nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(raw);
    files.emplace_back(foreign, "not a motopt results database");
  }
  const std::string v1 = in_dir("v1");
  {
    store::Database db = store::Database::open(v1, store::Access::kWrite);
  }
  {
    sqlite3* raw = nullptr;
    ASSERT_EQ(sqlite3_open(v1.c_str(), &raw), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(raw, "UPDATE meta SET value = '1' WHERE key = 'schema_version'", nullptr, nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(raw);
  }
  files.emplace_back(v1, "schema version 1, this motopt reads 2");

  const std::string csv = (dir_ / "t.csv").string();
  for (const auto& [path, phrase] : files) {
    SCOPED_TRACE(path);
    const fs::path folder_of = fs::path(path).parent_path();
    const auto before = files_in(folder_of);
    for (const std::string& cmd : {"query " + path + " \"SELECT 1\"", "show " + path, "export " + path + " 1 --csv " + csv}) {
      SCOPED_TRACE(cmd);
      expect_one_line_error(run_motopt(cmd), path + ": " + phrase);
      EXPECT_EQ(files_in(folder_of), before);
    }
  }
  EXPECT_FALSE(fs::exists(csv));
}

// ---------------------------------------------------------------------------------------------
// One runner per database

const std::string kTwo = "tests/data/studies/ci-two.toml";

TEST_F(CliStoreTest, RunRefusesADatabaseInUseWhateverPathNamesIt) {
  fill_fake_database();
  fs::create_symlink(db_path_, dir_ / "link.sqlite");
  fs::create_hard_link(db_path_, dir_ / "hard.sqlite");
  const std::string dirname = dir_.filename().string();
  const auto before = slurp(db_path_);
  const store::RunnerLock held(db_path_);  // as a running `motopt run` holds it
  for (const std::string& path :
       {db_path_, (dir_ / "link.sqlite").string(), (dir_ / "hard.sqlite").string(), (dir_ / "." / "r.sqlite").string(),
        (dir_ / ".." / dirname / "r.sqlite").string()}) {
    SCOPED_TRACE(path);
    expect_one_line_error(run_motopt("run " + kTwo + " --jobs 1 --quiet --db " + shell_quote(path)),
                          path + ": another motopt run is writing this database");
  }
  EXPECT_EQ(slurp(db_path_), before);
  EXPECT_FALSE(fs::exists(db_path_ + ".lock"));
}

TEST_F(CliStoreTest, RunDatabasePathsThatCannotBeUsedAreOneLineErrors) {
  std::ofstream(dir_ / "plain") << "a file\n";
  const std::string under_file = (dir_ / "plain" / "r.sqlite").string();
  expect_one_line_error(run_motopt("run " + kTwo + " --jobs 1 --quiet --db " + shell_quote(under_file)),
                        under_file + ": cannot create its folder");
  fs::create_directories(dir_ / "d.sqlite");
  const std::string folder = (dir_ / "d.sqlite").string();
  expect_one_line_error(run_motopt("run " + kTwo + " --jobs 1 --quiet --db " + shell_quote(folder)),
                        folder + ": is a directory");
  EXPECT_EQ(slurp(dir_ / "plain"), "a file\n");
  EXPECT_TRUE(fs::is_empty(dir_ / "d.sqlite"));
}

}  // namespace
}  // namespace motopt
