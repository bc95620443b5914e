// The results database (src/store/database.cpp): schema, idempotent registration, swept-field
// columns, one transaction per result, warm starts, and a clear InputError for every file that is
// not ours (corrupt, foreign, other schema version, locked) without touching it.
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>

#include "model/errors.hpp"
#include "store/database.hpp"
#include "store/runner_lock.hpp"
#include "cli_util.hpp"
#include "test_util.hpp"

namespace motopt::store {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// A fresh directory per test, removed afterwards.
class StoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::fresh_dir("store_test");
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string file(const std::string& name) const { return (dir_ / name).string(); }

  /// A single value of a query, as text ("" for NULL).
  static std::string scalar(Database& db, const std::string& sql) {
    const QueryTable t = db.query(sql);
    if (t.rows.empty() || t.rows[0].empty()) return "<no row>";
    return t.rows[0][0].value_or("");
  }

  /// Runs SQL on the file through a separate raw connection (another process's view).
  static void raw_exec(const std::string& path, const std::string& sql) {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
    char* err = nullptr;
    EXPECT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err), SQLITE_OK) << (err ? err : "");
    sqlite3_free(err);
    sqlite3_close(db);
  }

  fs::path dir_;
};

/// A case of a hand-made study: fields as TOML text, a resolved case that holds them.
study::StudyCase make_case(const std::string& grid, int index, double cr, int npj, const std::string& hash) {
  study::StudyCase c;
  c.grid = grid;
  c.index = index;
  if (grid == "cr")
    c.fields = {{"friction.cr", std::to_string(cr)}, {"criterion.type", "\"energy\""}};
  else
    c.fields = {{"motion.npj", std::to_string(npj)}};
  std::ostringstream toml;
  toml << "[friction]\ncr = " << std::to_string(cr) << "\n[motion]\nnpj = " << npj
       << "\n[criterion]\ntype = \"energy\"\n";
  c.case_toml = toml.str();
  c.hash = hash;
  return c;
}

/// Two grids: "cr" sweeps friction.cr (and a string field), "npj" sweeps motion.npj.
study::Study make_study() {
  study::Study s;
  s.file = "studies/fake.toml";
  s.name = "fake";
  s.description = "a hand-made study";
  s.text = "name = \"fake\"\n# the study file's text\n";
  s.swept_fields = {"friction.cr", "criterion.type", "motion.npj"};
  s.cases = {make_case("cr", 0, 10.0, 9, "00000000000000000000000000000aa1"),
             make_case("cr", 1, 100.0, 9, "00000000000000000000000000000aa2"),
             make_case("npj", 2, 50.0, 7, "00000000000000000000000000000bb1"),
             make_case("npj", 3, 50.0, 11, "00000000000000000000000000000bb2")};
  return s;
}

/// A result as the solver would give it, with values that do not round to short decimals.
solver::SolveResult fake_result(int n, int m, double energy) {
  solver::SolveResult r;
  r.status = "Solve_Succeeded";
  r.status_code = 0;
  r.optimal = true;
  r.iterations = 3;
  r.objective = energy;
  r.energy = energy;
  r.tf = 1.2345678901234567;
  r.primal_infeasibility = 1.5e-9;
  r.dual_infeasibility = 2.5e-7;
  r.n = n, r.m = m, r.nnz_jacobian = 7 * m;
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int k = 0; k < n; ++k) {
    r.x.push_back(g(rng));
    r.z_L.push_back(std::abs(g(rng)) * 1e-9);
    r.z_U.push_back(std::abs(g(rng)) * 1e-3);
  }
  for (int k = 0; k < m; ++k) r.lambda.push_back(g(rng) * 1e5);
  r.violations = {{"joint_limits", 1e-8, 3e-4}, {"contact", 2e-7, 1e-5}};
  r.time_total = 12.5, r.time_ipopt = 8.0, r.time_evaluations = 4.5;
  r.evaluations = 99;
  for (int k = 0; k < 3; ++k)
    r.log.push_back({k, k == 1, 10.0 - k, 1e-2 / (k + 1), 1e-1 / (k + 1), 0.1, 0.5, 0.01 * k});
  return r;
}

const std::vector<std::string> kJoints = {"J0", "J1", "J2"};

TEST_F(StoreTest, NewDatabaseHasMetaSchemaVersionAndWalJournal) {
  Database db = Database::open(file("r.sqlite"), Access::kWrite);
  EXPECT_EQ(scalar(db, "SELECT value FROM meta WHERE key = 'application'"), "motopt");
  EXPECT_EQ(scalar(db, "SELECT value FROM meta WHERE key = 'schema_version'"), std::to_string(kSchemaVersion));
  EXPECT_EQ(scalar(db, "SELECT * FROM pragma_journal_mode"), "wal");
  EXPECT_EQ(scalar(db, "SELECT * FROM pragma_foreign_keys"), "1");
  for (const char* t : {"studies", "cases", "study_cases", "results", "iterations", "trajectories", "sensitivities"})
    EXPECT_EQ(scalar(db, std::string("SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = '") + t + "'"),
              "1")
        << t;
  EXPECT_EQ(
      scalar(db,
             "SELECT count(*) FROM sqlite_master WHERE type = 'index' AND name IN ('cases_status', 'iterations_case')"),
      "2");
}

TEST_F(StoreTest, ReopeningAnExistingDatabaseKeepsItsContents) {
  {
    Database db = Database::open(file("r.sqlite"), Access::kWrite);
    db.register_cases(db.begin_study(make_study()), make_study());
  }
  Database db = Database::open(file("r.sqlite"), Access::kReadOnly);
  EXPECT_EQ(scalar(db, "SELECT count(*) FROM cases"), "4");
}

TEST_F(StoreTest, BeginStudyRecordsFileTextVersionHostAndUtcStart) {
  Database db = Database::open(file("r.sqlite"), Access::kWrite);
  const study::Study s = make_study();
  const int64_t id = db.begin_study(s);
  const QueryTable t =
      db.query("SELECT name, file, text, motopt_version, git_commit, host, started_at FROM studies WHERE id = " +
               std::to_string(id));
  ASSERT_EQ(t.rows.size(), 1u);
  EXPECT_EQ(*t.rows[0][0], "fake");
  EXPECT_EQ(*t.rows[0][1], s.file);
  EXPECT_EQ(*t.rows[0][2], s.text);
  EXPECT_FALSE(t.rows[0][3]->empty());
  EXPECT_FALSE(t.rows[0][4]->empty());
  EXPECT_FALSE(t.rows[0][5]->empty());
  const std::string& started = *t.rows[0][6];  // 2024-05-01T12:34:56.789Z
  ASSERT_EQ(started.size(), 24u) << started;
  EXPECT_EQ(started[10], 'T');
  EXPECT_EQ(started.back(), 'Z');
}

TEST_F(StoreTest, RegisterCasesIsIdempotentAndKeepsDoneStatus) {
  Database db = Database::open(file("r.sqlite"), Access::kWrite);
  const study::Study s = make_study();
  db.register_cases(db.begin_study(s), s);
  EXPECT_EQ(scalar(db, "SELECT count(*) FROM cases"), "4");
  EXPECT_EQ(db.status(s.cases[0].hash), "pending");
  db.mark_running(s.cases[0].hash);
  db.record_result(s.cases[0].hash, fake_result(5, 4, 1.5), kJoints, 9, "", 13.0);
  db.record_failure(s.cases[1].hash, "timeout", 900.0);

  const int64_t second = db.begin_study(s);  // the same study: the same row
  db.register_cases(second, s);
  db.register_cases(second, s);  // twice in the same run as well
  EXPECT_EQ(scalar(db, "SELECT count(*) FROM cases"), "4");
  EXPECT_EQ(db.status(s.cases[0].hash), "done");
  EXPECT_EQ(db.status(s.cases[1].hash), "failed");
  EXPECT_EQ(scalar(db, "SELECT count(*) FROM results"), "1");
  EXPECT_EQ(scalar(db, "SELECT count(*) FROM studies"), "1");
  EXPECT_EQ(scalar(db, "SELECT count(*) FROM study_cases WHERE study_id = " + std::to_string(second)), "4");
  EXPECT_EQ(scalar(db, "SELECT count(*) FROM study_cases"), "4");
  EXPECT_FALSE(db.status("ffffffffffffffffffffffffffffffff").has_value());
}

TEST_F(StoreTest, SweptFieldsAreColumnsHoldingTypedValues) {
  Database db = Database::open(file("r.sqlite"), Access::kWrite);
  const study::Study s = make_study();
  db.register_cases(db.begin_study(s), s);
  const QueryTable t = db.query(
      "SELECT \"friction.cr\", typeof(\"friction.cr\"), \"motion.npj\", typeof(\"motion.npj\"), \"criterion.type\", "
      "typeof(\"criterion.type\"), fields FROM cases ORDER BY study_index");
  ASSERT_EQ(t.rows.size(), 4u);
  EXPECT_EQ(*t.rows[0][0], "10");
  EXPECT_EQ(*t.rows[0][1], "real");
  EXPECT_EQ(*t.rows[1][0], "100");
  EXPECT_EQ(*t.rows[0][4], "energy");  // quotes stripped
  EXPECT_EQ(*t.rows[0][5], "text");
  EXPECT_EQ(*t.rows[2][2], "7");
  EXPECT_EQ(*t.rows[2][3], "integer");
  EXPECT_EQ(*t.rows[3][2], "11");
  // A field the case's grid does not sweep holds the case's own (base) value.
  EXPECT_EQ(*t.rows[0][2], "9");
  EXPECT_EQ(*t.rows[0][3], "integer");
  EXPECT_EQ(*t.rows[2][0], "50");
  // fields: the grid's swept paths → JSON values.
  const nlohmann::json f0 = nlohmann::json::parse(*t.rows[0][6]);
  EXPECT_EQ(f0.size(), 2u);
  EXPECT_DOUBLE_EQ(f0.at("friction.cr").get<double>(), 10.0);
  EXPECT_EQ(f0.at("criterion.type").get<std::string>(), "energy");
  EXPECT_EQ(nlohmann::json::parse(*t.rows[2][6]).at("motion.npj").get<int>(), 7);
}

TEST_F(StoreTest, SweptFieldOfALaterStudyIsAddedAndFilledForEarlierCases) {
  Database db = Database::open(file("r.sqlite"), Access::kWrite);
  const study::Study s = make_study();
  db.register_cases(db.begin_study(s), s);
  study::Study later;
  later.file = "studies/later.toml";
  later.name = "later";
  later.swept_fields = {"friction.ud_scale", "with \"quotes\" and 'apostrophes'"};
  study::StudyCase c;
  c.grid = "ud";
  c.fields = {{"friction.ud_scale", "0.5"}, {"with \"quotes\" and 'apostrophes'", "3"}};
  c.case_toml = "[friction]\nud_scale = 0.5\ncr = 50.0\n";
  c.hash = "0000000000000000000000000000ccc1";
  later.cases = {c};
  db.register_cases(db.begin_study(later), later);
  EXPECT_EQ(scalar(db, "SELECT \"friction.ud_scale\" FROM cases WHERE hash = '" + c.hash + "'"), "0.5");
  EXPECT_EQ(scalar(db, "SELECT \"with \"\"quotes\"\" and 'apostrophes'\" FROM cases WHERE hash = '" + c.hash + "'"),
            "3");
  // The earlier cases' TOML has no ud_scale: NULL; their friction.cr is unchanged.
  EXPECT_EQ(scalar(db, "SELECT count(*) FROM cases WHERE \"friction.ud_scale\" IS NULL"), "4");
  EXPECT_EQ(scalar(db, "SELECT \"friction.cr\" FROM cases WHERE hash = '" + c.hash + "'"), "");  // not swept by 'later'

  // A third study sweeping friction.cr fills it for the later case from its TOML.
  study::Study third = later;
  third.swept_fields = {"friction.cr"};
  third.cases[0].fields = {};
  db.register_cases(db.begin_study(third), third);
  EXPECT_EQ(scalar(db, "SELECT \"friction.cr\" FROM cases WHERE hash = '" + c.hash + "'"), "50");
}

TEST_F(StoreTest, SweptFieldNamedLikeAFixedColumnIsRejected) {
  Database db = Database::open(file("r.sqlite"), Access::kWrite);
  study::Study s = make_study();
  s.swept_fields.push_back("Status");
  try {
    db.register_cases(db.begin_study(s), s);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'Status'"), std::string::npos) << e.what();
  }
  EXPECT_EQ(scalar(db, "SELECT count(*) FROM cases"), "0");  // the whole registration rolled back
}

TEST_F(StoreTest, RecordResultWritesEveryTableInOneTransaction) {
  Database db = Database::open(file("r.sqlite"), Access::kWrite);
  const study::Study s = make_study();
  db.register_cases(db.begin_study(s), s);
  const std::string& h = s.cases[2].hash;
  db.mark_running(h);
  const solver::SolveResult r = fake_result(5, 4, 239.7);
  db.record_result(h, r, kJoints, 7, s.cases[3].hash, 14.25);

  const std::string id = scalar(db, "SELECT id FROM cases WHERE hash = '" + h + "'");
  const QueryTable res = db.query(
      "SELECT ipopt_status, status_code, optimal, iterations, energy, objective, tf, primal_infeasibility, "
      "dual_infeasibility, violation_instants, violation_dense, violations_json, time_total, time_ipopt, "
      "time_evaluations, evaluations, n_variables, n_constraints, jacobian_nonzeros FROM results WHERE case_id = " +
      id);
  ASSERT_EQ(res.rows.size(), 1u);
  const auto& row = res.rows[0];
  EXPECT_EQ(*row[0], "Solve_Succeeded");
  EXPECT_EQ(*row[1], "0");
  EXPECT_EQ(*row[2], "1");
  EXPECT_EQ(*row[3], "3");
  EXPECT_EQ(std::stod(*row[4]), 239.7);
  EXPECT_EQ(std::stod(*row[6]), r.tf);  // REALs are printed to round-trip
  EXPECT_EQ(std::stod(*row[9]), 2e-7);  // worst family at the instants
  EXPECT_EQ(std::stod(*row[10]), 3e-4);
  const nlohmann::json v = nlohmann::json::parse(*row[11]);
  EXPECT_EQ(v.at("joint_limits").at("dense").get<double>(), 3e-4);
  EXPECT_EQ(v.at("contact").at("at_instants").get<double>(), 2e-7);
  EXPECT_EQ(v.size(), 2u);
  EXPECT_EQ(*row[12], "12.5");
  EXPECT_EQ(*row[15], "99");
  EXPECT_EQ(*row[16], "5");
  EXPECT_EQ(*row[17], "4");
  EXPECT_EQ(*row[18], "28");

  const QueryTable it =
      db.query("SELECT iter, restoration, objective, wall FROM iterations WHERE case_id = " + id + " ORDER BY iter");
  ASSERT_EQ(it.rows.size(), 3u);
  EXPECT_EQ(*it.rows[1][1], "1");
  EXPECT_EQ(*it.rows[2][2], "8");
  const QueryTable tr = db.query("SELECT joints, npj, tf, x FROM trajectories WHERE case_id = " + id);
  ASSERT_EQ(tr.rows.size(), 1u);
  EXPECT_EQ(nlohmann::json::parse(*tr.rows[0][0]).get<std::vector<std::string>>(), kJoints);
  EXPECT_EQ(*tr.rows[0][1], "7");
  EXPECT_EQ(nlohmann::json::parse(*tr.rows[0][3]).size(), 5u);

  const QueryTable c = db.query(
      "SELECT status, warm_start_from, wall_time, attempts, finished_at IS NOT NULL FROM cases WHERE id = " + id);
  EXPECT_EQ(*c.rows[0][0], "done");
  EXPECT_EQ(*c.rows[0][1], s.cases[3].hash);
  EXPECT_EQ(*c.rows[0][2], "14.25");
  EXPECT_EQ(*c.rows[0][3], "1");
  EXPECT_EQ(*c.rows[0][4], "1");
  // The view joins each case with its result.
  EXPECT_EQ(scalar(db, "SELECT energy FROM case_results WHERE \"motion.npj\" = 7"), "239.7");

  // Recording again (a rerun) replaces the rows instead of adding to them.
  db.record_result(h, fake_result(5, 4, 200.0), kJoints, 7, "", 10.0);
  EXPECT_EQ(scalar(db, "SELECT count(*) FROM iterations WHERE case_id = " + id), "3");
  EXPECT_EQ(scalar(db, "SELECT energy FROM results WHERE case_id = " + id), "200");
  EXPECT_EQ(scalar(db, "SELECT warm_start_from IS NULL FROM cases WHERE id = " + id), "1");
}

TEST_F(StoreTest, RecordResultFailingHalfwayLeavesNothingBehind) {
  Database db = Database::open(file("r.sqlite"), Access::kWrite);
  const study::Study s = make_study();
  db.register_cases(db.begin_study(s), s);
  db.mark_running(s.cases[0].hash);
  // The trajectory insert, after the result and iteration rows, fails.
  raw_exec(db.path(), "CREATE TRIGGER no_trajectories BEFORE INSERT ON trajectories BEGIN SELECT RAISE(ABORT, 'refused'); END");
  EXPECT_ANY_THROW(db.record_result(s.cases[0].hash, fake_result(5, 4, 1.0), kJoints, 9, "", 1.0));
  EXPECT_EQ(scalar(db, "SELECT count(*) FROM results"), "0");
  EXPECT_EQ(scalar(db, "SELECT count(*) FROM iterations"), "0");
  EXPECT_EQ(db.status(s.cases[0].hash), "running");
  raw_exec(db.path(), "DROP TRIGGER no_trajectories");
  db.record_result(s.cases[0].hash, fake_result(5, 4, 1.0), kJoints, 9, "", 1.0);  // the connection is usable
  EXPECT_EQ(db.status(s.cases[0].hash), "done");
}

TEST_F(StoreTest, SensitivitiesAreStoredWithTheResultReplacedWithItAndDroppedWhenItFails) {
  Database db = Database::open(file("r.sqlite"), Access::kWrite);
  const study::Study s = make_study();
  db.register_cases(db.begin_study(s), s);
  const std::string& h = s.cases[0].hash;
  solver::SolveResult r = fake_result(5, 4, 7.5);
  r.sensitivities = {{"friction.cr", -1.1533694720000001e-3, "lagrangian_central_difference", true, ""},
                     {"friction.ud_scale", 0.1 + 0.2, "lagrangian_one_sided_difference", false,
                      "1 weakly active bound (joint_limits 1); friction.ud_scale = -6.05545445e-06 is refused (…)"},
                     {"motion.npj", std::nan(""), "", false, "'motion.npj' is not a floating-point number"}};
  db.record_result(h, r, kJoints, 9, "", 1.0);
  const std::string id = scalar(db, "SELECT id FROM cases WHERE hash = '" + h + "'");
  const QueryTable t = db.query("SELECT field, value, method, regular, note, typeof(value), typeof(method) "
                                "FROM sensitivities WHERE case_id = " + id + " ORDER BY field");
  ASSERT_EQ(t.rows.size(), 3u);
  EXPECT_EQ(std::stod(*t.rows[0][1]), r.sensitivities[0].value);  // the same double
  EXPECT_EQ(std::stod(*t.rows[1][1]), 0.1 + 0.2);
  EXPECT_EQ(*t.rows[0][2], "lagrangian_central_difference");
  EXPECT_EQ(*t.rows[0][3], "1");
  EXPECT_EQ(*t.rows[1][3], "0");
  EXPECT_EQ(*t.rows[1][4], r.sensitivities[1].note);
  EXPECT_EQ(*t.rows[2][5], "null");  // no value: NULL, and no method
  EXPECT_EQ(*t.rows[2][6], "null");
  // find_case reads them back as they were.
  const StoredCase back = db.find_case(id);
  ASSERT_EQ(back.sensitivities.size(), 3u);
  for (size_t k = 0; k < 3; ++k) {
    const solver::Sensitivity& a = back.sensitivities[k];
    const solver::Sensitivity& b = r.sensitivities[k];
    EXPECT_EQ(a.field, b.field);
    EXPECT_TRUE(a.value == b.value || (std::isnan(a.value) && std::isnan(b.value))) << a.field;
    EXPECT_EQ(a.method, b.method);
    EXPECT_EQ(a.regular, b.regular);
    EXPECT_EQ(a.note, b.note);
  }

  // Solved again with other fields: the old rows go.
  solver::SolveResult again = fake_result(5, 4, 7.0);
  again.sensitivities = {{"contact.mu", 2.5, "lagrangian_central_difference", true, ""}};
  db.record_result(h, again, kJoints, 9, "", 1.0);
  EXPECT_EQ(scalar(db, "SELECT group_concat(field) FROM sensitivities WHERE case_id = " + id), "contact.mu");

  // A write of the sensitivities that fails (last of the transaction) leaves the previous result whole.
  raw_exec(db.path(), "CREATE TRIGGER no_sensitivities BEFORE INSERT ON sensitivities BEGIN SELECT RAISE(ABORT, 'refused'); END");
  EXPECT_ANY_THROW(db.record_result(h, r, kJoints, 9, "", 1.0));
  EXPECT_EQ(scalar(db, "SELECT group_concat(field) FROM sensitivities WHERE case_id = " + id), "contact.mu");
  EXPECT_EQ(scalar(db, "SELECT energy FROM results WHERE case_id = " + id), "7");
  raw_exec(db.path(), "DROP TRIGGER no_sensitivities");

  // A later attempt that fails removes them with the result.
  db.mark_running(h);
  db.record_failure(h, "timeout", 2.0);
  EXPECT_EQ(scalar(db, "SELECT count(*) FROM sensitivities"), "0");
}

TEST_F(StoreTest, NonFiniteNumbersAreStoredAsNull) {
  Database db = Database::open(file("r.sqlite"), Access::kWrite);
  const study::Study s = make_study();
  db.register_cases(db.begin_study(s), s);
  solver::SolveResult r = fake_result(3, 2, std::nan(""));
  r.x[1] = std::numeric_limits<double>::infinity();
  db.record_result(s.cases[0].hash, r, kJoints, 9, "", 1.0);
  EXPECT_EQ(scalar(db, "SELECT energy IS NULL FROM results"), "1");
  const auto w = db.warm_start(s.cases[0].hash);
  ASSERT_TRUE(w.has_value());
  EXPECT_TRUE(std::isnan(w->x[1]));  // JSON has no infinity: null, read back as NaN
  EXPECT_EQ(w->x[0], r.x[0]);
}

TEST_F(StoreTest, UnknownHashIsALogicError) {
  Database db = Database::open(file("r.sqlite"), Access::kWrite);
  const study::Study s = make_study();
  db.register_cases(db.begin_study(s), s);
  const std::string unknown = "ffffffffffffffffffffffffffffffff";
  EXPECT_THROW(db.record_result(unknown, fake_result(3, 2, 1.0), kJoints, 9, "", 1.0), std::logic_error);
  EXPECT_THROW(db.record_failure(unknown, "x", 1.0), std::logic_error);
  EXPECT_THROW(db.mark_running(unknown), std::logic_error);
  EXPECT_THROW(db.mark_pending(unknown), std::logic_error);
  EXPECT_EQ(scalar(db, "SELECT count(*) FROM results"), "0");
  EXPECT_FALSE(db.warm_start(unknown).has_value());
}

TEST_F(StoreTest, RecordFailureKeepsTheReasonAndDropsAnOldResult) {
  Database db = Database::open(file("r.sqlite"), Access::kWrite);
  const study::Study s = make_study();
  db.register_cases(db.begin_study(s), s);
  const std::string& h = s.cases[1].hash;
  db.record_result(h, fake_result(3, 2, 1.0), kJoints, 9, "", 1.0);
  db.mark_running(h);
  db.record_failure(h, "worker ended without a result (signal 9)", 42.0);
  EXPECT_EQ(db.status(h), "failed");
  EXPECT_EQ(scalar(db, "SELECT reason FROM cases WHERE hash = '" + h + "'"),
            "worker ended without a result (signal 9)");
  EXPECT_EQ(scalar(db, "SELECT wall_time FROM cases WHERE hash = '" + h + "'"), "42");
  EXPECT_EQ(scalar(db, "SELECT count(*) FROM results"), "0");
  EXPECT_EQ(scalar(db, "SELECT count(*) FROM trajectories"), "0");
  EXPECT_FALSE(db.warm_start(h).has_value());
}

TEST_F(StoreTest, ResetRunningSetsRunningCasesBackToPending) {
  Database db = Database::open(file("r.sqlite"), Access::kWrite);
  const study::Study s = make_study();
  db.register_cases(db.begin_study(s), s);
  db.mark_running(s.cases[0].hash);
  db.mark_running(s.cases[1].hash);
  db.mark_running(s.cases[2].hash);
  db.record_result(s.cases[2].hash, fake_result(3, 2, 1.0), kJoints, 9, "", 1.0);
  EXPECT_EQ(db.reset_running(), 2);
  EXPECT_EQ(db.status(s.cases[0].hash), "pending");
  EXPECT_EQ(db.status(s.cases[1].hash), "pending");
  EXPECT_EQ(db.status(s.cases[2].hash), "done");
  EXPECT_EQ(db.reset_running(), 0);
  db.mark_running(s.cases[0].hash);
  EXPECT_EQ(scalar(db, "SELECT attempts FROM cases WHERE hash = '" + s.cases[0].hash + "'"), "2");
  db.mark_pending(s.cases[0].hash);
  EXPECT_EQ(db.status(s.cases[0].hash), "pending");
}

TEST_F(StoreTest, WarmStartRoundTripsVariablesAndMultipliersExactly) {
  Database db = Database::open(file("r.sqlite"), Access::kWrite);
  const study::Study s = make_study();
  db.register_cases(db.begin_study(s), s);
  const solver::SolveResult r = fake_result(151, 400, 83.7);
  db.record_result(s.cases[0].hash, r, kJoints, 9, "", 1.0);
  EXPECT_FALSE(db.warm_start(s.cases[1].hash).has_value());  // pending: nothing stored
  const auto w = db.warm_start(s.cases[0].hash);
  ASSERT_TRUE(w.has_value());
  EXPECT_EQ(w->x, r.x);
  EXPECT_EQ(w->z_L, r.z_L);
  EXPECT_EQ(w->z_U, r.z_U);
  EXPECT_EQ(w->lambda, r.lambda);
}

TEST_F(StoreTest, QueryReturnsColumnsTypesAndRejectsBadSql) {
  Database db = Database::open(file("r.sqlite"), Access::kWrite);
  const QueryTable t = db.query("SELECT 1 AS a, 0.1 AS b, 'x' AS c, NULL AS d, x'00ff' AS e");
  ASSERT_EQ(t.columns, (std::vector<std::string>{"a", "b", "c", "d", "e"}));
  EXPECT_EQ(t.types[0], (std::vector<ValueType>{ValueType::kInteger, ValueType::kReal, ValueType::kText,
                                                ValueType::kNull, ValueType::kBlob}));
  EXPECT_EQ(*t.rows[0][1], "0.1");
  EXPECT_FALSE(t.rows[0][3].has_value());
  EXPECT_EQ(*t.rows[0][4], "x'00ff'");
  try {
    db.query("SELEC nonsense");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("SQL error"), std::string::npos) << e.what();
  }
  EXPECT_THROW(db.query("SELECT * FROM no_such_table"), InputError);
  // A quoted name that is no column (a field no study swept) is an error, not the string "…".
  EXPECT_THROW(db.query("SELECT \"motion.npj\" FROM cases"), InputError);
  EXPECT_THROW(db.query("  "), InputError);
}

TEST_F(StoreTest, FindCaseByIdOrUniqueHashPrefix) {
  Database db = Database::open(file("r.sqlite"), Access::kWrite);
  const study::Study s = make_study();
  db.register_cases(db.begin_study(s), s);
  db.record_result(s.cases[2].hash, fake_result(3, 2, 1.0), kJoints, 7, "", 1.0);
  const StoredCase byid = db.find_case("3");
  EXPECT_EQ(byid.hash, s.cases[2].hash);
  ASSERT_TRUE(byid.trajectory.has_value());
  EXPECT_EQ(byid.trajectory->npj, 7);
  EXPECT_EQ(byid.trajectory->joints, kJoints);
  EXPECT_EQ(byid.case_toml, s.cases[2].case_toml);
  const StoredCase byhash = db.find_case("00000000000000000000000000000BB2");  // any case
  EXPECT_EQ(byhash.id, 4);
  EXPECT_FALSE(byhash.trajectory.has_value());
  EXPECT_THROW(db.find_case("99"), InputError);          // no such id
  EXPECT_THROW(db.find_case("abc"), InputError);         // too short a prefix
  EXPECT_THROW(db.find_case("0000000000"), InputError);  // ambiguous
  EXPECT_THROW(db.find_case("fffffff"), InputError);     // no such hash
}

TEST_F(StoreTest, StudySummariesCountStatusesAndTakeMedians) {
  Database db = Database::open(file("r.sqlite"), Access::kWrite);
  const study::Study s = make_study();
  db.register_cases(db.begin_study(s), s);
  solver::SolveResult a = fake_result(3, 2, 10.0), b = fake_result(3, 2, 30.0), c = fake_result(3, 2, 20.0);
  b.optimal = false;
  a.iterations = 100, b.iterations = 300, c.iterations = 200;
  db.record_result(s.cases[0].hash, a, kJoints, 9, "", 1.0);
  db.record_result(s.cases[1].hash, b, kJoints, 9, "", 1.0);
  db.record_result(s.cases[2].hash, c, kJoints, 9, "", 1.0);
  db.record_failure(s.cases[3].hash, "timeout", 1.0);
  const auto sums = db.study_summaries();
  ASSERT_EQ(sums.size(), 1u);
  const StudySummary& x = sums[0];
  EXPECT_EQ(x.name, "fake");
  EXPECT_EQ(x.cases, 4);
  EXPECT_EQ(x.by_status.at("done"), 3);
  EXPECT_EQ(x.by_status.at("failed"), 1);
  EXPECT_EQ(x.optimal, 2);
  EXPECT_EQ(x.energy.count, 3);
  EXPECT_EQ(x.energy.min, 10.0);
  EXPECT_EQ(x.energy.median, 20.0);
  EXPECT_EQ(x.energy.max, 30.0);
  EXPECT_EQ(x.iterations.median, 200.0);
  ASSERT_EQ(x.grids.size(), 2u);
  EXPECT_EQ(x.grids[0], (std::pair<std::string, int>{"cr", 2}));
}

// --- Files that are not ours -------------------------------------------------------------------

/// open() throws InputError whose message starts with the file and contains `phrase`.
void expect_open_error(const std::string& path, bool create, const std::string& phrase) {
  try {
    Database::open(path, create ? Access::kWrite : Access::kReadOnly);
    FAIL() << "expected InputError for " << path;
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind(path + ": ", 0), 0u) << msg;
    EXPECT_NE(msg.find(phrase), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
}

TEST_F(StoreTest, CorruptFileIsNotAMotoptDatabase) {
  const std::string path = file("corrupt.sqlite");
  {
    std::mt19937 rng(11);
    std::ofstream out(path, std::ios::binary);
    for (int k = 0; k < 8192; ++k) out.put(static_cast<char>(rng() & 0xff));
  }
  const std::string before = slurp(path);
  expect_open_error(path, false, "not a motopt results database");
  expect_open_error(path, true, "not a motopt results database");
  EXPECT_EQ(slurp(path), before);
}

TEST_F(StoreTest, ForeignSqliteDatabaseIsRejectedAndNotModified) {
  const std::string path = file("foreign.sqlite");
  raw_exec(path, "CREATE TABLE foo (a INTEGER); INSERT INTO foo VALUES (1);");
  const std::string before = slurp(path);
  expect_open_error(path, true, "not a motopt results database");
  expect_open_error(path, false, "not a motopt results database");
  EXPECT_EQ(slurp(path), before);
  EXPECT_FALSE(fs::exists(path + "-wal"));
}

TEST_F(StoreTest, DatabaseOfAnotherApplicationIsRejected) {
  const std::string path = file("other.sqlite");
  raw_exec(path,
           "CREATE TABLE meta (key TEXT, value TEXT); INSERT INTO meta VALUES ('application', 'other'), "
           "('schema_version', '1');");
  expect_open_error(path, true, "not a motopt results database");
}

TEST_F(StoreTest, OtherSchemaVersionIsRejectedNamingBothVersions) {
  // A file of version 1 (before the sensitivities table) and one of a later version: refused, not migrated.
  for (const char* v : {"1", "3"}) {
    const std::string path = file(std::string("v") + v + ".sqlite");
    Database::open(path, Access::kWrite);
    raw_exec(path, std::string("UPDATE meta SET value = '") + v + "' WHERE key = 'schema_version'");
    const std::string before = slurp(path);
    expect_open_error(path, false, std::string("schema version ") + v + ", this motopt reads 2");
    expect_open_error(path, true, std::string("schema version ") + v + ", this motopt reads 2");
    EXPECT_EQ(slurp(path), before);
  }
}

TEST_F(StoreTest, Version2WithoutTheSensitivitiesTableIsRejected) {
  const std::string path = file("v2_damaged.sqlite");
  Database::open(path, Access::kWrite);
  raw_exec(path, "DROP TABLE sensitivities");
  expect_open_error(path, false, "table 'sensitivities' is missing");
}

TEST_F(StoreTest, EmptyFileIsRejectedUnlessCreating) {
  const std::string path = file("empty.sqlite");
  std::ofstream(path).close();
  expect_open_error(path, false, "not a motopt results database");
  Database db = Database::open(path, Access::kWrite);
  EXPECT_EQ(scalar(db, "SELECT value FROM meta WHERE key = 'application'"), "motopt");
  expect_open_error(file("missing.sqlite"), false, "no such results database");
}

TEST_F(StoreTest, LockedDatabaseIsReportedAfterTheBusyTimeout) {
  const std::string path = file("locked.sqlite");
  Database::open(path, Access::kWrite);
  sqlite3* other = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &other), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(other, "BEGIN EXCLUSIVE", nullptr, nullptr, nullptr), SQLITE_OK);
  // WAL: readers are not blocked by a writer; a second writer is.
  EXPECT_NO_THROW(Database::open(path, Access::kReadOnly));
  const auto t0 = std::chrono::steady_clock::now();
  expect_open_error(path, true, "database is locked by another process");
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GE(waited, 0.9 * kBusyTimeoutMs / 1000.0);
  sqlite3_exec(other, "ROLLBACK", nullptr, nullptr, nullptr);
  sqlite3_close(other);
  EXPECT_NO_THROW(Database::open(path, Access::kReadOnly));
}


// --- Read-only access --------------------------------------------------------------------------

/// The files next to a database that SQLite may make.
std::vector<std::string> sidecars(const std::string& path) {
  std::vector<std::string> out;
  for (const char* s : {"-wal", "-shm", "-journal"})
    if (fs::exists(path + s)) out.push_back(path + s);
  return out;
}

TEST_F(StoreTest, ReadOnlyOpenCreatesNothingAndLeavesNoWalBehind) {
  expect_open_error(file("missing.sqlite"), false, "no such results database");
  EXPECT_FALSE(fs::exists(file("missing.sqlite")));
  expect_open_error(dir_.string(), false, "is a directory");
  const std::string path = file("r.sqlite");
  {
    Database db = Database::open(path, Access::kWrite);
    db.register_cases(db.begin_study(make_study()), make_study());
  }
  ASSERT_TRUE(sidecars(path).empty());
  const std::string before = slurp(path);
  {
    Database db = Database::open(path, Access::kReadOnly);
    EXPECT_EQ(scalar(db, "SELECT count(*) FROM cases"), "4");
    EXPECT_EQ(db.study_summaries().size(), 1u);
    EXPECT_EQ(db.find_case("1").id, 1);
    EXPECT_THROW(db.mark_running(make_study().cases[0].hash), InputError);  // SQLite refuses the write
  }
  EXPECT_EQ(slurp(path), before);
  EXPECT_TRUE(sidecars(path).empty());
  // While a writer has it open, its -wal and -shm stay.
  Database writer = Database::open(path, Access::kWrite);
  EXPECT_EQ(scalar(writer, "SELECT count(*) FROM cases"), "4");
  { Database reader = Database::open(path, Access::kReadOnly); }
  EXPECT_TRUE(fs::exists(path + "-wal"));
  EXPECT_EQ(scalar(writer, "SELECT count(*) FROM studies"), "1");
}


TEST_F(StoreTest, QueryRunsOnlyOneReadOnlyStatementOnEitherAccess) {
  const std::string path = file("r.sqlite");
  {
    Database db = Database::open(path, Access::kWrite);
    db.register_cases(db.begin_study(make_study()), make_study());
  }
  const std::string before = slurp(path);
  for (const Access access : {Access::kReadOnly, Access::kWrite}) {
    Database db = Database::open(path, access);
    for (const auto& sql : test::hostile_sql(file("other.sqlite"), file("copy.sqlite"))) {
      SCOPED_TRACE(sql);
      try {
        db.query(sql);
        ADD_FAILURE() << "expected InputError";
      } catch (const InputError& e) {
        const std::string msg = e.what();
        EXPECT_TRUE(msg.rfind(path + ": query refused: ", 0) == 0 || msg.rfind(path + ": SQL error: ", 0) == 0) << msg;
        EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
      }
    }
    EXPECT_EQ(scalar(db, "SELECT count(*) FROM cases"), "4");
    EXPECT_EQ(scalar(db, "SELECT count(*) FROM sqlite_temp_master"), "0");
  }
  EXPECT_EQ(slurp(path), before);
  EXPECT_TRUE(sidecars(path).empty());
}

TEST_F(StoreTest, QueryAllowsSelectsCommentsSchemaPragmasAndTableFunctions) {
  const std::string path = file("r.sqlite");
  { Database::open(path, Access::kWrite); }
  Database db = Database::open(path, Access::kReadOnly);
  EXPECT_EQ(scalar(db, "SELECT 7;"), "7");
  EXPECT_EQ(scalar(db, "/* lead */ SELECT 7 ; -- trailing\n ;  "), "7");
  EXPECT_EQ(scalar(db, "WITH RECURSIVE c(x) AS (SELECT 1 UNION ALL SELECT x + 1 FROM c LIMIT 5) SELECT sum(x) FROM c"),
            "15");
  EXPECT_EQ(scalar(db, "SELECT count(*) FROM pragma_table_info('cases')"), "13");
  EXPECT_EQ(db.query("SELECT * FROM pragma_table_info('cases')").rows.size(), 13u);
  EXPECT_EQ(db.query("PRAGMA table_info(results)").rows.size(), 20u);
  EXPECT_EQ(scalar(db, "SELECT count(*) FROM pragma_index_list('cases')"), "2");  // hash UNIQUE, status
  EXPECT_EQ(db.query("SELECT * FROM json_each('[1, 2, 3]')").rows.size(), 3u);
  EXPECT_EQ(scalar(db, "SELECT * FROM pragma_journal_mode"), "wal");  // settings read without a value
  EXPECT_EQ(scalar(db, "SELECT * FROM pragma_user_version"), "0");
  EXPECT_EQ(scalar(db, "SELECT count(*) FROM case_results"), "0");
}

TEST_F(StoreTest, QueryStopsAtItsTimeoutRowLimitAndValueLength) {
  const std::string path = file("r.sqlite");
  { Database::open(path, Access::kWrite); }
  Database db = Database::open(path, Access::kReadOnly);
  const std::string endless = "WITH RECURSIVE c(x) AS (SELECT 1 UNION ALL SELECT x + 1 FROM c) SELECT count(*) FROM c";
  auto expect_error = [&](const std::string& sql, const QueryLimits& limits, const std::string& phrase) {
    try {
      db.query(sql, limits);
      ADD_FAILURE() << "expected InputError for " << sql;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(phrase), std::string::npos) << e.what();
    }
  };
  expect_error(endless, {0.2, 10}, path + ": query stopped after the 0.2 s limit (--timeout)");
  const std::string rows = "WITH RECURSIVE c(x) AS (SELECT 1 UNION ALL SELECT x + 1 FROM c LIMIT 11) SELECT x FROM c";
  expect_error(rows, {60.0, 10}, path + ": query returns more than 10 rows (--max-rows");
  EXPECT_EQ(db.query(rows, {60.0, 11}).rows.size(), 11u);
  expect_error("SELECT zeroblob(" + std::to_string(kMaxValueBytes + 1) + ")", {}, "too big");
  expect_error("SELECT 1", {0.0, 10}, "--timeout");
  expect_error("SELECT 1", {std::nan(""), 10}, "--timeout");
  expect_error("SELECT 1", {1.0, 0}, "--max-rows");
  EXPECT_EQ(scalar(db, "SELECT 1"), "1");  // the connection is usable afterwards
}

/// A WAL database, closed (no -wal, no -shm), in a read-only directory: SQLite cannot make the
/// -shm a WAL reader needs. Root ignores permissions: the CLI test covers it with capabilities
/// dropped.
TEST_F(StoreTest, WalDatabaseInAReadOnlyDirectoryCanBeRead) {
  if (::geteuid() == 0) GTEST_SKIP() << "root ignores permissions (CliStoreTest covers this without them)";
  const fs::path ro = dir_ / "ro";
  fs::create_directories(ro);
  const std::string path = (ro / "r.sqlite").string();
  {
    Database db = Database::open(path, Access::kWrite);
    db.register_cases(db.begin_study(make_study()), make_study());
  }
  ::chmod(path.c_str(), 0444);
  ::chmod(ro.c_str(), 0555);
  const std::string before = slurp(path);
  {
    Database db = Database::open(path, Access::kReadOnly);
    EXPECT_EQ(scalar(db, "SELECT count(*) FROM cases"), "4");
  }
  EXPECT_EQ(slurp(path), before);
  EXPECT_TRUE(sidecars(path).empty());
  expect_open_error(path, true, "read-only");
  ::chmod(ro.c_str(), 0755);
}

TEST_F(StoreTest, TruncatedDatabaseIsRejectedAndNotModified) {
  const std::string path = file("t.sqlite");
  {
    Database db = Database::open(path, Access::kWrite);
    const study::Study s = make_study();
    db.register_cases(db.begin_study(s), s);
    for (int k = 0; k < 4; ++k) db.record_result(s.cases[k].hash, fake_result(2000, 2000, 1.0 + k), kJoints, 9, "", 1.0);
  }
  const std::string full = slurp(path);
  ASSERT_GT(full.size(), 8u * 4096);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << full.substr(0, full.size() / 2);
  const std::string before = slurp(path);
  expect_open_error(path, false, "not a motopt results database");
  expect_open_error(path, true, "not a motopt results database");
  EXPECT_EQ(slurp(path), before);
  EXPECT_TRUE(sidecars(path).empty());
}

TEST_F(StoreTest, ForeignWalDatabaseIsRejectedWithoutLeavingFiles) {
  const std::string path = file("foreign_wal.sqlite");
  raw_exec(path, "PRAGMA journal_mode = WAL; CREATE TABLE foo (a INTEGER); INSERT INTO foo VALUES (1);");
  ASSERT_TRUE(sidecars(path).empty());
  const std::string before = slurp(path);
  expect_open_error(path, false, "not a motopt results database");
  expect_open_error(path, true, "not a motopt results database");
  EXPECT_EQ(slurp(path), before);
  EXPECT_TRUE(sidecars(path).empty());
}

// --- Study runs --------------------------------------------------------------------------------

TEST_F(StoreTest, RunningTheSameStudyAgainReusesItsRow) {
  Database db = Database::open(file("r.sqlite"), Access::kWrite);
  const study::Study s = make_study();
  const int64_t first = db.begin_study(s);
  db.register_cases(first, s);
  const std::string started = scalar(db, "SELECT started_at FROM studies");
  EXPECT_EQ(db.begin_study(s), first);
  db.register_cases(first, s);
  EXPECT_EQ(scalar(db, "SELECT count(*) FROM studies"), "1");
  EXPECT_EQ(scalar(db, "SELECT started_at FROM studies"), started);
  EXPECT_EQ(scalar(db, "SELECT count(*) FROM study_cases"), "4");

  study::Study edited = s;  // another text: another row
  edited.text += "# edited\n";
  EXPECT_NE(db.begin_study(edited), first);
  study::Study rehashed = s;  // the same text, other cases (robot files or motopt changed)
  rehashed.cases[1].hash = "00000000000000000000000000000ff1";
  const int64_t third = db.begin_study(rehashed);
  EXPECT_NE(third, first);
  db.register_cases(third, rehashed);
  EXPECT_EQ(db.begin_study(rehashed), third);
  EXPECT_EQ(db.begin_study(s), first);
  EXPECT_EQ(scalar(db, "SELECT count(*) FROM studies"), "3");
}

// --- The runner lock ---------------------------------------------------------------------------

/// RunnerLock throws InputError naming `path` and containing `phrase`.
void expect_lock_error(const std::string& path, const std::string& phrase) {
  try {
    RunnerLock lock(path);
    FAIL() << "expected InputError for " << path;
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind(path + ": ", 0), 0u) << msg;
    EXPECT_NE(msg.find(phrase), std::string::npos) << msg;
  }
}

TEST_F(StoreTest, RunnerLockIsHeldByTheFileWhateverItsPath) {
  const std::string path = file("sub/r.sqlite");
  {
    const RunnerLock lock(path);  // makes the folder and the file
    EXPECT_TRUE(fs::is_regular_file(path));
    fs::create_symlink(path, file("link.sqlite"));
    fs::create_hard_link(path, file("hard.sqlite"));
    for (const std::string& other : {path, file("link.sqlite"), file("hard.sqlite"), file("sub/./r.sqlite"),
                                     file("sub/../sub/r.sqlite"), file("sub//r.sqlite")})
      expect_lock_error(other, "another motopt run is writing this database");
    // The database itself stays usable under the lock, by the runner and by readers.
    Database db = Database::open(path, Access::kWrite);
    db.register_cases(db.begin_study(make_study()), make_study());
    EXPECT_EQ(scalar(db, "SELECT count(*) FROM cases"), "4");
    Database reader = Database::open(file("link.sqlite"), Access::kReadOnly);
    EXPECT_EQ(scalar(reader, "SELECT count(*) FROM cases"), "4");
  }
  EXPECT_NO_THROW(RunnerLock{file("hard.sqlite")});  // released
  EXPECT_FALSE(fs::exists(path + ".lock"));
}

TEST_F(StoreTest, RunnerLockReportsPathsItCannotUse) {
  std::ofstream(file("plain")) << "a file\n";
  expect_lock_error(file("plain/r.sqlite"), "cannot create its folder");
  expect_lock_error(file("plain/deeper/r.sqlite"), "cannot create its folder");
  fs::create_directories(file("dir.sqlite"));
  expect_lock_error(file("dir.sqlite"), "is a directory");
  EXPECT_EQ(slurp(file("plain")), "a file\n");
}

}  // namespace
}  // namespace motopt::store
