// `motopt plan` and `motopt run` (src/cli/cmd_study.cpp, src/study/executors/local.cpp, src/study/worker_pool.cpp) run as processes on
// studies/ci-small.toml (4 coarse kicks): every case solved once into SQLite, nothing solved twice,
// a runner killed with SIGKILL or stopped with SIGTERM / Ctrl-C resumes to the same results bit
// for bit, 2 workers give the results of 1, failed cases wait for --retry-failed, and bad input
// (a malformed study, a file that is no database, a second runner) is exit status 2 with one line.
//
// The expensive runs are shared by the tests that read them (function-local statics); the
// databases live in one temp directory per test process, removed when every test passed. The
// wall time of each run is printed as "[ timing ]" lines.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cli_util.hpp"
#include "study/study.hpp"

namespace motopt {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

const std::string kSource = MOTOPT_SOURCE_DIR;
const std::string kBinary = MOTOPT_BINARY;
const std::string kStudy = "studies/ci-small.toml";          // 4 cases
const std::string kTwo = "tests/data/studies/ci-two.toml";    // 2 of them
constexpr double kPollTimeout = 60.0;                         // s, for anything we wait for
constexpr double kWorkerGoneTimeout = 2.0;                    // s, for workers to die with their runner

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
void nap() { std::this_thread::sleep_for(std::chrono::milliseconds(20)); }

void timing(const std::string& what, double seconds) {
  std::printf("[ timing ] %-58s %6.2f s\n", what.c_str(), seconds);
  std::fflush(stdout);
}

// ---------------------------------------------------------------------------------------------
// temp directories

/// One directory per test process for the shared runs, removed at exit when every test passed.
class TempRoot : public ::testing::Environment {
 public:
  static const fs::path& path() {
    static const fs::path p = [] {
      fs::path d = fs::path(::testing::TempDir()) / ("motopt_cli_study_test_" + std::to_string(::getpid()));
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

/// A fresh directory under the root.
fs::path fresh_dir(const std::string& tag) {
  static int counter = 0;
  const fs::path d = TempRoot::path() / (tag + "_" + std::to_string(counter++));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// ---------------------------------------------------------------------------------------------
// running motopt

using test::expect_one_line_error;
using test::run_motopt;
using test::RunResult;
using test::slurp;

using test::shell_quote;

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

/// A motopt process started in the background (fork + exec, no shell between), as the leader of
/// its own process group (so that its workers can be found and a "Ctrl-C" sent to all of them).
/// The destructor kills the group and reaps the process if the test did not.
class Background {
 public:
  explicit Background(const std::vector<std::string>& args, const std::string& tag) {
    out_ = TempRoot::path() / (tag + ".out");
    err_ = TempRoot::path() / (tag + ".err");
    started_ = Clock::now();
    pid_ = ::fork();
    if (pid_ == 0) {
      ::setpgid(0, 0);
      if (::chdir(kSource.c_str()) != 0) ::_exit(125);
      const int in = ::open("/dev/null", O_RDONLY);
      const int o = ::open(out_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int e = ::open(err_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (in < 0 || o < 0 || e < 0) ::_exit(126);
      ::dup2(in, 0), ::dup2(o, 1), ::dup2(e, 2);
      std::vector<char*> argv;
      argv.push_back(const_cast<char*>(kBinary.c_str()));
      for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      ::execv(kBinary.c_str(), argv.data());
      ::_exit(127);
    }
    if (pid_ > 0) ::setpgid(pid_, pid_);  // also from here: no race with the first signal
  }
  ~Background() {
    if (pid_ > 0 && !status_) {
      ::kill(-pid_, SIGKILL);
      ::kill(pid_, SIGKILL);
      int st = 0;
      ::waitpid(pid_, &st, 0);
    }
  }
  Background(const Background&) = delete;
  Background& operator=(const Background&) = delete;

  pid_t pid() const { return pid_; }
  bool started() const { return pid_ > 0; }
  /// The raw wait status once it ended, waiting at most `timeout` s (nullopt: still running).
  std::optional<int> wait(double timeout) {
    const auto t0 = Clock::now();
    while (!status_) {
      int st = 0;
      const pid_t r = ::waitpid(pid_, &st, WNOHANG);
      if (r == pid_) {
        status_ = st;
        wall_ = seconds_since(started_);
        break;
      }
      if (r < 0 || seconds_since(t0) > timeout) break;
      nap();
    }
    return status_;
  }
  double wall() const { return wall_; }
  std::string out() const { return slurp(out_); }
  std::string err() const { return slurp(err_); }

 private:
  pid_t pid_ = -1;
  std::optional<int> status_;
  fs::path out_, err_;
  Clock::time_point started_;
  double wall_ = 0;
};

// ---------------------------------------------------------------------------------------------
// processes, from /proc

struct ProcStat {
  pid_t pid = 0, ppid = 0, pgrp = 0;
  char state = '?';
};

std::optional<ProcStat> proc_stat(pid_t pid) {
  const std::string s = slurp("/proc/" + std::to_string(pid) + "/stat");
  const auto rp = s.rfind(')');  // the command name may hold spaces and parentheses
  if (s.empty() || rp == std::string::npos) return std::nullopt;
  ProcStat p;
  p.pid = pid;
  std::istringstream in(s.substr(rp + 1));
  in >> p.state >> p.ppid >> p.pgrp;
  if (!in) return std::nullopt;
  return p;
}

std::vector<ProcStat> all_processes() {
  std::vector<ProcStat> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator("/proc", ec)) {
    const std::string name = e.path().filename().string();
    if (name.empty() || name.find_first_not_of("0123456789") != std::string::npos) continue;
    if (auto p = proc_stat(std::stoi(name))) out.push_back(*p);
  }
  return out;
}

std::vector<std::string> cmdline(pid_t pid) {
  const std::string s = slurp("/proc/" + std::to_string(pid) + "/cmdline");
  std::vector<std::string> args;
  std::string cur;
  for (char c : s) {
    if (c == '\0') args.push_back(cur), cur.clear();
    else cur += c;
  }
  return args;
}

/// Live (not zombie) `motopt worker` processes whose parent is `runner`.
std::vector<pid_t> workers_of(pid_t runner) {
  std::vector<pid_t> out;
  for (const auto& p : all_processes()) {
    if (p.ppid != runner || p.state == 'Z') continue;
    const auto args = cmdline(p.pid);
    if (args.size() >= 2 && args[1] == "worker") out.push_back(p.pid);
  }
  return out;
}

/// Live (not zombie) processes of a process group.
std::vector<pid_t> live_in_group(pid_t pgrp) {
  std::vector<pid_t> out;
  for (const auto& p : all_processes())
    if (p.pgrp == pgrp && p.state != 'Z') out.push_back(p.pid);
  return out;
}

/// Waits until no live process is left in the group; returns the survivors after `timeout` s.
std::vector<pid_t> wait_group_gone(pid_t pgrp, double timeout) {
  const auto t0 = Clock::now();
  std::vector<pid_t> live = live_in_group(pgrp);
  while (!live.empty() && seconds_since(t0) < timeout) {
    nap();
    live = live_in_group(pgrp);
  }
  return live;
}

// ---------------------------------------------------------------------------------------------
// reading a database (read-only, as another process would)

using Row = std::vector<std::string>;

/// Every value as exact text: integers in decimal, REALs in hexadecimal floating point (%a, bit
/// exact), TEXT as is, NULL as "NULL". nullopt when the file cannot be read (yet).
std::optional<std::vector<Row>> read_rows(const fs::path& db, const std::string& sql, std::string* error = nullptr) {
  sqlite3* h = nullptr;
  if (sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    if (error) *error = h ? sqlite3_errmsg(h) : "cannot open";
    sqlite3_close(h);
    return std::nullopt;
  }
  sqlite3_busy_timeout(h, 5000);
  sqlite3_stmt* st = nullptr;
  std::vector<Row> rows;
  bool ok = sqlite3_prepare_v2(h, sql.c_str(), -1, &st, nullptr) == SQLITE_OK;
  int rc = SQLITE_ROW;
  while (ok && (rc = sqlite3_step(st)) == SQLITE_ROW) {
    Row r;
    for (int c = 0; c < sqlite3_column_count(st); ++c) {
      switch (sqlite3_column_type(st, c)) {
        case SQLITE_NULL: r.push_back("NULL"); break;
        case SQLITE_INTEGER: r.push_back(std::to_string(sqlite3_column_int64(st, c))); break;
        case SQLITE_FLOAT: {
          char buf[64];
          std::snprintf(buf, sizeof buf, "%a", sqlite3_column_double(st, c));
          r.push_back(buf);
          break;
        }
        default: {
          const auto* t = reinterpret_cast<const char*>(sqlite3_column_text(st, c));
          r.push_back(std::string(t, static_cast<size_t>(sqlite3_column_bytes(st, c))));
        }
      }
    }
    rows.push_back(std::move(r));
  }
  ok = ok && rc == SQLITE_DONE;
  if (!ok && error) *error = sqlite3_errmsg(h);
  sqlite3_finalize(st);
  sqlite3_close(h);
  if (!ok) return std::nullopt;
  return rows;
}

/// A single integer (count(*) …); nullopt when the database cannot be read (yet).
std::optional<long long> read_count(const fs::path& db, const std::string& sql) {
  // Not before the runner has switched the file to WAL (its -wal file exists): a reader in the
  // middle of that switch could make it fail.
  if (!fs::exists(db.string() + "-wal")) return std::nullopt;
  const auto rows = read_rows(db, sql);
  if (!rows || rows->size() != 1 || rows->front().size() != 1) return std::nullopt;
  return std::stoll(rows->front()[0]);
}

long long count(const fs::path& db, const std::string& sql) {
  std::string error;
  const auto rows = read_rows(db, sql, &error);
  if (!rows || rows->size() != 1 || rows->front().size() != 1) {
    ADD_FAILURE() << db << ": " << sql << ": " << error;
    return -1;
  }
  return std::stoll(rows->front()[0]);
}

/// What a database holds about one case, every value as exact text.
struct CaseState {
  std::string status, attempts, reason;
  std::string results_rowid, ipopt_status, energy, iterations, x;  // "NULL" without a result
  bool operator==(const CaseState&) const = default;
};

std::map<std::string, CaseState> snapshot(const fs::path& db) {
  std::string error;
  const auto rows = read_rows(db,
                              "SELECT c.hash, c.status, c.attempts, c.reason, r.rowid, r.ipopt_status, r.energy, "
                              "r.iterations, t.x FROM cases c LEFT JOIN results r ON r.case_id = c.id "
                              "LEFT JOIN trajectories t ON t.case_id = c.id ORDER BY c.hash",
                              &error);
  std::map<std::string, CaseState> out;
  if (!rows) {
    ADD_FAILURE() << db << ": " << error;
    return out;
  }
  for (const Row& r : *rows) {
    EXPECT_EQ(out.count(r[0]), 0u) << "case " << r[0] << " twice in " << db;
    out[r[0]] = {r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8]};
  }
  return out;
}

/// Polls until `pred` holds, at most kPollTimeout s; false on timeout.
template <class F>
bool eventually(F pred, double timeout = kPollTimeout) {
  const auto t0 = Clock::now();
  while (!pred()) {
    if (seconds_since(t0) > timeout) return false;
    nap();
  }
  return true;
}

const std::string kDone = "SELECT count(*) FROM cases WHERE status = 'done'";

/// Starts `motopt run STUDY --jobs JOBS --db DB --quiet` in the background and waits until at
/// least one case is done and a worker is solving the next one. Fills `workers` with the worker
/// pids seen then. False on timeout.
bool start_and_wait_first_done(Background& bg, const fs::path& db, std::vector<pid_t>& workers) {
  if (!bg.started()) return false;
  return eventually([&] {
    const auto done = read_count(db, kDone);
    if (!done || *done < 1) return false;
    workers = workers_of(bg.pid());
    return !workers.empty();
  });
}

// ---------------------------------------------------------------------------------------------
// the shared runs

struct SolvedRun {
  fs::path db;
  RunResult result;
  std::map<std::string, CaseState> cases;  // right after the run (other tests may run it again)
  long long studies = -1;                  // rows of `studies` then
};

/// ci-small with 2 workers into a fresh database.
const SolvedRun& jobs2_run() {
  static const SolvedRun r = [] {
    SolvedRun s;
    s.db = fresh_dir("jobs2") / "d1.sqlite";
    s.result = run_motopt("run " + kStudy + " --jobs 2 --db " + shell_quote(s.db.string()) + " --quiet");
    timing("run ci-small --jobs 2 (D1, 4 cases)", s.result.wall);
    s.cases = snapshot(s.db);
    s.studies = count(s.db, "SELECT count(*) FROM studies");
    return s;
  }();
  return r;
}

/// ci-small with 1 worker into a fresh database: the reference.
const SolvedRun& jobs1_run() {
  static const SolvedRun r = [] {
    SolvedRun s;
    s.db = fresh_dir("jobs1") / "d3.sqlite";
    s.result = run_motopt("run " + kStudy + " --jobs 1 --db " + shell_quote(s.db.string()) + " --quiet");
    timing("run ci-small --jobs 1 (D3, 4 cases)", s.result.wall);
    return s;
  }();
  return r;
}

/// ci-small with 1 worker, killed with SIGKILL once a case is done (resumed_run() resumes it).
struct KilledRun {
  fs::path db;
  bool reached_first_done = false;
  std::vector<pid_t> workers_at_kill;
  int kill_status = 0;
  std::vector<pid_t> survivors;            // live processes of the runner's group 2 s after the kill
  std::map<std::string, CaseState> after_kill;
  long long done_after_kill = -1, done_without_result = -1, result_without_done = -1, running_after_kill = -1;
};

const KilledRun& killed_run() {
  static const KilledRun r = [] {
    KilledRun k;
    k.db = fresh_dir("killed") / "d2.sqlite";
    {
      Background bg({"run", kStudy, "--jobs", "1", "--db", k.db.string(), "--quiet"}, "killed_runner");
      k.reached_first_done = start_and_wait_first_done(bg, k.db, k.workers_at_kill);
      ::kill(bg.pid(), SIGKILL);
      if (const auto st = bg.wait(kPollTimeout)) k.kill_status = *st;
      timing("run ci-small --jobs 1 until the first case is done (D2)", bg.wall());
      k.survivors = wait_group_gone(bg.pid(), kWorkerGoneTimeout);
      if (!k.survivors.empty()) ::kill(-bg.pid(), SIGKILL);  // do not leave them solving
    }
    k.after_kill = snapshot(k.db);
    k.done_after_kill = count(k.db, kDone);
    k.done_without_result = count(k.db,
                                  "SELECT count(*) FROM cases c WHERE status = 'done' AND (NOT EXISTS (SELECT 1 FROM "
                                  "results r WHERE r.case_id = c.id) OR NOT EXISTS (SELECT 1 FROM trajectories t "
                                  "WHERE t.case_id = c.id))");
    k.result_without_done = count(k.db,
                                  "SELECT count(*) FROM cases c WHERE status != 'done' AND (EXISTS (SELECT 1 FROM "
                                  "results r WHERE r.case_id = c.id) OR EXISTS (SELECT 1 FROM trajectories t WHERE "
                                  "t.case_id = c.id))");
    k.running_after_kill = count(k.db, "SELECT count(*) FROM cases WHERE status = 'running'");
    return k;
  }();
  return r;
}

/// killed_run() resumed with 2 workers.
const RunResult& resumed_run() {
  static const RunResult r = [] {
    const KilledRun& k = killed_run();
    RunResult res = run_motopt("run " + kStudy + " --jobs 2 --db " + shell_quote(k.db.string()) + " --quiet");
    timing("resume ci-small --jobs 2 after SIGKILL (D2)", res.wall);
    return res;
  }();
  return r;
}

/// The results of two databases of the same study are the same: same cases, one result each,
/// energies, iterations and optimal x identical as text.
void expect_same_results(const fs::path& a, const fs::path& b) {
  const auto sa = snapshot(a), sb = snapshot(b);
  ASSERT_EQ(sa.size(), 4u);
  ASSERT_EQ(sb.size(), 4u);
  for (const auto& [hash, ca] : sa) {
    SCOPED_TRACE("case " + hash);
    ASSERT_EQ(sb.count(hash), 1u) << "not in " << b;
    const CaseState& cb = sb.at(hash);
    EXPECT_EQ(ca.status, "done");
    EXPECT_EQ(cb.status, "done");
    EXPECT_NE(ca.results_rowid, "NULL");
    EXPECT_NE(cb.results_rowid, "NULL");
    EXPECT_EQ(ca.ipopt_status, cb.ipopt_status);
    EXPECT_EQ(ca.energy, cb.energy);
    EXPECT_EQ(ca.iterations, cb.iterations);
    EXPECT_FALSE(ca.x.empty());
    EXPECT_EQ(ca.x, cb.x);
  }
  for (const fs::path& db : {a, b}) {
    EXPECT_EQ(count(db, "SELECT count(*) FROM results"), 4) << db;
    EXPECT_EQ(count(db, "SELECT count(*) FROM trajectories"), 4) << db;
    EXPECT_EQ(count(db, "SELECT count(DISTINCT case_id) FROM results"), 4) << db;
  }
}

// ---------------------------------------------------------------------------------------------
// plan

TEST(CliPlanTest, PlanPrintsTheFourCasesOfCiSmallWithTheirHashes) {
  const RunResult r = run_motopt("plan " + kStudy);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  EXPECT_TRUE(contains(r.out, "study ci-small: 4 cases (4 distinct)")) << r.out;
  const study::Study s = study::load_study(kSource + "/" + kStudy);
  ASSERT_EQ(s.cases.size(), 4u);
  for (const auto& c : s.cases) EXPECT_TRUE(contains(r.out, c.hash.substr(0, 12))) << c.hash << "\n" << r.out;
}

TEST(CliPlanTest, PlanCsvIsAPointsFileThatGivesTheSameCases) {
  const RunResult csv = run_motopt("plan " + kStudy + " --format csv");
  ASSERT_EQ(csv.exit_code, 0) << csv.err;
  std::istringstream lines(csv.out);
  std::string line, points;
  std::getline(lines, line);
  EXPECT_EQ(line, "index,grid,hash,friction.cr,constraints.joint_limits.lower_deg.RLEG_JOINT3");
  std::vector<std::string> hashes;
  while (std::getline(lines, line)) {
    // index,grid,hash,values…: the values alone are a points row.
    size_t at = 0;
    for (int k = 0; k < 3; ++k) at = line.find(',', at) + 1;
    hashes.push_back(line.substr(line.find(',', line.find(',') + 1) + 1, 32));
    points += line.substr(at) + "\n";
  }
  ASSERT_EQ(hashes.size(), 4u);
  const fs::path dir = fresh_dir("plan_csv");
  std::ofstream(dir / "points.csv") << "friction.cr,constraints.joint_limits.lower_deg.RLEG_JOINT3\n" << points;
  std::ofstream(dir / "study.toml")
      << "base = \"" << kSource << "/studies/kick.toml\"\n"
      << "set = { \"motion.npj\" = 7, \"discretization.constraint_instants\" = 7, \"discretization.integration_points\" = 31 }\n"
      << "[[grid]]\nname = \"again\"\npoints = \"points.csv\"\n";
  const RunResult json = run_motopt("plan " + shell_quote((dir / "study.toml").string()) + " --format json");
  ASSERT_EQ(json.exit_code, 0) << json.err;
  const auto j = nlohmann::json::parse(json.out);
  ASSERT_EQ(j["cases"].size(), 4u);
  for (size_t i = 0; i < 4; ++i) EXPECT_EQ(j["cases"][i]["hash"], hashes[i]) << i;
  EXPECT_EQ(j["cases"][0]["sensitivities"].size(), 2u);  // both columns are floating-point fields
  const RunResult bad = run_motopt("plan " + kStudy + " --format xml");
  EXPECT_NE(bad.exit_code, 0);
}

// ---------------------------------------------------------------------------------------------
// run

TEST(CliRunTest, RunSolvesEveryCaseIntoTheDatabase) {
  const SolvedRun& d1 = jobs2_run();
  ASSERT_EQ(d1.result.exit_code, 0) << d1.result.err;
  EXPECT_TRUE(contains(d1.result.out, "solved 4, failed 0, interrupted 0, already done 0")) << d1.result.out;
  const RunResult q = run_motopt("query " + shell_quote(d1.db.string()) + " \"SELECT count(*) FROM cases WHERE status='done'\" --format csv");
  ASSERT_EQ(q.exit_code, 0) << q.err;
  EXPECT_EQ(q.out, "count(*)\n4\n");
  const auto rows = read_rows(d1.db, "SELECT ipopt_status, optimal FROM results");
  ASSERT_TRUE(rows);
  ASSERT_EQ(rows->size(), 4u);
  for (const Row& r : *rows) {
    EXPECT_EQ(r[0], "Solve_Succeeded");
    EXPECT_EQ(r[1], "1");
  }
  ASSERT_EQ(d1.cases.size(), 4u);
  for (const auto& [hash, c] : d1.cases) {
    EXPECT_EQ(c.status, "done") << hash;
    EXPECT_EQ(c.attempts, "1") << hash;
    EXPECT_EQ(c.reason, "NULL") << hash;
  }
  EXPECT_EQ(d1.studies, 1);
}

TEST(CliRunTest, SecondRunOnTheSameDatabaseSolvesNothing) {
  const SolvedRun& d1 = jobs2_run();
  ASSERT_EQ(d1.result.exit_code, 0) << d1.result.err;
  const auto& before = d1.cases;
  const long long studies = count(d1.db, "SELECT count(*) FROM studies");
  const RunResult again = run_motopt("run " + kStudy + " --jobs 2 --db " + shell_quote(d1.db.string()) + " --quiet");
  timing("second run ci-small on D1 (nothing to solve)", again.wall);
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_TRUE(contains(again.out, "solved 0, failed 0, interrupted 0, already done 4")) << again.out;
  EXPECT_TRUE(contains(again.err, "4 already done")) << again.err;
  const auto after = snapshot(d1.db);
  ASSERT_EQ(before.size(), 4u);
  EXPECT_EQ(after, before);  // same rowids, energies, iterations, x, attempts
  for (const auto& [hash, c] : after) EXPECT_NE(c.results_rowid, "NULL") << hash;
  EXPECT_EQ(count(d1.db, "SELECT count(*) FROM results"), 4);
  EXPECT_EQ(count(d1.db, "SELECT count(*) FROM studies"), studies);  // the same study again: no duplicate row
}

TEST(CliRunTest, TwoWorkersGiveTheResultsOfOneBitForBit) {
  const SolvedRun& d1 = jobs2_run();
  const SolvedRun& d3 = jobs1_run();
  ASSERT_EQ(d1.result.exit_code, 0) << d1.result.err;
  ASSERT_EQ(d3.result.exit_code, 0) << d3.result.err;
  expect_same_results(d1.db, d3.db);
}

TEST(CliRunTest, KilledRunnerLeavesNoHalfWrittenCaseAndNoWorker) {
  const KilledRun& k = killed_run();
  ASSERT_TRUE(k.reached_first_done) << "no case done (or no worker seen) within " << kPollTimeout << " s";
  EXPECT_TRUE(WIFSIGNALED(k.kill_status) && WTERMSIG(k.kill_status) == SIGKILL) << k.kill_status;
  EXPECT_EQ(k.workers_at_kill.size(), 1u);  // --jobs 1
  EXPECT_TRUE(k.survivors.empty()) << k.survivors.size() << " process(es) of the runner alive "
                                   << kWorkerGoneTimeout << " s after its SIGKILL, e.g. " << k.survivors.front();
  for (pid_t w : k.workers_at_kill) {
    const auto st = proc_stat(w);
    EXPECT_TRUE(!st || st->state == 'Z') << "worker " << w << " still alive";
  }
  EXPECT_GE(k.done_after_kill, 1);
  EXPECT_LT(k.done_after_kill, 4);
  EXPECT_EQ(k.done_without_result, 0);
  EXPECT_EQ(k.result_without_done, 0);
  EXPECT_EQ(k.running_after_kill, 1);  // the case being solved: left 'running' for the next run to reset
}

TEST(CliRunTest, RunKilledHalfwayResumesToTheResultsOfAnUninterruptedRun) {
  const KilledRun& k = killed_run();
  ASSERT_TRUE(k.reached_first_done);
  const RunResult& resume = resumed_run();
  ASSERT_EQ(resume.exit_code, 0) << resume.err;
  EXPECT_TRUE(contains(resume.err, "1 case(s) left running by an earlier run are pending again")) << resume.err;
  EXPECT_TRUE(contains(resume.out, "solved " + std::to_string(4 - k.done_after_kill) + ", failed 0, interrupted 0, already done " +
                                         std::to_string(k.done_after_kill)))
      << resume.out;
  EXPECT_EQ(count(k.db, kDone), 4);
  // The cases done before the kill were not solved again.
  const auto now = snapshot(k.db);
  for (const auto& [hash, c] : k.after_kill) {
    if (c.status != "done") continue;
    ASSERT_EQ(now.count(hash), 1u) << hash;
    EXPECT_EQ(now.at(hash), c) << hash;
  }
  EXPECT_EQ(count(k.db, "SELECT count(*) FROM cases WHERE attempts = 2"), 1);  // the one killed mid-solve
  const SolvedRun& d3 = jobs1_run();
  ASSERT_EQ(d3.result.exit_code, 0) << d3.result.err;
  expect_same_results(k.db, d3.db);
}

TEST(CliRunTest, SampledStudyKilledHalfwayResumesToTheResultsOfAnUninterruptedRun) {
  const std::string sampled = "tests/data/studies/ci-sampled.toml";  // 4 Latin-hypercube points
  const fs::path dir = fresh_dir("sampled");
  const fs::path whole = dir / "whole.sqlite", killed = dir / "killed.sqlite";
  const RunResult ref = run_motopt("run " + sampled + " --jobs 1 --db " + shell_quote(whole.string()) + " --quiet");
  ASSERT_EQ(ref.exit_code, 0) << ref.err;
  std::vector<pid_t> workers;
  long long done_at_kill = -1;
  {
    Background bg({"run", sampled, "--jobs", "1", "--db", killed.string(), "--quiet"}, "killed_sampled_runner");
    ASSERT_TRUE(start_and_wait_first_done(bg, killed, workers));
    ::kill(bg.pid(), SIGKILL);
    bg.wait(kPollTimeout);
    EXPECT_TRUE(wait_group_gone(bg.pid(), kWorkerGoneTimeout).empty()) << "workers outlived their runner";
    done_at_kill = count(killed, kDone);
  }
  EXPECT_GE(done_at_kill, 1);
  EXPECT_LT(done_at_kill, 4);
  const RunResult resume = run_motopt("run " + sampled + " --jobs 2 --db " + shell_quote(killed.string()) + " --quiet");
  ASSERT_EQ(resume.exit_code, 0) << resume.err;
  EXPECT_TRUE(contains(resume.out, "already done " + std::to_string(done_at_kill))) << resume.out;
  expect_same_results(killed, whole);
}

TEST(CliRunTest, SigtermStopsWithStatus130AndTheRunResumes) {
  const fs::path db = fresh_dir("sigterm") / "t.sqlite";
  Background bg({"run", kStudy, "--jobs", "1", "--db", db.string(), "--quiet"}, "sigterm_runner");
  std::vector<pid_t> workers;
  ASSERT_TRUE(start_and_wait_first_done(bg, db, workers));
  ASSERT_EQ(::kill(bg.pid(), SIGTERM), 0);
  const auto st = bg.wait(kPollTimeout);
  ASSERT_TRUE(st) << "runner still running " << kPollTimeout << " s after SIGTERM";
  timing("run ci-small --jobs 1 until SIGTERM after the first case", bg.wall());
  EXPECT_TRUE(WIFEXITED(*st) && WEXITSTATUS(*st) == 130) << "wait status " << *st;
  EXPECT_TRUE(contains(bg.out(), "interrupted 1")) << bg.out();
  EXPECT_TRUE(contains(bg.err(), "stopped by a signal")) << bg.err();
  EXPECT_TRUE(wait_group_gone(bg.pid(), kWorkerGoneTimeout).empty()) << "a worker outlived its runner";
  EXPECT_EQ(count(db, "SELECT count(*) FROM cases WHERE status = 'running'"), 0);
  const long long done = count(db, kDone);
  EXPECT_GE(done, 1);
  EXPECT_EQ(count(db, "SELECT count(*) FROM cases WHERE status = 'done' AND id NOT IN (SELECT case_id FROM results)"), 0);
  EXPECT_EQ(count(db, "SELECT count(*) FROM cases WHERE status = 'pending'"), 4 - done);

  const RunResult resume = run_motopt("run " + kStudy + " --jobs 2 --db " + shell_quote(db.string()) + " --quiet");
  timing("resume ci-small --jobs 2 after SIGTERM", resume.wall);
  ASSERT_EQ(resume.exit_code, 0) << resume.err;
  EXPECT_FALSE(contains(resume.err, "left running")) << resume.err;  // none was
  EXPECT_TRUE(contains(resume.out, "already done " + std::to_string(done))) << resume.out;
  EXPECT_EQ(count(db, kDone), 4);
  EXPECT_EQ(count(db, "SELECT count(*) FROM results WHERE ipopt_status = 'Solve_Succeeded'"), 4);
}

TEST(CliRunTest, CtrlCToTheProcessGroupStopsWithStatus130) {
  const fs::path db = fresh_dir("sigint") / "i.sqlite";
  Background bg({"run", kTwo, "--jobs", "1", "--db", db.string(), "--quiet"}, "sigint_runner");
  std::vector<pid_t> workers;
  ASSERT_TRUE(start_and_wait_first_done(bg, db, workers));
  ASSERT_EQ(::kill(-bg.pid(), SIGINT), 0);  // as a terminal does: the runner and its workers
  const auto st = bg.wait(kPollTimeout);
  ASSERT_TRUE(st) << "runner still running " << kPollTimeout << " s after SIGINT";
  timing("run ci-two --jobs 1 until Ctrl-C after the first case", bg.wall());
  EXPECT_TRUE(WIFEXITED(*st) && WEXITSTATUS(*st) == 130) << "wait status " << *st;
  EXPECT_TRUE(contains(bg.out(), "solved 1, failed 0, interrupted 1")) << bg.out();
  EXPECT_TRUE(wait_group_gone(bg.pid(), kWorkerGoneTimeout).empty()) << "a worker outlived its runner";
  EXPECT_EQ(count(db, "SELECT count(*) FROM cases WHERE status = 'running'"), 0);
  EXPECT_EQ(count(db, "SELECT count(*) FROM cases WHERE status = 'pending'"), 1);
  EXPECT_EQ(count(db, kDone), 1);
}

TEST(CliRunTest, FailedCasesWaitForRetryFailed) {
  const fs::path db = fresh_dir("retry") / "r.sqlite";
  const std::string run = "run " + kTwo + " --jobs 2 --db " + shell_quote(db.string()) + " --quiet";
  // 1. A 10 ms limit per case: the runner kills every worker.
  const RunResult timed_out = run_motopt(run + " --timeout 0.01");
  timing("run ci-two --timeout 0.01 (every case fails)", timed_out.wall);
  ASSERT_EQ(timed_out.exit_code, 3) << timed_out.err;  // a case without a result
  EXPECT_TRUE(contains(timed_out.out, "solved 0, failed 2")) << timed_out.out;
  EXPECT_EQ(count(db, "SELECT count(*) FROM cases WHERE status = 'failed' AND reason LIKE '%timeout%'"), 2);
  EXPECT_EQ(count(db, "SELECT count(*) FROM results"), 0);
  // 2. Without --retry-failed they are skipped, and said to be.
  const RunResult skipped = run_motopt(run);
  ASSERT_EQ(skipped.exit_code, 3) << skipped.err;  // the study still has cases without a result
  EXPECT_TRUE(contains(skipped.out, "solved 0, failed 0")) << skipped.out;
  EXPECT_TRUE(contains(skipped.err, "2 failed earlier (--retry-failed reruns them)")) << skipped.err;
  EXPECT_EQ(count(db, "SELECT count(*) FROM cases WHERE status = 'failed' AND attempts = 1"), 2);
  // 3. With --retry-failed (and no timeout) they are solved.
  const RunResult retried = run_motopt(run + " --retry-failed");
  timing("run ci-two --retry-failed (2 cases)", retried.wall);
  ASSERT_EQ(retried.exit_code, 0) << retried.err;
  EXPECT_TRUE(contains(retried.out, "solved 2, failed 0")) << retried.out;
  EXPECT_EQ(count(db, kDone), 2);
  EXPECT_EQ(count(db, "SELECT count(*) FROM cases WHERE reason IS NOT NULL"), 0);
  EXPECT_EQ(count(db, "SELECT count(*) FROM cases WHERE attempts = 2"), 2);
  EXPECT_EQ(count(db, "SELECT count(*) FROM results WHERE ipopt_status = 'Solve_Succeeded'"), 2);
}

// ---------------------------------------------------------------------------------------------
// errors

TEST(CliRunErrorTest, MalformedStudyExitsWith2AndOneLineBeforeTouchingAnyDatabase) {
  const fs::path dir = fresh_dir("malformed");
  for (const std::string f : {"unknown_top_key.toml", "syntax_error.toml", "negative_cr.toml", "missing_base.toml"}) {
    SCOPED_TRACE(f);
    const std::string path = "tests/data/studies/" + f;
    const fs::path db = dir / (f + ".sqlite");
    expect_one_line_error(run_motopt("run " + path + " --jobs 1 --db " + shell_quote(db.string())), path);
    EXPECT_FALSE(fs::exists(db));
    EXPECT_FALSE(fs::exists(db.string() + ".lock"));
    expect_one_line_error(run_motopt("plan " + path), path);
  }
}

TEST(CliRunErrorTest, CorruptDatabaseExitsWith2AndIsLeftUntouched) {
  const fs::path db = fresh_dir("corrupt") / "c.sqlite";
  std::string bytes(8192, '\0');
  std::mt19937 rng(20240501);
  for (char& c : bytes) c = static_cast<char>(rng() & 0xff);
  {
    std::ofstream(db, std::ios::binary) << bytes;
  }
  ASSERT_EQ(slurp(db), bytes);
  const RunResult r = run_motopt("run " + kTwo + " --jobs 1 --db " + shell_quote(db.string()) + " --quiet");
  expect_one_line_error(r, db.string() + ": not a motopt results database");
  EXPECT_EQ(slurp(db), bytes) << "the file was modified";
  EXPECT_FALSE(fs::exists(db.string() + "-wal"));
  EXPECT_FALSE(fs::exists(db.string() + "-journal"));
}

TEST(CliRunErrorTest, SecondRunnerOnTheSameDatabaseExitsWith2) {
  const fs::path db = fresh_dir("two_runners") / "l.sqlite";
  Background first({"run", kTwo, "--jobs", "1", "--db", db.string(), "--quiet"}, "first_runner");
  ASSERT_TRUE(first.started());
  ASSERT_TRUE(eventually([&] { return read_count(db, "SELECT count(*) FROM cases WHERE status = 'running'").value_or(0) >= 1; }))
      << "the first runner started no case";
  const auto before = snapshot(db);
  const RunResult second = run_motopt("run " + kTwo + " --jobs 1 --db " + shell_quote(db.string()) + " --quiet");
  expect_one_line_error(second, "another motopt run");
  EXPECT_TRUE(contains(second.err, db.string())) << second.err;
  EXPECT_FALSE(first.wait(0).has_value()) << "the first runner ended";
  const auto after = snapshot(db);
  EXPECT_EQ(count(db, "SELECT count(*) FROM studies"), 1) << "the second runner recorded a run";
  for (const auto& [hash, c] : before)
    if (after.count(hash) && c.status == "running") {
      EXPECT_NE(after.at(hash).status, "pending") << hash;
    }
  ::kill(first.pid(), SIGKILL);
  first.wait(kPollTimeout);
  EXPECT_TRUE(wait_group_gone(first.pid(), kWorkerGoneTimeout).empty());
}

// ---------------------------------------------------------------------------------------------
// descriptors the workers inherit

/// The pipe inodes ("pipe:[N]") and files each live worker of `runner` holds, by descriptor.
std::map<pid_t, std::map<int, std::string>> worker_descriptors(pid_t runner) {
  std::map<pid_t, std::map<int, std::string>> out;
  for (pid_t w : workers_of(runner)) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator("/proc/" + std::to_string(w) + "/fd", ec)) {
      std::error_code ec2;
      const fs::path target = fs::read_symlink(e.path(), ec2);
      if (!ec2) out[w][std::stoi(e.path().filename().string())] = target.string();
    }
  }
  return out;
}

/// Starts ci-small with 2 workers and returns the descriptors of both once both are running.
std::map<pid_t, std::map<int, std::string>> descriptors_of_two_workers(const fs::path& db) {
  Background bg({"run", kStudy, "--jobs", "2", "--db", db.string(), "--quiet"}, "fd_runner");
  std::map<pid_t, std::map<int, std::string>> fds;
  EXPECT_TRUE(eventually([&] {
    fds = worker_descriptors(bg.pid());
    return fds.size() == 2 && std::all_of(fds.begin(), fds.end(), [](const auto& w) { return w.second.count(2) > 0; });
  })) << "never saw two workers";
  ::kill(bg.pid(), SIGKILL);
  bg.wait(kPollTimeout);
  wait_group_gone(bg.pid(), kWorkerGoneTimeout);
  return fds;
}

// A worker must hold no other worker's pipe ends (src/study/worker_pool.cpp makes them with
// pipe2(…, O_CLOEXEC)): a second worker holding the runner's write end of the first one's stdin
// would keep worker_main reading to EOF, and the first `jobs` cases would be solved one after the
// other.
TEST(CliRunWorkerTest, NoWorkerHoldsAnotherWorkersPipes) {
  const auto fds = descriptors_of_two_workers(fresh_dir("fd_pipes") / "p.sqlite");
  ASSERT_EQ(fds.size(), 2u);
  std::map<std::string, pid_t> own;  // pipe → the worker whose stdin/stdout/stderr it is
  for (const auto& [w, m] : fds)
    for (int fd : {0, 1, 2})
      if (m.count(fd) && m.at(fd).rfind("pipe:", 0) == 0) own[m.at(fd)] = w;
  EXPECT_EQ(own.size(), 6u);
  for (const auto& [w, m] : fds)
    for (const auto& [fd, target] : m)
      if (fd > 2 && own.count(target) && own.at(target) != w)
        ADD_FAILURE() << "worker " << w << " holds fd " << fd << " = " << target << ", a std stream of worker "
                      << own.at(target);
}

// BUG (src/cli/cmd_study.cpp:105, run_run): the runner's lock file is opened without O_CLOEXEC, so
// every worker holds the flock too; a runner killed with SIGKILL keeps its database locked until its
// last worker has died (immediately with PR_SET_PDEATHSIG, but a worker that outlived it for any
// reason would make `motopt run` refuse the database). Enable when the lock is opened O_CLOEXEC.
TEST(CliRunWorkerTest, WorkersDoNotHoldTheRunnerLock) {
  const fs::path db = fresh_dir("fd_lock") / "k.sqlite";
  const auto fds = descriptors_of_two_workers(db);
  ASSERT_EQ(fds.size(), 2u);
  for (const auto& [w, m] : fds)
    for (const auto& [fd, target] : m) {
      EXPECT_NE(target, db.string() + ".lock") << "worker " << w << " fd " << fd;
      EXPECT_NE(target, db.string()) << "worker " << w << " fd " << fd;
    }
}

}  // namespace
}  // namespace motopt
