// `motopt run --mpi` (src/study/executors/mpi.cpp) under mpirun on studies/ci-small.toml (4
// coarse kicks): three ranks give the rows of a local run bit for bit; a rank other than 0 killed
// with SIGKILL ends the job, leaves no process behind, and the same command resumes to those rows;
// SIGTERM to mpirun or to rank 0 stops every rank cleanly. Skipped when mpirun is missing or
// motopt was built without MPI (then `--mpi` must say so).
//
// Every process of a run (mpirun, the ranks, their workers) carries MOTOPT_TEST_TAG=<tag> in its
// environment, so the test finds them all, orphans included, whatever their parent became.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cli_util.hpp"

namespace motopt {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using test::slurp;

const std::string kSource = MOTOPT_SOURCE_DIR;
const std::string kBinary = MOTOPT_BINARY;
const std::string kStudy = "studies/ci-small.toml";  // 4 cases
// 12 cases: more than finish between a run's first done case and a kill that follows it.
const std::string kKilledStudy = "tests/data/studies/ci-twelve.toml";
constexpr double kTimeout = 120.0;                    // s, for anything we wait for
constexpr double kGoneTimeout = 5.0;                  // s, for every process of a run to end

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
void nap() { std::this_thread::sleep_for(std::chrono::milliseconds(20)); }
bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

void timing(const std::string& what, double seconds) {
  std::printf("[ timing ] %-58s %6.2f s\n", what.c_str(), seconds);
  std::fflush(stdout);
}

bool have_mpirun() { return std::system("command -v mpirun >/dev/null 2>&1") == 0; }

#ifdef MOTOPT_HAVE_MPI
constexpr bool kBuiltWithMpi = true;
#else
constexpr bool kBuiltWithMpi = false;
#endif

#define SKIP_WITHOUT_MPI()                                                                    \
  do {                                                                                        \
    if (!kBuiltWithMpi) GTEST_SKIP() << "motopt was built without MPI";                       \
    if (!have_mpirun()) GTEST_SKIP() << "no mpirun on PATH (setup.sh installs openmpi-bin)"; \
  } while (0)

/// This test process's folder for databases and outputs, removed at exit when every test passed.
const fs::path& temp_root() {
  static const fs::path p = fs::path(::testing::TempDir()) / ("motopt_cli_mpi_test_" + std::to_string(::getpid()));
  return p;
}
class TempRoot : public ::testing::Environment {
 public:
  void TearDown() override {
    if (::testing::UnitTest::GetInstance()->Passed()) fs::remove_all(temp_root());
  }
};
[[maybe_unused]] ::testing::Environment* const kTempRoot = ::testing::AddGlobalTestEnvironment(new TempRoot);

fs::path fresh_dir(const std::string& tag) {
  const fs::path d = temp_root() / tag;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// ---------------------------------------------------------------------------------------------
// processes

/// A live (not zombie) process carrying the tag, with its MPI rank (-1: none, i.e. mpirun).
struct Tagged {
  pid_t pid = 0, ppid = 0;
  int rank = -1;
  bool worker = false;  // `motopt worker`
};

std::vector<Tagged> tagged(const std::string& tag) {
  std::vector<Tagged> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator("/proc", ec)) {
    const std::string name = e.path().filename().string();
    if (name.empty() || name.find_first_not_of("0123456789") != std::string::npos) continue;
    const std::string env = slurp(e.path().string() + "/environ");
    std::map<std::string, std::string> vars;
    for (size_t at = 0; at < env.size();) {
      const size_t end = env.find('\0', at);
      const std::string kv = env.substr(at, end == std::string::npos ? std::string::npos : end - at);
      if (const auto eq = kv.find('='); eq != std::string::npos) vars[kv.substr(0, eq)] = kv.substr(eq + 1);
      if (end == std::string::npos) break;
      at = end + 1;
    }
    if (vars["MOTOPT_TEST_TAG"] != tag) continue;
    const std::string stat = slurp(e.path().string() + "/stat");
    const auto rp = stat.rfind(')');
    if (rp == std::string::npos) continue;
    std::istringstream in(stat.substr(rp + 1));
    char state = '?';
    Tagged t;
    in >> state >> t.ppid;
    if (state == 'Z' || state == 'X') continue;
    t.pid = std::stoi(name);
    t.rank = vars.count("OMPI_COMM_WORLD_RANK") ? std::stoi(vars["OMPI_COMM_WORLD_RANK"]) : -1;
    const std::string cmd = slurp(e.path().string() + "/cmdline");
    t.worker = contains(cmd, std::string("\0worker", 7));
    out.push_back(t);
  }
  return out;
}

/// Waits until no process of the tag is alive; returns those left after `timeout` s.
std::vector<Tagged> wait_gone(const std::string& tag, double timeout) {
  const auto t0 = Clock::now();
  std::vector<Tagged> live = tagged(tag);
  while (!live.empty() && seconds_since(t0) < timeout) {
    nap();
    live = tagged(tag);
  }
  return live;
}

/// `mpirun --oversubscribe --allow-run-as-root -n RANKS motopt ARGS` in the background, from the
/// source folder, its own process group, stdout and stderr to files, every process tagged. The
/// destructor kills whatever of it is left.
class MpiRun {
 public:
  MpiRun(int ranks, const std::vector<std::string>& args, const std::string& tag) : tag_(tag) {
    const fs::path dir = fresh_dir("out_" + tag);
    out_ = dir / "out";
    err_ = dir / "err";
    std::vector<std::string> argv = {"mpirun", "--oversubscribe", "--allow-run-as-root", "-n", std::to_string(ranks), kBinary};
    argv.insert(argv.end(), args.begin(), args.end());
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
      ::setenv("MOTOPT_TEST_TAG", tag_.c_str(), 1);
      std::vector<char*> cargv;
      for (auto& a : argv) cargv.push_back(a.data());
      cargv.push_back(nullptr);
      ::execvp("mpirun", cargv.data());
      ::_exit(127);
    }
    if (pid_ > 0) ::setpgid(pid_, pid_);
  }
  ~MpiRun() {
    if (pid_ > 0 && !status_) {
      ::kill(pid_, SIGKILL);
      int st = 0;
      ::waitpid(pid_, &st, 0);
    }
    for (const Tagged& t : tagged(tag_)) ::kill(t.pid, SIGKILL);
  }
  MpiRun(const MpiRun&) = delete;
  MpiRun& operator=(const MpiRun&) = delete;

  pid_t pid() const { return pid_; }
  /// mpirun's wait status once it ended, waiting at most `timeout` s; meanwhile notes which
  /// ranks were seen running a worker.
  std::optional<int> wait(double timeout) {
    const auto t0 = Clock::now();
    while (!status_ && pid_ > 0) {
      int st = 0;
      const pid_t r = ::waitpid(pid_, &st, WNOHANG);
      if (r == pid_) {
        status_ = st;
        wall_ = seconds_since(started_);
        break;
      }
      if (r < 0 || seconds_since(t0) > timeout) break;
      look();
      nap();
    }
    return status_;
  }
  /// The pid of rank `r` (a child of mpirun: a rank's child that has not yet exec'd its worker
  /// looks like the rank otherwise).
  std::optional<pid_t> rank_pid(int r) {
    for (const Tagged& t : tagged(tag_))
      if (t.ppid == pid_ && t.rank == r) return t.pid;
    return std::nullopt;
  }
  /// Notes the ranks running a worker now; returns the live processes.
  std::vector<Tagged> look() {
    const std::vector<Tagged> now = tagged(tag_);
    std::map<pid_t, int> rank_of;
    for (const Tagged& t : now)
      if (t.ppid == pid_) rank_of[t.pid] = t.rank;
    for (const Tagged& t : now)
      if (t.worker && rank_of.count(t.ppid)) ranks_with_workers_.insert(rank_of[t.ppid]);
    return now;
  }
  const std::set<int>& ranks_with_workers() const { return ranks_with_workers_; }
  double wall() const { return wall_; }
  std::string out() const { return slurp(out_); }
  std::string err() const { return slurp(err_); }
  const std::string& tag() const { return tag_; }

 private:
  std::string tag_;
  pid_t pid_ = -1;
  std::optional<int> status_;
  fs::path out_, err_;
  Clock::time_point started_;
  double wall_ = 0;
  std::set<int> ranks_with_workers_;
};

std::string unique_tag(const std::string& what) { return what + "_" + std::to_string(::getpid()); }

std::string exit_text(int st) {
  if (WIFEXITED(st)) return "exit " + std::to_string(WEXITSTATUS(st));
  if (WIFSIGNALED(st)) return "signal " + std::to_string(WTERMSIG(st));
  return "status " + std::to_string(st);
}

// ---------------------------------------------------------------------------------------------
// databases

/// Every case of a database by hash: status, reason, Ipopt status, energy (%a, bit exact),
/// iterations, x (as stored); nullopt when it cannot be read.
using Rows = std::map<std::string, std::vector<std::string>>;

std::optional<Rows> rows(const fs::path& db, std::string* error = nullptr) {
  sqlite3* h = nullptr;
  if (sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    if (error) *error = h ? sqlite3_errmsg(h) : "cannot open";
    sqlite3_close(h);
    return std::nullopt;
  }
  sqlite3_busy_timeout(h, 5000);
  const char* sql =
      "SELECT c.hash, c.status, c.reason, r.ipopt_status, r.energy, r.iterations, t.x FROM cases c "
      "LEFT JOIN results r ON r.case_id = c.id LEFT JOIN trajectories t ON t.case_id = c.id ORDER BY c.hash";
  sqlite3_stmt* st = nullptr;
  Rows out;
  bool ok = sqlite3_prepare_v2(h, sql, -1, &st, nullptr) == SQLITE_OK;
  int rc = SQLITE_ROW;
  while (ok && (rc = sqlite3_step(st)) == SQLITE_ROW) {
    std::vector<std::string> r;
    for (int c = 1; c < sqlite3_column_count(st); ++c) {
      if (sqlite3_column_type(st, c) == SQLITE_NULL) r.push_back("NULL");
      else if (sqlite3_column_type(st, c) == SQLITE_FLOAT) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "%a", sqlite3_column_double(st, c));
        r.push_back(buf);
      } else {
        const auto* t = reinterpret_cast<const char*>(sqlite3_column_text(st, c));
        r.push_back(std::string(t, static_cast<size_t>(sqlite3_column_bytes(st, c))));
      }
    }
    out[reinterpret_cast<const char*>(sqlite3_column_text(st, 0))] = r;
  }
  ok = ok && rc == SQLITE_DONE;
  if (!ok && error) *error = sqlite3_errmsg(h);
  sqlite3_finalize(st);
  sqlite3_close(h);
  if (!ok) return std::nullopt;
  return out;
}

long long count(const fs::path& db, const std::string& status) {
  if (!fs::exists(db.string() + "-wal") && !fs::exists(db)) return -1;
  const auto r = rows(db);
  if (!r) return -1;
  long long n = 0;
  for (const auto& [hash, row] : *r) n += row[0] == status;
  return n;
}

/// Waits until `db` has at least one done case; false on timeout or when the run ended first.
bool wait_first_done(MpiRun& run, const fs::path& db) {
  const auto t0 = Clock::now();
  while (seconds_since(t0) < kTimeout) {
    // Not before the runner switched the file to WAL (a reader then could make it fail).
    if (fs::exists(db.string() + "-wal") && count(db, "done") >= 1) return true;
    if (run.wait(0)) return false;
    run.look();
    nap();
  }
  return false;
}

/// The local reference: the study with two workers (the same results as one, tested elsewhere).
const Rows& local_rows(const std::string& study) {
  static std::map<std::string, Rows> by_study;
  if (auto it = by_study.find(study); it != by_study.end()) return it->second;
  const fs::path db = fresh_dir("local_" + std::to_string(by_study.size())) / "local.sqlite";
  const test::RunResult run = test::run_motopt("run " + study + " --jobs 2 --db " + test::shell_quote(db.string()) + " --quiet");
  timing("local run " + study + " --jobs 2 (the reference)", run.wall);
  EXPECT_EQ(run.exit_code, 0) << run.err;
  return by_study[study] = rows(db).value_or(Rows{});
}

/// The rows are the local run's: every case (`cases` of them) done, the same Ipopt status,
/// energy, iterations, x.
void expect_local_rows(const fs::path& db, const std::string& study = kStudy, size_t cases = 4) {
  const Rows& ref = local_rows(study);
  ASSERT_EQ(ref.size(), cases);
  std::string error;
  const auto got = rows(db, &error);
  ASSERT_TRUE(got) << db << ": " << error;
  ASSERT_EQ(got->size(), cases);
  for (const auto& [hash, row] : ref) {
    SCOPED_TRACE("case " + hash);
    ASSERT_EQ(got->count(hash), 1u);
    EXPECT_EQ(row[0], "done");
    EXPECT_EQ(got->at(hash), row);  // status, reason, ipopt_status, energy, iterations, x
  }
}

std::vector<std::string> run_args(const fs::path& db, const std::string& study = kStudy) {
  return {"run", study, "--mpi", "--jobs", "1", "--db", db.string(), "--quiet"};
}

// ---------------------------------------------------------------------------------------------

TEST(CliMpiTest, ThreeRanksGiveTheRowsOfALocalRunBitForBit) {
  SKIP_WITHOUT_MPI();
  const fs::path db = fresh_dir("three") / "mpi.sqlite";
  MpiRun run(3, run_args(db), unique_tag("three"));
  const auto st = run.wait(kTimeout);
  ASSERT_TRUE(st) << "mpirun still running after " << kTimeout << " s";
  timing("mpirun -n 3 run ci-small --mpi --jobs 1", run.wall());
  ASSERT_TRUE(WIFEXITED(*st) && WEXITSTATUS(*st) == 0) << exit_text(*st) << "\n" << run.err();
  EXPECT_TRUE(contains(run.out(), "solved 4, failed 0, interrupted 0, already done 0")) << run.out();
  EXPECT_TRUE(contains(run.err(), "MPI: 3 ranks on 1 node(s), 3 worker processes in all")) << run.err();
  // Every rank solved, rank 0 included.
  EXPECT_EQ(run.ranks_with_workers(), (std::set<int>{0, 1, 2}));
  EXPECT_TRUE(wait_gone(run.tag(), kGoneTimeout).empty()) << "a rank or worker outlived mpirun";
  expect_local_rows(db);
  EXPECT_EQ(count(db, "done"), 4);
}

TEST(CliMpiTest, ARankKilledWithSigkillEndsTheJobAndTheSameCommandResumesToTheLocalRows) {
  SKIP_WITHOUT_MPI();
  const fs::path db = fresh_dir("killed") / "mpi.sqlite";
  long long done_at_kill = -1;
  {
    MpiRun run(3, run_args(db, kKilledStudy), unique_tag("killed"));
    ASSERT_TRUE(wait_first_done(run, db)) << run.err();
    const std::optional<pid_t> rank1 = run.rank_pid(1);
    ASSERT_TRUE(rank1) << "rank 1 not found";
    ASSERT_EQ(::kill(*rank1, SIGKILL), 0);
    const auto st = run.wait(kTimeout);
    ASSERT_TRUE(st) << "mpirun still running " << kTimeout << " s after rank 1 was killed";
    timing("mpirun -n 3 run ci-twelve --mpi until rank 1 is killed", run.wall());
    EXPECT_FALSE(WIFEXITED(*st) && WEXITSTATUS(*st) == 0) << exit_text(*st);
    const auto left = wait_gone(run.tag(), kGoneTimeout);
    EXPECT_TRUE(left.empty()) << left.size() << " process(es) of the job alive " << kGoneTimeout
                              << " s after mpirun ended, e.g. pid " << left.front().pid
                              << (left.front().worker ? " (a worker)" : " (a rank)");
    done_at_kill = count(db, "done");
  }
  EXPECT_GE(done_at_kill, 1);
  EXPECT_LT(done_at_kill, 12);
  // Whatever was done has its result; nothing half written.
  const auto after = rows(db);
  ASSERT_TRUE(after);
  for (const auto& [hash, row] : *after) EXPECT_EQ(row[0] == "done", row[2] != "NULL") << hash;

  MpiRun resume(3, run_args(db, kKilledStudy), unique_tag("resumed"));
  const auto st = resume.wait(kTimeout);
  ASSERT_TRUE(st);
  timing("the same command again (resume)", resume.wall());
  ASSERT_TRUE(WIFEXITED(*st) && WEXITSTATUS(*st) == 0) << exit_text(*st) << "\n" << resume.err();
  EXPECT_TRUE(contains(resume.out(), "already done " + std::to_string(done_at_kill))) << resume.out();
  EXPECT_TRUE(wait_gone(resume.tag(), kGoneTimeout).empty());
  expect_local_rows(db, kKilledStudy, 12);
}

TEST(CliMpiTest, SigtermToMpirunStopsEveryRankAndTheSameCommandResumes) {
  SKIP_WITHOUT_MPI();
  const fs::path db = fresh_dir("sigterm") / "mpi.sqlite";
  {
    MpiRun run(3, run_args(db), unique_tag("sigterm"));
    ASSERT_TRUE(wait_first_done(run, db)) << run.err();
    ASSERT_EQ(::kill(run.pid(), SIGTERM), 0);
    const auto st = run.wait(kTimeout);
    ASSERT_TRUE(st) << "mpirun still running " << kTimeout << " s after SIGTERM";
    timing("mpirun -n 3 run ci-small --mpi until SIGTERM to mpirun", run.wall());
    // OpenMPI's mpirun forwards SIGTERM to the ranks and exits 1 (README "Sweeps over MPI").
    EXPECT_TRUE(WIFEXITED(*st) && WEXITSTATUS(*st) == 1) << exit_text(*st) << "\n" << run.err();
    EXPECT_TRUE(wait_gone(run.tag(), kGoneTimeout).empty()) << "a rank or worker outlived mpirun";
  }
  const long long done = count(db, "done");
  EXPECT_GE(done, 1);
  EXPECT_EQ(count(db, "failed"), 0);
  MpiRun resume(3, run_args(db), unique_tag("sigterm_resumed"));
  const auto st = resume.wait(kTimeout);
  ASSERT_TRUE(st);
  timing("the same command again (resume)", resume.wall());
  ASSERT_TRUE(WIFEXITED(*st) && WEXITSTATUS(*st) == 0) << exit_text(*st) << "\n" << resume.err();
  EXPECT_TRUE(contains(resume.out(), "already done " + std::to_string(done))) << resume.out();
  EXPECT_EQ(count(db, "done"), 4);
}

TEST(CliMpiTest, SigtermToRankZeroStopsEveryRankWithStatus130) {
  SKIP_WITHOUT_MPI();
  const fs::path db = fresh_dir("sigterm_rank0") / "mpi.sqlite";
  MpiRun run(3, run_args(db), unique_tag("sigterm_rank0"));
  ASSERT_TRUE(wait_first_done(run, db)) << run.err();
  const std::optional<pid_t> rank0 = run.rank_pid(0);
  ASSERT_TRUE(rank0) << "rank 0 not found";
  ASSERT_EQ(::kill(*rank0, SIGTERM), 0);
  const auto st = run.wait(kTimeout);
  ASSERT_TRUE(st) << "mpirun still running " << kTimeout << " s after SIGTERM to rank 0";
  timing("mpirun -n 3 run ci-small --mpi until SIGTERM to rank 0", run.wall());
  EXPECT_TRUE(WIFEXITED(*st) && WEXITSTATUS(*st) == 130) << exit_text(*st) << "\n" << run.err();
  EXPECT_TRUE(contains(run.out(), "interrupted")) << run.out();
  EXPECT_TRUE(contains(run.err(), "stopped by a signal; run the same command again to resume")) << run.err();
  EXPECT_TRUE(wait_gone(run.tag(), kGoneTimeout).empty()) << "a rank or worker outlived mpirun";
  // Every rank's running case went back to pending: none left running, none lost.
  EXPECT_EQ(count(db, "running"), 0);
  EXPECT_EQ(count(db, "done") + count(db, "pending"), 4);
}

TEST(CliMpiTest, WithoutMpirunIsAJobOfOneRankOrSaysItWasBuiltWithoutMpi) {
  const fs::path db = fresh_dir("single") / "single.sqlite";
  const test::RunResult r = test::run_motopt("run tests/data/studies/ci-two.toml --mpi --jobs 1 --db " +
                                             test::shell_quote(db.string()) + " --quiet");
  if (!kBuiltWithMpi) {
    test::expect_one_line_error(r, "motopt was built without MPI (install libopenmpi-dev and rebuild)");
    EXPECT_FALSE(fs::exists(db));
    return;
  }
  timing("run ci-two --mpi without mpirun", r.wall);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(contains(r.out, "solved 2, failed 0")) << r.out;
  EXPECT_TRUE(contains(r.err, "on rank 0 of 1 MPI rank(s)")) << r.err;
}

}  // namespace
}  // namespace motopt
