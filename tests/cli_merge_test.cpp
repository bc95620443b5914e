// `motopt run --shard` and `motopt merge` (src/study/shard.cpp, src/store/merge.cpp) as processes
// on studies/ci-small.toml (4 coarse kicks): shards 0/2 and 1/2 (the second from Slurm's variables,
// --shard auto) solve disjoint halves; merged into a fresh database they equal the unsharded run
// (cases, statuses, energies, iterations, x as text) and a run of the whole study there solves
// nothing; merging again changes no row; the better result of hand-made conflicting rows wins;
// another study, another schema version and malformed --shard values are exit 2 with one line,
// every database left as it was.
//
// The three solved runs are shared by the tests (function-local statics) and never modified: a
// test that writes works on a copy. Everything lives in one temp directory per test process,
// removed when every test passed.
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <stdlib.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "cli_util.hpp"
#include "store/database.hpp"
#include "store/runner_lock.hpp"
#include "study/shard.hpp"
#include "study/study.hpp"

namespace motopt {
namespace {

namespace fs = std::filesystem;

using test::expect_one_line_error;
using test::run_motopt;
using test::RunResult;
using test::shell_quote;
using test::slurp;

const std::string kSource = MOTOPT_SOURCE_DIR;
const std::string kStudy = "studies/ci-small.toml";  // 4 cases

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

void timing(const std::string& what, double seconds) {
  std::printf("[ timing ] %-58s %6.2f s\n", what.c_str(), seconds);
  std::fflush(stdout);
}

/// One directory per test process, removed at exit when every test passed.
class TempRoot : public ::testing::Environment {
 public:
  static const fs::path& path() {
    static const fs::path p = [] {
      fs::path d = fs::path(::testing::TempDir()) / ("motopt_cli_merge_test_" + std::to_string(::getpid()));
      fs::remove_all(d);
      fs::create_directories(d);
      return d;
    }();
    return p;
  }
  void TearDown() override {
    if (::testing::UnitTest::GetInstance()->Passed()) fs::remove_all(path());
  }
};
[[maybe_unused]] ::testing::Environment* const kTempRoot = ::testing::AddGlobalTestEnvironment(new TempRoot);

fs::path fresh_dir(const std::string& tag) {
  static int counter = 0;
  const fs::path d = TempRoot::path() / (tag + "_" + std::to_string(counter++));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

/// Environment variables set for the scope (the motopt processes inherit them), then restored.
class ScopedEnv {
 public:
  explicit ScopedEnv(const std::map<std::string, std::optional<std::string>>& vars) {
    for (const auto& [k, v] : vars) {
      const char* old = std::getenv(k.c_str());
      saved_[k] = old ? std::optional<std::string>(old) : std::nullopt;
      if (v)
        ::setenv(k.c_str(), v->c_str(), 1);
      else
        ::unsetenv(k.c_str());
    }
  }
  ~ScopedEnv() {
    for (const auto& [k, v] : saved_) {
      if (v)
        ::setenv(k.c_str(), v->c_str(), 1);
      else
        ::unsetenv(k.c_str());
    }
  }

 private:
  std::map<std::string, std::optional<std::string>> saved_;
};

const std::map<std::string, std::optional<std::string>> kNoSlurm = {
    {"SLURM_ARRAY_TASK_ID", std::nullopt},   {"SLURM_ARRAY_TASK_MIN", std::nullopt},
    {"SLURM_ARRAY_TASK_MAX", std::nullopt},  {"SLURM_ARRAY_TASK_COUNT", std::nullopt},
    {"SLURM_ARRAY_TASK_STEP", std::nullopt}};

// ---------------------------------------------------------------------------------------------
// reading databases (through a read-write connection that only reads: it leaves no -wal/-shm)

std::vector<std::string> rows(const fs::path& db, const std::string& sql) {
  sqlite3* h = nullptr;
  std::vector<std::string> out;
  if (sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READWRITE, nullptr) != SQLITE_OK) {
    ADD_FAILURE() << db << ": cannot open";
    sqlite3_close(h);
    return out;
  }
  sqlite3_busy_timeout(h, 5000);
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v2(h, sql.c_str(), -1, &st, nullptr) != SQLITE_OK) {
    ADD_FAILURE() << db << ": " << sqlite3_errmsg(h) << "\n" << sql;
    sqlite3_close(h);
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
          std::snprintf(b, sizeof b, "%a", sqlite3_column_double(st, c));  // bit exact
          row += b;
          break;
        }
        default: row += reinterpret_cast<const char*>(sqlite3_column_text(st, c));
      }
    }
    out.push_back(row);
  }
  sqlite3_finalize(st);
  sqlite3_close(h);
  return out;
}

std::string one(const fs::path& db, const std::string& sql) {
  const auto r = rows(db, sql);
  return r.size() == 1 ? r[0] : "<" + std::to_string(r.size()) + " rows>";
}

void sql_exec(const fs::path& db, const std::string& sql) {
  sqlite3* h = nullptr;
  ASSERT_EQ(sqlite3_open(db.c_str(), &h), SQLITE_OK);
  char* err = nullptr;
  EXPECT_EQ(sqlite3_exec(h, sql.c_str(), nullptr, nullptr, &err), SQLITE_OK) << (err ? err : "") << "\n" << sql;
  sqlite3_free(err);
  sqlite3_close(h);
}

/// Every row of every table (and the schema), in rowid order.
std::map<std::string, std::vector<std::string>> dump(const fs::path& db) {
  std::map<std::string, std::vector<std::string>> out;
  out["sqlite_master"] = rows(db, "SELECT type, name, sql FROM sqlite_master ORDER BY name");
  for (const std::string& t : rows(db, "SELECT name FROM sqlite_master WHERE type = 'table' ORDER BY name"))
    out[t] = rows(db, "SELECT rowid, * FROM \"" + t + "\" ORDER BY rowid");
  return out;
}

/// What a solve determines about each case, by hash, without ids, times or hosts: the case row
/// (its swept-field columns included), its result, its iteration log, its trajectory and its
/// sensitivities.
std::map<std::string, std::string> solved_cases(const fs::path& db) {
  std::map<std::string, std::string> out;
  const std::string swept = "\"friction.cr\", \"constraints.joint_limits.lower_deg.RLEG_JOINT3\"";
  for (const std::string& r : rows(db, "SELECT hash, grid, study_index, fields, case_toml, status, reason, " + swept +
                                           " FROM cases ORDER BY hash"))
    out[r.substr(0, 32)] = "case " + r;
  auto add = [&](const std::string& what, const std::string& sql) {
    for (const std::string& r : rows(db, sql)) out[r.substr(0, 32)] += "\n" + what + r.substr(32);
  };
  add("result", "SELECT c.hash, ipopt_status, status_code, optimal, iterations, energy, objective, r.tf, "
                "primal_infeasibility, dual_infeasibility, violation_instants, violation_dense, violations_json, "
                "n_variables, n_constraints, jacobian_nonzeros FROM results r JOIN cases c ON c.id = r.case_id");
  add("iteration", "SELECT c.hash, iter, restoration, objective, inf_pr, inf_du, mu, alpha_pr FROM iterations i "
                   "JOIN cases c ON c.id = i.case_id ORDER BY c.hash, i.rowid");
  add("trajectory", "SELECT c.hash, joints, npj, t.tf, x, z_L, z_U, lambda FROM trajectories t "
                    "JOIN cases c ON c.id = t.case_id");
  add("sensitivity", "SELECT c.hash, field, value, method, regular, note FROM sensitivities s "
                     "JOIN cases c ON c.id = s.case_id ORDER BY c.hash, field");
  return out;
}

std::set<std::string> hashes(const fs::path& db) {
  const auto r = rows(db, "SELECT hash FROM cases");
  return {r.begin(), r.end()};
}

/// The files of a folder and their bytes.
std::map<std::string, std::string> folder(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out[e.path().filename().string()] = slurp(e.path());
  return out;
}

// ---------------------------------------------------------------------------------------------
// the shared runs (never written by a test)

/// The job array the tests run: N shards, N the smallest ≥ 2 for which two shards hold cases
/// (ci-small's four hashes are all even and all ≡ 2 mod 3: today N = 4, shards 0 and 2 hold 1
/// and 3 cases, 1 and 3 none). The last shard with cases is run as a Slurm task would run it,
/// with --shard auto.
struct Runs {
  fs::path whole;
  RunResult whole_run;
  int n = 0, auto_shard = -1;
  std::vector<fs::path> shards;
  std::vector<RunResult> shard_runs;
  std::string shard_args() const {  // the shards' paths, quoted, for merge
    std::string s;
    for (const auto& p : shards) s += " " + shell_quote(p.string());
    return s;
  }
};

const Runs& runs() {
  static const Runs r = [] {
    Runs s;
    const study::Study st = study::load_study(kSource + "/" + kStudy);
    for (s.n = 2; s.n <= 8; ++s.n) {
      int with_cases = 0;
      for (int i = 0; i < s.n; ++i)
        if (!study::select_shard(st, {i, s.n}).cases.empty()) ++with_cases, s.auto_shard = i;
      if (with_cases >= 2) break;
    }
    const fs::path dir = fresh_dir("runs");
    s.whole = dir / "whole.sqlite";
    s.whole_run = run_motopt("run " + kStudy + " --jobs 2 --quiet --db " + shell_quote(s.whole.string()));
    timing("run ci-small --jobs 2 (4 cases)", s.whole_run.wall);
    for (int i = 0; i < s.n; ++i) {
      s.shards.push_back(dir / ("shard-" + std::to_string(i) + ".sqlite"));
      const std::string db = " --db " + shell_quote(s.shards.back().string());
      if (i != s.auto_shard) {
        s.shard_runs.push_back(run_motopt("run " + kStudy + " --jobs 2 --quiet --shard " + std::to_string(i) + "/" +
                                          std::to_string(s.n) + db));
      } else {
        // As task 4 + i of `sbatch --array=4-(3 + N)`.
        const ScopedEnv slurm({{"SLURM_ARRAY_TASK_ID", std::to_string(4 + i)},
                               {"SLURM_ARRAY_TASK_MIN", "4"},
                               {"SLURM_ARRAY_TASK_MAX", std::to_string(3 + s.n)},
                               {"SLURM_ARRAY_TASK_COUNT", std::to_string(s.n)},
                               {"SLURM_ARRAY_TASK_STEP", "1"}});
        s.shard_runs.push_back(run_motopt("run " + kStudy + " --jobs 2 --quiet --shard auto" + db));
      }
      timing("run ci-small --shard " + std::to_string(i) + "/" + std::to_string(s.n) +
                 (i == s.auto_shard ? " (as auto)" : ""),
             s.shard_runs.back().wall);
    }
    return s;
  }();
  return r;
}

/// The shards merged into a fresh database (shared too, never written by a test).
struct Merged {
  fs::path db;
  RunResult result;
  std::map<std::string, std::string> inputs_before, inputs_after;  // the runs' folder
};

const Merged& merged() {
  static const Merged m = [] {
    const Runs& r = runs();
    Merged s;
    s.db = fresh_dir("merged") / "out" / "all.sqlite";  // its folder is made too
    s.inputs_before = folder(r.whole.parent_path());
    s.result = run_motopt("merge " + shell_quote(s.db.string()) + r.shard_args());
    timing("merge the shards into a new database", s.result.wall);
    s.inputs_after = folder(r.whole.parent_path());
    return s;
  }();
  return m;
}

fs::path copy_of(const fs::path& db, const std::string& tag) {
  const fs::path c = fresh_dir(tag) / db.filename();
  fs::copy_file(db, c);
  return c;
}

// ---------------------------------------------------------------------------------------------
// --shard

TEST(CliShardTest, PlanListsEachShardsCasesAndTheShardsAreTheStudyOnce) {
  const study::Study s = study::load_study(kSource + "/" + kStudy);
  for (const int n : {1, 2, 3, 4}) {
    std::multiset<std::string> seen;
    for (int i = 0; i < n; ++i) {
      const std::string shard = std::to_string(i) + "/" + std::to_string(n);
      const RunResult plan = run_motopt("plan " + kStudy + " --format csv --shard " + shard);
      ASSERT_EQ(plan.exit_code, 0) << plan.err;
      std::set<std::string> want, got;
      for (const auto& c : study::select_shard(s, {i, n}).cases) want.insert(c.hash);
      std::istringstream lines(plan.out);
      std::string line;
      std::getline(lines, line);  // the header
      while (std::getline(lines, line)) got.insert(line.substr(line.find(',', line.find(',') + 1) + 1, 32));
      EXPECT_EQ(got, want) << shard;
      seen.insert(got.begin(), got.end());
      const RunResult text = run_motopt("plan " + kStudy + " --shard " + shard);
      EXPECT_TRUE(contains(text.out, "study ci-small, shard " + shard + ": " + std::to_string(want.size()) +
                                         " of 4 cases"))
          << text.out;
    }
    std::set<std::string> all;
    for (const auto& c : s.cases) all.insert(c.hash);
    EXPECT_EQ(seen, std::multiset<std::string>(all.begin(), all.end())) << "N = " << n;
  }
}

TEST(CliShardTest, EachShardSolvesItsOwnCasesAndTogetherTheyAreTheStudy) {
  const Runs& r = runs();
  ASSERT_EQ(r.whole_run.exit_code, 0) << r.whole_run.err;
  ASSERT_GE(r.n, 2);
  ASSERT_LE(r.n, 8) << "no N ≤ 8 splits ci-small into two shards with cases";
  const study::Study s = study::load_study(kSource + "/" + kStudy);
  std::set<std::string> all;
  int with_cases = 0;
  for (int i = 0; i < r.n; ++i) {
    SCOPED_TRACE("shard " + std::to_string(i) + "/" + std::to_string(r.n));
    const fs::path& db = r.shards[i];
    const RunResult& run = r.shard_runs[i];
    ASSERT_EQ(run.exit_code, 0) << run.err;
    std::set<std::string> want;
    for (const auto& c : study::select_shard(s, {i, r.n}).cases) want.insert(c.hash);
    with_cases += !want.empty();
    EXPECT_EQ(hashes(db), want);
    EXPECT_TRUE(contains(run.err, "shard " + std::to_string(i) + "/" + std::to_string(r.n) + ": " +
                                      std::to_string(want.size()) + " of the study's 4 case(s)"))
        << run.err;
    EXPECT_TRUE(contains(run.out, "solved " + std::to_string(want.size()) + ", failed 0")) << run.out;
    EXPECT_EQ(one(db, "SELECT count(*) FROM cases WHERE status = 'done'"), std::to_string(want.size()));
    // The study's row records the study (name, file, its whole text); its links are the shard's.
    EXPECT_EQ(rows(db, "SELECT name, file FROM studies"), (std::vector<std::string>{"ci-small | " + kStudy}));
    EXPECT_EQ(one(db, "SELECT text FROM studies"), slurp(kSource + "/" + kStudy));
    EXPECT_EQ(one(db, "SELECT count(*) FROM study_cases"), std::to_string(want.size()));
    for (const auto& h : want) EXPECT_TRUE(all.insert(h).second) << h << " in two shards";
  }
  EXPECT_GE(with_cases, 2);
  EXPECT_EQ(all, hashes(r.whole));
  // A shard run again solves nothing.
  const int i = r.auto_shard;
  const fs::path again = copy_of(r.shards[i], "shard_again");
  const RunResult rerun = run_motopt("run " + kStudy + " --jobs 1 --quiet --shard " + std::to_string(i) + "/" +
                                     std::to_string(r.n) + " --db " + shell_quote(again.string()));
  EXPECT_EQ(rerun.exit_code, 0) << rerun.err;
  EXPECT_TRUE(contains(rerun.out, "solved 0, failed 0, interrupted 0, already done " +
                                      std::to_string(hashes(again).size())))
      << rerun.out;
  EXPECT_EQ(one(again, "SELECT count(*) FROM studies"), "1");
}

TEST(CliShardTest, MalformedShardsAndUnusableSlurmVariablesAreOneLineErrorsBeforeAnyDatabase) {
  const fs::path dir = fresh_dir("bad_shard");
  const ScopedEnv clean(kNoSlurm);
  int k = 0;
  for (const std::string bad : {"1/1", "2/2", "-1/2", "a/b", "1/0", "1", "1/2/3", "", "0/100001", "0.5/2", "Auto"}) {
    SCOPED_TRACE("--shard '" + bad + "'");
    const fs::path db = dir / ("s" + std::to_string(k++) + ".sqlite");
    expect_one_line_error(run_motopt("run " + kStudy + " --jobs 1 --quiet --shard " + shell_quote(bad) + " --db " +
                                     shell_quote(db.string())),
                          "--shard: '" + bad + "'");
    EXPECT_FALSE(fs::exists(db));
  }
  const fs::path db = dir / "auto.sqlite";
  const std::string run = "run " + kStudy + " --jobs 1 --quiet --shard auto --db " + shell_quote(db.string());
  expect_one_line_error(run_motopt(run), "--shard auto: SLURM_ARRAY_TASK_ID is not set");
  {
    const ScopedEnv slurm({{"SLURM_ARRAY_TASK_ID", "9"}, {"SLURM_ARRAY_TASK_MIN", "4"}, {"SLURM_ARRAY_TASK_COUNT", "2"}});
    expect_one_line_error(run_motopt(run), "--shard auto: SLURM_ARRAY_TASK_ID=9 with SLURM_ARRAY_TASK_MIN=4");
  }
  {
    const ScopedEnv slurm({{"SLURM_ARRAY_TASK_ID", "4"}, {"SLURM_ARRAY_TASK_MIN", "4"}, {"SLURM_ARRAY_TASK_COUNT", "x"}});
    expect_one_line_error(run_motopt(run), "--shard auto: SLURM_ARRAY_TASK_COUNT='x'");
  }
  EXPECT_FALSE(fs::exists(db));
}

// ---------------------------------------------------------------------------------------------
// merge

TEST(CliMergeTest, TwoShardsMergedIntoANewDatabaseEqualTheUnshardedRun) {
  const Runs& r = runs();
  const Merged& m = merged();
  ASSERT_EQ(m.result.exit_code, 0) << m.result.err;
  EXPECT_TRUE(m.result.err.empty()) << m.result.err;
  const std::string n = std::to_string(r.n);
  EXPECT_TRUE(contains(m.result.out, "merged " + n + " of " + n + " database(s) of study ci-small into " +
                                         m.db.string() + " (new): 4 case(s), 4 done, 0 failed, 0 pending"))
      << m.result.out;
  EXPECT_TRUE(contains(m.result.out, r.shards[0].string() + ": " + std::to_string(hashes(r.shards[0]).size()) +
                                         " case(s) added, 0 replaced by a better result, 0 kept; 1 study run(s)"))
      << m.result.out;
  for (size_t i = 1; i < r.shards.size(); ++i)
    EXPECT_TRUE(contains(m.result.out, r.shards[i].string() + ": " + std::to_string(hashes(r.shards[i]).size()) +
                                           " case(s) added, 0 replaced by a better result, 0 kept; 0 study run(s)"))
        << m.result.out;  // the same run: its cases join the first shard's row
  EXPECT_EQ(m.inputs_after, m.inputs_before) << "an input changed, or got a -wal/-shm";

  const auto want = solved_cases(r.whole), got = solved_cases(m.db);
  ASSERT_EQ(want.size(), 4u);
  EXPECT_EQ(got, want);
  for (const auto& [hash, text] : got) {
    EXPECT_TRUE(contains(text, "| done |")) << text;
    EXPECT_TRUE(contains(text, "\ntrajectory")) << text;
  }
  EXPECT_EQ(one(m.db, "SELECT count(*) FROM iterations"), one(r.whole, "SELECT count(*) FROM iterations"));
  EXPECT_NE(one(m.db, "SELECT count(*) FROM sensitivities"), "0");  // ci-small's swept floats: compared above
  // One study row, as the unsharded run has, listing the same cases at the same indices.
  const std::string links = "SELECT s.name, s.file, s.text, sc.grid, sc.study_index, sc.fields, c.hash FROM studies s "
                            "JOIN study_cases sc ON sc.study_id = s.id JOIN cases c ON c.id = sc.case_id ORDER BY 5";
  EXPECT_EQ(one(m.db, "SELECT count(*) FROM studies"), "1");
  EXPECT_EQ(rows(m.db, links), rows(r.whole, links));

  // A run of the whole study on it reuses that row and solves nothing.
  const fs::path db = copy_of(m.db, "merged_run");
  const RunResult run = run_motopt("run " + kStudy + " --jobs 1 --quiet --db " + shell_quote(db.string()));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_TRUE(contains(run.out, "solved 0, failed 0, interrupted 0, already done 4")) << run.out;
  EXPECT_EQ(one(db, "SELECT count(*) FROM studies"), "1");
  EXPECT_EQ(solved_cases(db), want);
}

TEST(CliMergeTest, MergingAgainChangesNoRow) {
  const Runs& r = runs();
  const Merged& m = merged();
  ASSERT_EQ(m.result.exit_code, 0) << m.result.err;
  const fs::path db = copy_of(m.db, "merge_again");
  const auto before = dump(db);
  ASSERT_GT(before.at("trajectories").size(), 0u);
  const std::string last = shell_quote(r.shards[r.auto_shard].string());
  for (const std::string& inputs : {r.shard_args(), " " + last + r.shard_args() + " " + last}) {
    SCOPED_TRACE(inputs);
    const RunResult again = run_motopt("merge " + shell_quote(db.string()) + inputs);
    ASSERT_EQ(again.exit_code, 0) << again.err;
    for (const auto& p : r.shards)
      EXPECT_TRUE(contains(again.out, p.string() + ": 0 case(s) added, 0 replaced by a better result, " +
                                          std::to_string(hashes(p).size()) + " kept; 0 study run(s), 0 link(s) added"))
          << again.out;
    EXPECT_FALSE(contains(again.out, "(new)")) << again.out;
    EXPECT_EQ(dump(db), before);
  }
  // The unsharded run merged into it: the same results, so OUT's are kept, row for row.
  const RunResult whole = run_motopt("merge " + shell_quote(db.string()) + " " + shell_quote(r.whole.string()));
  ASSERT_EQ(whole.exit_code, 0) << whole.err;
  EXPECT_TRUE(contains(whole.out, "0 case(s) added, 0 replaced by a better result, 4 kept; 0 study run(s)")) << whole.out;
  EXPECT_EQ(dump(db), before);
}

TEST(CliMergeTest, TheBetterOfTwoResultsOfACaseIsKeptWithAllItsRows) {
  const Runs& r = runs();
  const Merged& m = merged();
  ASSERT_EQ(m.result.exit_code, 0) << m.result.err;
  const fs::path db = copy_of(m.db, "better_out");
  const fs::path other = copy_of(r.whole, "better_in");
  const std::set<std::string> all = hashes(r.whole);
  const std::vector<std::string> h(all.begin(), all.end());
  ASSERT_EQ(h.size(), 4u);
  auto id = [&](int k) { return "(SELECT id FROM cases WHERE hash = '" + h[k] + "')"; };
  // h0: a lower objective, with its own x and a one-row log: taken, all three.
  // h1: lower still, but not optimal: OUT's kept. h2: failed there: OUT's kept. h3: equal: OUT's.
  sql_exec(other, "UPDATE results SET objective = objective - 1e-3, energy = 1.0 WHERE case_id = " + id(0) +
                      "; UPDATE trajectories SET x = '[1,2,3]' WHERE case_id = " + id(0) +
                      "; DELETE FROM iterations WHERE iter > 0 AND case_id = " + id(0) +
                      "; UPDATE results SET optimal = 0, objective = objective - 1 WHERE case_id = " + id(1) +
                      "; DELETE FROM results WHERE case_id = " + id(2) + "; DELETE FROM trajectories WHERE case_id = " +
                      id(2) + "; DELETE FROM iterations WHERE case_id = " + id(2) +
                      "; UPDATE cases SET status = 'failed', reason = 'timeout' WHERE id = " + id(2) + ";");
  const auto out_before = solved_cases(db), other_cases = solved_cases(other);
  const RunResult res = run_motopt("merge " + shell_quote(db.string()) + " " + shell_quote(other.string()));
  ASSERT_EQ(res.exit_code, 0) << res.err;
  EXPECT_TRUE(contains(res.out, "0 case(s) added, 1 replaced by a better result, 3 kept")) << res.out;
  const auto now = solved_cases(db);
  EXPECT_EQ(now.at(h[0]), other_cases.at(h[0]));
  EXPECT_TRUE(contains(now.at(h[0]), "| [1,2,3] |")) << now.at(h[0]);
  EXPECT_EQ(one(db, "SELECT count(*) FROM iterations WHERE case_id = " + id(0)), "1");
  EXPECT_EQ(one(db, "SELECT energy FROM results WHERE case_id = " + id(0)), "0x1p+0");
  for (int k = 1; k < 4; ++k) EXPECT_EQ(now.at(h[k]), out_before.at(h[k])) << k;
  // Again, and the other way round: each keeps the better one it has.
  const auto merged_once = dump(db);
  ASSERT_EQ(run_motopt("merge " + shell_quote(db.string()) + " " + shell_quote(other.string())).exit_code, 0);
  EXPECT_EQ(dump(db), merged_once);
  const RunResult back = run_motopt("merge " + shell_quote(other.string()) + " " + shell_quote(db.string()));
  ASSERT_EQ(back.exit_code, 0) << back.err;
  EXPECT_TRUE(contains(back.out, "0 case(s) added, 2 replaced by a better result, 2 kept")) << back.out;
  const auto other_now = solved_cases(other);
  EXPECT_EQ(other_now.at(h[0]), other_cases.at(h[0]));  // a tie now: its own
  EXPECT_EQ(other_now.at(h[1]), out_before.at(h[1]));   // optimal beats its non-optimal one
  EXPECT_EQ(other_now.at(h[2]), out_before.at(h[2]));   // a result beats its failure
  EXPECT_EQ(other_now.at(h[3]), other_cases.at(h[3]));
}

TEST(CliMergeTest, AnotherStudyOrSchemaVersionIsOneLineAndNoDatabaseChanges) {
  const Runs& r = runs();
  const Merged& m = merged();
  ASSERT_EQ(m.result.exit_code, 0) << m.result.err;
  const fs::path dir = fresh_dir("refused");
  // A database of ci-two (registered, nothing solved: what matters is its study).
  const fs::path foreign = dir / "in" / "ci-two.sqlite";
  fs::create_directories(foreign.parent_path());
  {
    const study::Study two = study::load_study(kSource + "/tests/data/studies/ci-two.toml");
    store::Database db = store::Database::open(foreign.string(), store::Access::kWrite);
    db.register_cases(db.begin_study(two), two);
  }
  const fs::path v2 = dir / "in" / "v2.sqlite";
  fs::copy_file(r.shards[0], v2);
  const std::string other = std::to_string(store::kSchemaVersion + 1), ours = std::to_string(store::kSchemaVersion);
  sql_exec(v2, "UPDATE meta SET value = '" + other + "' WHERE key = 'schema_version'");
  const fs::path out = copy_of(m.db, "refused_out");
  const auto out_before = folder(out.parent_path()), in_before = folder(dir / "in");
  const std::string shard1 = shell_quote(r.shards[r.auto_shard].string());
  expect_one_line_error(run_motopt("merge " + shell_quote(out.string()) + " " + shard1 + " " + shell_quote(foreign.string())),
                        foreign.string() + ": holds study 'ci-two', not 'ci-small'");
  expect_one_line_error(run_motopt("merge " + shell_quote(out.string()) + " " + shell_quote(foreign.string())),
                        out.string() + ": holds study 'ci-small', not the inputs' study 'ci-two'");
  expect_one_line_error(run_motopt("merge " + shell_quote(out.string()) + " " + shell_quote(v2.string())),
                        v2.string() + ": schema version " + other + ", this motopt reads " + ours);
  expect_one_line_error(run_motopt("merge " + shell_quote(out.string()) + " " + shell_quote(out.string())),
                        out.string() + ": is the output database");
  EXPECT_EQ(folder(out.parent_path()), out_before);
  EXPECT_EQ(folder(dir / "in"), in_before);
  // An OUT of another schema version is refused too, and a missing OUT is not made.
  sql_exec(out, "UPDATE meta SET value = '" + other + "' WHERE key = 'schema_version'");
  const auto v2_out = folder(out.parent_path());
  expect_one_line_error(run_motopt("merge " + shell_quote(out.string()) + " " + shard1),
                        out.string() + ": schema version " + other + ", this motopt reads " + ours);
  EXPECT_EQ(folder(out.parent_path()), v2_out);
  const fs::path missing = dir / "new.sqlite";
  expect_one_line_error(run_motopt("merge " + shell_quote(missing.string()) + " " + shard1 + " " + shell_quote(foreign.string())),
                        foreign.string());
  EXPECT_FALSE(fs::exists(missing));
  // Usage: OUT and at least one IN.
  EXPECT_EQ(run_motopt("merge " + shell_quote(missing.string())).exit_code, 2);
  EXPECT_EQ(run_motopt("merge").exit_code, 2);
  EXPECT_FALSE(fs::exists(missing));
}

TEST(CliMergeTest, AnOutputARunnerWritesIsRefused) {
  const Runs& r = runs();
  const fs::path out = copy_of(r.shards[0], "locked_out");
  const auto before = folder(out.parent_path());
  {
    const store::RunnerLock held(out.string());  // as a running `motopt run --db OUT` holds it
    expect_one_line_error(run_motopt("merge " + shell_quote(out.string()) + " " + shell_quote(r.shards[r.auto_shard].string())),
                          out.string() + ": another motopt run is writing this database");
  }
  EXPECT_EQ(folder(out.parent_path()), before);
}

}  // namespace
}  // namespace motopt
