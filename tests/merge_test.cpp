// Merging results databases (src/store/merge.cpp) on hand-made databases: shards of one run
// become one study row with all their cases, merging again changes no row, the better result
// wins with all its rows (sensitivities too), swept-field columns of either side are filled for
// the other's cases, and every refusal (another study, another schema version, several studies,
// the output itself, a locked output) leaves every file as it was.
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "cli_util.hpp"
#include "model/errors.hpp"
#include "store/database.hpp"
#include "store/merge.hpp"
#include "store/runner_lock.hpp"

namespace motopt::store {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// ---------------------------------------------------------------------------------------------
// hand-made studies and results

study::StudyCase make_case(int index, double cr, const std::string& hash, const std::string& extra_toml = "") {
  study::StudyCase c;
  c.grid = "cr";
  c.index = index;
  const std::string v = std::to_string(cr);  // "10.000000": a float
  c.fields = {{"friction.cr", v}};
  c.case_toml = "[friction]\ncr = " + v + "\n" + extra_toml + "[motion]\nnpj = 9\n";
  c.hash = hash;
  return c;
}

const char* const kHashes[] = {"10000000000000000000000000000001", "20000000000000000000000000000002",
                               "30000000000000000000000000000003", "40000000000000000000000000000004"};

/// Four cases of one grid over friction.cr.
study::Study make_study(const std::string& name = "fake") {
  study::Study s;
  s.file = "studies/" + name + ".toml";
  s.name = name;
  s.text = "name = \"" + name + "\"\n# the study file's text\n";
  s.swept_fields = {"friction.cr"};
  for (int k = 0; k < 4; ++k) s.cases.push_back(make_case(k, 10.0 * (k + 1), kHashes[k]));
  return s;
}

/// The study with only the cases at these indices (a shard's run).
study::Study part(study::Study s, const std::vector<int>& keep) {
  std::vector<study::StudyCase> cases;
  for (int k : keep) cases.push_back(s.cases.at(k));
  s.cases = cases;
  return s;
}

solver::SolveResult result(double objective, bool optimal = true, int iterations = 3, double violation = 1e-8) {
  solver::SolveResult r;
  r.status = optimal ? "Solve_Succeeded" : "Maximum_Iterations_Exceeded";
  r.status_code = optimal ? 0 : -1;
  r.optimal = optimal;
  r.iterations = iterations;
  r.objective = r.energy = objective;
  r.tf = 1.25;
  r.n = 3, r.m = 2;
  r.x = {objective, 0.1 + objective, 1.0 / 3.0};
  r.z_L = {0, 0, 0}, r.z_U = {0, 0, 0}, r.lambda = {1.5, -2.5};
  r.violations = {{"joint_limits", violation, violation}};
  for (int k = 0; k < iterations; ++k) r.log.push_back({k, false, objective + 1.0 / (k + 1), 1e-3, 1e-2, 0.1, 0.5, 0.01 * k});
  return r;
}

const std::vector<std::string> kJoints = {"J0", "J1", "J2"};
const std::string kOurs = std::to_string(kSchemaVersion), kOther = std::to_string(kSchemaVersion + 1);

/// A database holding `s` registered, then `fill` run on it.
template <class F>
void make_db(const std::string& path, const study::Study& s, F fill) {
  Database db = Database::open(path, Access::kWrite);
  db.register_cases(db.begin_study(s), s);
  fill(db);
}

// ---------------------------------------------------------------------------------------------
// reading databases back

/// Runs SQL through a separate connection (as the sqlite3 shell would).
void raw_exec(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  char* err = nullptr;
  EXPECT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err), SQLITE_OK) << (err ? err : "") << "\n" << sql;
  sqlite3_free(err);
  sqlite3_close(db);
}

/// Rows of a query, each value as exact text (REALs in %a, NULL as "NULL").
std::vector<std::string> rows(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  std::vector<std::string> out;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE, nullptr) != SQLITE_OK) {
    ADD_FAILURE() << path << ": cannot open";
    sqlite3_close(db);
    return out;
  }
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &st, nullptr) != SQLITE_OK) {
    ADD_FAILURE() << path << ": " << sqlite3_errmsg(db) << "\n" << sql;
    sqlite3_close(db);
    return out;
  }
  while (sqlite3_step(st) == SQLITE_ROW) {
    std::string row;
    for (int c = 0; c < sqlite3_column_count(st); ++c) {
      if (c) row += " | ";
      switch (sqlite3_column_type(st, c)) {
        case SQLITE_NULL: row += "NULL"; break;
        case SQLITE_INTEGER: row += std::to_string(sqlite3_column_int64(st, c)); break;
        case SQLITE_FLOAT: {
          char b[64];
          std::snprintf(b, sizeof b, "%a", sqlite3_column_double(st, c));
          row += b;
          break;
        }
        default: row += reinterpret_cast<const char*>(sqlite3_column_text(st, c));
      }
    }
    out.push_back(row);
  }
  sqlite3_finalize(st);
  sqlite3_close(db);
  return out;
}

std::string one(const std::string& path, const std::string& sql) {
  const auto r = rows(path, sql);
  return r.size() == 1 ? r[0] : "<" + std::to_string(r.size()) + " rows>";
}

/// Every row of every table (and the schema), in rowid order: what "changes no row" compares.
std::map<std::string, std::vector<std::string>> dump(const std::string& path) {
  std::map<std::string, std::vector<std::string>> out;
  out["sqlite_master"] = rows(path, "SELECT type, name, sql FROM sqlite_master ORDER BY name");
  for (const std::string& t : rows(path, "SELECT name FROM sqlite_master WHERE type = 'table' ORDER BY name"))
    out[t] = rows(path, "SELECT rowid, * FROM \"" + t + "\" ORDER BY rowid");
  return out;
}

/// A case's state and rows in one database, without the ids (which differ between databases).
std::string case_rows(const std::string& path, const std::string& hash) {
  const std::string id = "(SELECT id FROM cases WHERE hash = '" + hash + "')";
  std::string s = one(path, "SELECT status, reason, attempts, wall_time FROM cases WHERE hash = '" + hash + "'");
  for (const std::string& r : rows(path, "SELECT ipopt_status, optimal, iterations, objective, violation_dense, "
                                         "time_total FROM results WHERE case_id = " + id))
    s += "\nresult " + r;
  for (const std::string& r : rows(path, "SELECT iter, objective, wall FROM iterations WHERE case_id = " + id +
                                         " ORDER BY rowid"))
    s += "\niteration " + r;
  for (const std::string& r : rows(path, "SELECT joints, npj, tf, x, lambda FROM trajectories WHERE case_id = " + id))
    s += "\ntrajectory " + r;
  if (one(path, "SELECT count(*) FROM sqlite_master WHERE name = 'sensitivities'") == "1")
    for (const std::string& r : rows(path, "SELECT field, value, method FROM sensitivities WHERE case_id = " + id +
                                           " ORDER BY field"))
      s += "\nsensitivity " + r;
  return s;
}

/// The files of a folder and their bytes.
std::map<std::string, std::string> folder(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out[e.path().filename().string()] = slurp(e.path());
  return out;
}

/// The InputError's message, or "" when `f` throws none.
template <class F>
std::string error_of(F f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

class MergeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::fresh_dir("merge_test");
    fs::create_directories(dir_ / "in");
    fs::create_directories(dir_ / "out");
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  std::string in(const std::string& name) const { return (dir_ / "in" / name).string(); }
  std::string out(const std::string& name = "out.sqlite") const { return (dir_ / "out" / name).string(); }

  /// Two shards of one run of make_study(): a holds cases 0 and 2 (0 done, 2 failed), b holds 1
  /// and 3 (1 done, 3 pending).
  void make_shards() {
    const study::Study s = make_study();
    make_db(in("a.sqlite"), part(s, {0, 2}), [&](Database& db) {
      db.record_result(kHashes[0], result(5.0), kJoints, 9, "", 2.0);
      db.record_failure(kHashes[2], "timeout", 900.0);
    });
    make_db(in("b.sqlite"), part(s, {1, 3}), [&](Database& db) {
      db.record_result(kHashes[1], result(6.0, true, 4), kJoints, 9, kHashes[0], 3.0);
    });
  }

  fs::path dir_;
};

// ---------------------------------------------------------------------------------------------

TEST(MergeRuleTest, ResultBeatsFailureBeatsPendingThenOptimalThenObjectiveThenViolation) {
  auto done = [](bool optimal, double objective, double violation) {
    return CaseOutcome{"done", true, optimal, objective, violation};
  };
  const CaseOutcome pending{"pending"}, running{"running"}, failed{"failed"};
  const CaseOutcome done_without_result{"done", false};
  EXPECT_TRUE(better(done(false, 9, 9), failed));
  EXPECT_TRUE(better(done(false, NAN, NAN), pending));
  EXPECT_TRUE(better(failed, pending));
  EXPECT_TRUE(better(failed, running));
  EXPECT_FALSE(better(pending, failed));
  EXPECT_FALSE(better(failed, done(false, 9, 9)));
  EXPECT_FALSE(better(running, pending));  // equal: OUT's
  EXPECT_FALSE(better(pending, running));
  EXPECT_FALSE(better(failed, failed));
  EXPECT_FALSE(better(done_without_result, pending));  // a damaged row counts as no result
  // Optimal first, whatever the objective.
  EXPECT_TRUE(better(done(true, 9, 1e-8), done(false, 1, 1e-9)));
  EXPECT_FALSE(better(done(false, 1, 1e-9), done(true, 9, 1e-8)));
  // Two optimal: the lower objective, then the smaller violation; NULL is worst.
  EXPECT_TRUE(better(done(true, 4.9, 1e-3), done(true, 5.0, 1e-9)));
  EXPECT_FALSE(better(done(true, 5.0, 1e-9), done(true, 4.9, 1e-3)));
  EXPECT_TRUE(better(done(true, 5.0, 1e-9), done(true, 5.0, 1e-8)));
  EXPECT_TRUE(better(done(true, 5.0, 1e-9), done(true, NAN, 1e-9)));
  EXPECT_FALSE(better(done(true, NAN, 1e-9), done(true, 5.0, 1e-9)));
  EXPECT_TRUE(better(done(true, 5.0, 1e-9), done(true, 5.0, NAN)));
  // Two non-optimal: the smaller violation, then the lower objective.
  EXPECT_TRUE(better(done(false, 9, 1e-6), done(false, 1, 1e-2)));
  EXPECT_FALSE(better(done(false, 1, 1e-2), done(false, 9, 1e-6)));
  EXPECT_TRUE(better(done(false, 1, 1e-6), done(false, 9, 1e-6)));
  // Equal: OUT's.
  EXPECT_FALSE(better(done(true, 5.0, 1e-9), done(true, 5.0, 1e-9)));
  EXPECT_FALSE(better(done(true, NAN, NAN), done(true, NAN, NAN)));
}

TEST_F(MergeTest, TwoShardsOfOneRunGiveOneStudyRowWithEveryCaseAndItsRows) {
  make_shards();
  const auto a_before = folder(dir_ / "in");
  const MergeSummary sum = merge(out(), {in("a.sqlite"), in("b.sqlite")});
  EXPECT_EQ(sum.study, "fake");
  EXPECT_TRUE(sum.created);
  EXPECT_FALSE(sum.stopped);
  EXPECT_TRUE(sum.notes.empty());
  ASSERT_EQ(sum.inputs.size(), 2u);
  EXPECT_EQ(sum.inputs[0].cases_added, 2);
  EXPECT_EQ(sum.inputs[1].cases_added, 2);
  EXPECT_EQ(sum.inputs[0].studies_added, 1);
  EXPECT_EQ(sum.inputs[1].studies_added, 0);  // the same run: its row gets b's links
  EXPECT_EQ(sum.inputs[1].links_added, 2);
  EXPECT_EQ(sum.cases, 4);
  EXPECT_EQ(sum.done, 2);
  EXPECT_EQ(sum.failed, 1);
  EXPECT_EQ(sum.pending, 1);
  EXPECT_EQ(folder(dir_ / "in"), a_before) << "an input changed (or got a -wal/-shm)";

  EXPECT_EQ(one(out(), "SELECT count(*) FROM studies"), "1");
  EXPECT_EQ(rows(out(), "SELECT sc.study_index, c.hash FROM study_cases sc JOIN cases c ON c.id = sc.case_id "
                        "ORDER BY sc.study_index"),
            (std::vector<std::string>{std::string("0 | ") + kHashes[0], std::string("1 | ") + kHashes[1],
                                      std::string("2 | ") + kHashes[2], std::string("3 | ") + kHashes[3]}));
  for (int k = 0; k < 4; ++k) {
    SCOPED_TRACE(kHashes[k]);
    const std::string from = in(k % 2 == 0 ? "a.sqlite" : "b.sqlite");
    EXPECT_EQ(case_rows(out(), kHashes[k]), case_rows(from, kHashes[k]));
    EXPECT_EQ(one(out(), std::string("SELECT grid, study_index, fields, case_toml, \"friction.cr\", warm_start_from, "
                                     "started_at, finished_at FROM cases WHERE hash = '") + kHashes[k] + "'"),
              one(from, std::string("SELECT grid, study_index, fields, case_toml, \"friction.cr\", warm_start_from, "
                                    "started_at, finished_at FROM cases WHERE hash = '") + kHashes[k] + "'"));
  }
  EXPECT_EQ(one(out(), "SELECT count(*) FROM iterations"), "7");
  // The study's row is the one a run of the whole study reuses: it finds every case registered.
  Database db = Database::open(out(), Access::kWrite);
  const int64_t id = db.begin_study(make_study());
  EXPECT_EQ(id, std::stoll(one(out(), "SELECT id FROM studies")));
  EXPECT_EQ(db.status(kHashes[0]), "done");
  EXPECT_EQ(db.status(kHashes[3]), "pending");
  EXPECT_TRUE(db.warm_start(kHashes[1]).has_value());
}

TEST_F(MergeTest, MergingAgainChangesNoRowInAnyOrder) {
  make_shards();
  merge(out(), {in("a.sqlite"), in("b.sqlite")});
  const auto first = dump(out());
  ASSERT_GT(first.at("iterations").size(), 0u);
  for (const std::vector<std::string>& again :
       {std::vector<std::string>{in("a.sqlite"), in("b.sqlite")}, {in("b.sqlite")}, {in("b.sqlite"), in("a.sqlite"), in("a.sqlite")}}) {
    const MergeSummary sum = merge(out(), again);
    EXPECT_FALSE(sum.created);
    for (const MergeCounts& n : sum.inputs) {
      EXPECT_EQ(n.cases_added + n.cases_replaced + n.studies_added + n.links_added, 0) << n.input;
      EXPECT_EQ(n.cases_kept, 2) << n.input;
    }
    EXPECT_EQ(dump(out()), first);
  }
  // And in the other order into another OUT: the same cases and rows.
  merge(out("other.sqlite"), {in("b.sqlite"), in("a.sqlite")});
  for (const char* h : kHashes) EXPECT_EQ(case_rows(out("other.sqlite"), h), case_rows(out(), h)) << h;
}

TEST_F(MergeTest, TheBetterResultWinsWithAllItsRowsAndTiesKeepOuts) {
  const study::Study s = make_study();
  // OUT: 0 optimal 5.0, 1 optimal 5.0, 2 failed, 3 optimal 5.0 (with sensitivities), 4th... each
  // case against one input's variant.
  make_db(out(), s, [&](Database& db) {
    db.record_result(kHashes[0], result(5.0), kJoints, 9, "", 1.0);
    db.record_result(kHashes[1], result(5.0), kJoints, 9, "", 1.0);
    db.record_failure(kHashes[2], "worker crashed", 1.0);
    db.record_result(kHashes[3], result(5.0, true, 2), kJoints, 9, "", 1.0);
  });
  // Sensitivities written by hand (the solver's need a real problem), in both databases.
  raw_exec(out(), "INSERT INTO sensitivities SELECT id, 'friction.cr', 0.25, 'kkt', 1, '' FROM cases WHERE status = 'done'");
  make_db(in("x.sqlite"), s, [&](Database& db) {
    db.record_result(kHashes[0], result(4.5, true, 6), kJoints, 9, "", 7.0);  // lower objective: taken
    db.record_result(kHashes[1], result(1.0, false, 9), kJoints, 9, "", 7.0); // not optimal: OUT's kept
    db.record_result(kHashes[2], result(8.0, false, 5), kJoints, 9, "", 7.0); // a result beats a failure
    db.record_result(kHashes[3], result(5.0, true, 8), kJoints, 9, "", 7.0);  // a tie: OUT's kept
  });
  raw_exec(in("x.sqlite"), std::string("INSERT INTO sensitivities SELECT id, 'friction.cr', -1.5, 'differences', 0, "
                                       "'x' FROM cases WHERE hash = '") + kHashes[0] + "'");
  const std::string before0 = case_rows(in("x.sqlite"), kHashes[0]), before2 = case_rows(in("x.sqlite"), kHashes[2]);
  const std::string kept1 = case_rows(out(), kHashes[1]), kept3 = case_rows(out(), kHashes[3]);
  ASSERT_NE(case_rows(out(), kHashes[0]), before0);

  const MergeSummary sum = merge(out(), {in("x.sqlite")});
  ASSERT_EQ(sum.inputs.size(), 1u);
  EXPECT_EQ(sum.inputs[0].cases_replaced, 2);
  EXPECT_EQ(sum.inputs[0].cases_kept, 2);
  EXPECT_EQ(case_rows(out(), kHashes[0]), before0);  // results, 6 iterations, x, its one sensitivity
  EXPECT_NE(before0.find("sensitivity friction.cr | -0x1.8p+0 | differences"), std::string::npos) << before0;
  EXPECT_EQ(case_rows(out(), kHashes[2]), before2);  // and the OUT's failure reason is gone with the state
  EXPECT_EQ(one(out(), std::string("SELECT count(*) FROM sensitivities WHERE case_id = (SELECT id FROM cases "
                                   "WHERE hash = '") + kHashes[2] + "')"),
            "0");
  EXPECT_EQ(case_rows(out(), kHashes[1]), kept1);
  EXPECT_EQ(case_rows(out(), kHashes[3]), kept3);
  EXPECT_EQ(one(out(), "SELECT count(*) FROM iterations"), std::to_string(6 + 3 + 5 + 2));

  // Again: nothing changes; and a better result without sensitivities replaces a case's with none.
  const auto merged = dump(out());
  merge(out(), {in("x.sqlite")});
  EXPECT_EQ(dump(out()), merged);
  make_db(in("y.sqlite"), s, [&](Database& db) { db.record_result(kHashes[3], result(4.0), kJoints, 9, "", 1.0); });
  merge(out(), {in("y.sqlite")});
  EXPECT_EQ(case_rows(out(), kHashes[3]), case_rows(in("y.sqlite"), kHashes[3]));
  EXPECT_EQ(rows(out(), "SELECT c.hash, s.method FROM sensitivities s JOIN cases c ON c.id = s.case_id ORDER BY 1"),
            (std::vector<std::string>{std::string(kHashes[0]) + " | differences", std::string(kHashes[1]) + " | kkt"}));
}

TEST_F(MergeTest, ACaseLeftRunningIsPendingInOutAndEverySweptFieldIsFilledBothWays) {
  const study::Study a = make_study();
  make_db(out(), part(a, {0, 1}), [&](Database& db) { db.record_result(kHashes[0], result(5.0), kJoints, 9, "", 1.0); });
  // The input's study sweeps friction.ud_scale only (its cases are new to OUT), and its runner died.
  study::Study b = make_study();
  b.text += "# grown: another grid\n";
  b.swept_fields = {"friction.ud_scale"};
  b.cases = {make_case(4, 77.0, "50000000000000000000000000000005", "ud_scale = 0.5\n"),
             make_case(5, 88.0, "60000000000000000000000000000006", "ud_scale = 2\n")};
  for (auto& c : b.cases) c.fields = {{"friction.ud_scale", c.hash[0] == '5' ? "0.5" : "2"}}, c.grid = "ud";
  make_db(in("b.sqlite"), b, [&](Database& db) { db.mark_running(b.cases[0].hash); });
  const MergeSummary sum = merge(out(), {in("b.sqlite")});
  ASSERT_EQ(sum.notes.size(), 1u);  // another text than OUT's: said, and merged
  EXPECT_NE(sum.notes[0].find("another study file text"), std::string::npos) << sum.notes[0];
  EXPECT_EQ(rows(out(), "SELECT hash, status, attempts, \"friction.cr\", \"friction.ud_scale\" FROM cases ORDER BY hash"),
            (std::vector<std::string>{std::string(kHashes[0]) + " | done | 0 | 0x1.4p+3 | NULL",
                                      std::string(kHashes[1]) + " | pending | 0 | 0x1.4p+4 | NULL",
                                      "50000000000000000000000000000005 | pending | 1 | 0x1.34p+6 | 0x1p-1",
                                      "60000000000000000000000000000006 | pending | 0 | 0x1.6p+6 | 2"}));
  EXPECT_EQ(one(out(), "SELECT count(*) FROM studies"), "2");  // another text: another run
}

TEST_F(MergeTest, AnotherStudyIsRefusedNamingTheFileAndNothingIsWritten) {
  make_shards();
  make_db(in("other.sqlite"), make_study("other"), [](Database&) {});
  // Into a missing OUT: not made.
  std::string e = error_of([&] { merge(out(), {in("a.sqlite"), in("other.sqlite")}); });
  EXPECT_EQ(e.rfind(in("other.sqlite") + ": holds study 'other', not 'fake'", 0), 0u) << e;
  EXPECT_FALSE(fs::exists(out()));
  // Into an OUT of study fake: unchanged, byte for byte.
  merge(out(), {in("a.sqlite")});
  const auto before = folder(dir_ / "out");
  const auto inputs = folder(dir_ / "in");
  e = error_of([&] { merge(out(), {in("b.sqlite"), in("other.sqlite")}); });
  EXPECT_EQ(e.rfind(in("other.sqlite") + ": holds study 'other'", 0), 0u) << e;
  e = error_of([&] { merge(out(), {in("other.sqlite")}); });
  EXPECT_EQ(e, out() + ": holds study 'fake', not the inputs' study 'other' (merge takes the databases of one study)");
  EXPECT_EQ(folder(dir_ / "out"), before);
  EXPECT_EQ(folder(dir_ / "in"), inputs);
  EXPECT_EQ(one(out(), "SELECT count(*) FROM cases"), "2");  // b was not merged either
}

TEST_F(MergeTest, OtherSchemaVersionsSeveralStudiesNoStudyAndTheOutputItselfAreRefused) {
  make_shards();
  merge(out(), {in("a.sqlite")});
  fs::copy_file(in("b.sqlite"), in("v2.sqlite"));
  raw_exec(in("v2.sqlite"), "UPDATE meta SET value = '" + kOther + "' WHERE key = 'schema_version'");
  fs::copy_file(in("b.sqlite"), in("two.sqlite"));
  {
    Database db = Database::open(in("two.sqlite"), Access::kWrite);
    db.begin_study(make_study("other"));
  }
  {
    Database db = Database::open(in("none.sqlite"), Access::kWrite);
  }
  fs::create_symlink(out(), in("link.sqlite"));
  fs::create_hard_link(out(), in("hard.sqlite"));
  const auto before = folder(dir_ / "out");
  const auto inputs = folder(dir_ / "in");
  for (const auto& [input, message] : std::vector<std::pair<std::string, std::string>>{
           {in("v2.sqlite"), in("v2.sqlite") + ": schema version " + kOther + ", this motopt reads " + kOurs},
           {in("two.sqlite"), in("two.sqlite") + ": holds runs of several studies ('fake', 'other'); merge takes the "
                                                 "databases of one study"},
           {in("none.sqlite"), in("none.sqlite") + ": holds no study run (nothing to merge)"},
           {out(), out() + ": is the output database " + out() + " itself"},
           {in("link.sqlite"), in("link.sqlite") + ": is the output database " + out() + " itself"},
           {in("hard.sqlite"), in("hard.sqlite") + ": is the output database " + out() + " itself"},
           {in("missing.sqlite"), in("missing.sqlite") + ": no such results database"}}) {
    EXPECT_EQ(error_of([&, i = input] { merge(out(), {in("b.sqlite"), i}); }), message);
  }
  EXPECT_EQ(folder(dir_ / "out"), before);
  EXPECT_EQ(folder(dir_ / "in"), inputs);
  // OUT of another schema version, or not a motopt database: refused, unchanged.
  raw_exec(out(), "UPDATE meta SET value = '" + kOther + "' WHERE key = 'schema_version'");
  const auto v2 = folder(dir_ / "out");
  EXPECT_EQ(error_of([&] { merge(out(), {in("b.sqlite")}); }),
            out() + ": schema version " + kOther + ", this motopt reads " + kOurs);
  EXPECT_EQ(folder(dir_ / "out"), v2);
  std::ofstream(out("text.sqlite")) << "not a database\n";
  EXPECT_EQ(error_of([&] { merge(out("text.sqlite"), {in("b.sqlite")}); }).rfind(out("text.sqlite") + ": not a motopt", 0), 0u);
  EXPECT_EQ(slurp(out("text.sqlite")), "not a database\n");
  EXPECT_NE(error_of([] { merge("x.sqlite", {}); }).find("no input database"), std::string::npos);
}

TEST_F(MergeTest, AnOutputInUseByARunnerIsRefused) {
  make_shards();
  merge(out(), {in("a.sqlite")});
  const auto before = folder(dir_ / "out");
  {
    const RunnerLock held(out());
    EXPECT_EQ(error_of([&] { merge(out(), {in("b.sqlite")}); }), out() + ": another motopt run is writing this database");
  }
  EXPECT_EQ(folder(dir_ / "out"), before);
}

TEST_F(MergeTest, AnInputThatFailsHalfwayLeavesOutWithTheInputsBeforeIt) {
  make_shards();
  // OUT refuses b's second case's trajectory (as a full disk would refuse a page), after b's
  // first rows went in.
  const std::string refuse = std::string("CREATE TRIGGER refuse BEFORE INSERT ON trajectories WHEN (SELECT hash FROM "
                                         "cases WHERE id = NEW.case_id) = '") +
                             kHashes[1] + "' BEGIN SELECT RAISE(ABORT, 'disk full'); END;";
  merge(out("ref.sqlite"), {in("a.sqlite")});
  merge(out(), {in("a.sqlite")});
  raw_exec(out(), refuse);
  const auto before = dump(out());
  EXPECT_THROW(merge(out(), {in("b.sqlite")}), std::exception);
  EXPECT_EQ(dump(out()), before);
  // With an input merged before it: that one stays, this one is rolled back whole, as said.
  {
    Database db = Database::open(out("second.sqlite"), Access::kWrite);
  }
  raw_exec(out("second.sqlite"), refuse);
  std::string e;
  try {
    merge(out("second.sqlite"), {in("a.sqlite"), in("b.sqlite")});
  } catch (const std::exception& x) {
    e = x.what();
  }
  EXPECT_NE(e.find("disk full"), std::string::npos) << e;
  EXPECT_NE(e.find(out("second.sqlite") + " holds the 1 input(s) before it, merged"), std::string::npos) << e;
  EXPECT_EQ(rows(out("second.sqlite"), "SELECT hash FROM cases ORDER BY hash"),
            (std::vector<std::string>{kHashes[0], kHashes[2]}));  // a's, and none of b's
  for (const char* h : {kHashes[0], kHashes[2]})
    EXPECT_EQ(case_rows(out("second.sqlite"), h), case_rows(out("ref.sqlite"), h)) << h;
}

}  // namespace
}  // namespace motopt::store
