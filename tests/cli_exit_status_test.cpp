// Exit statuses of `motopt` (README "Errors and exit statuses"): a case without a result, a case
// not solved to Ipopt's success under --strict, a stop by SIGTERM/SIGINT at any moment after start
// (exit 130 with nothing lost), usage on no or an unknown command, outputs that cannot be written.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "cli/commands.hpp"
#include "cli_util.hpp"
#include "model/stop_signal.hpp"

namespace motopt {
namespace {

namespace fs = std::filesystem;
using test::expect_one_line_error;
using test::run_motopt;
using test::RunResult;
using test::shell_quote;
using test::slurp;

fs::path fresh_dir(const std::string& tag) { return test::fresh_dir("exit_test_" + tag); }

/// Starts motopt ARGS (no shell), sends `sig` `delay` after its exec, and returns its raw wait
/// status; its stdout and stderr go to `log`.
int run_and_signal(const std::vector<std::string>& args, std::chrono::microseconds delay, int sig,
                   const std::string& log) {
  int exec_seen[2];
  if (::pipe2(exec_seen, O_CLOEXEC) != 0) return -1;
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(exec_seen[0]);
    if (::chdir(MOTOPT_SOURCE_DIR) != 0) ::_exit(125);
    const int null = ::open("/dev/null", O_RDWR);
    const int out = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(null, 0), ::dup2(out, 1), ::dup2(out, 2);
    std::vector<char*> argv{const_cast<char*>(MOTOPT_BINARY)};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(MOTOPT_BINARY, argv.data());
    ::_exit(127);
  }
  // The write end closes at the child's exec.
  ::close(exec_seen[1]);
  char byte;
  while (::read(exec_seen[0], &byte, 1) < 0 && errno == EINTR) {
  }
  ::close(exec_seen[0]);
  // The documented guarantee starts at motopt's first instruction, which holds the signals (the
  // kernel may take a moment to get there on a loaded machine): wait for it, then for `delay`.
  const unsigned long long stop_bits = (1ull << (SIGINT - 1)) | (1ull << (SIGTERM - 1));
  for (bool held = false; !held;) {
    std::ifstream status("/proc/" + std::to_string(pid) + "/status");
    unsigned long long blocked = 0, caught = 0;
    for (std::string line; std::getline(status, line);) {
      if (line.rfind("SigBlk:", 0) == 0) blocked = std::stoull(line.substr(7), nullptr, 16);
      if (line.rfind("SigCgt:", 0) == 0) caught = std::stoull(line.substr(7), nullptr, 16);
    }
    held = ((blocked | caught) & stop_bits) == stop_bits || !status.is_open();
    if (!held) std::this_thread::sleep_for(std::chrono::microseconds(20));
  }
  std::this_thread::sleep_for(delay);
  ::kill(pid, sig);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return status;
}

TEST(CliExitStatusTest, TheReadmeTableListsExactlyTheStatusesTheCodeUses) {
  EXPECT_EQ(test::readme_exit_statuses(), (std::set<int>{0, cli::kExitInternal, cli::kExitInput, cli::kExitCaseFailed,
                                                   cli::kExitNotOptimal, kExitStopped}));
}

const std::string kCoarse =
    " --set motion.npj=7 --set discretization.constraint_instants=7 --set discretization.integration_points=31";

TEST(CliExitStatusTest, NoOrUnknownCommandPrintsTheUsageAndExits2) {
  for (const std::string args : {"", "frobnicate", "solv studies/kick.toml"}) {
    SCOPED_TRACE(args);
    const RunResult r = run_motopt(args);
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_NE(r.err.find("Usage:"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("Subcommands:"), std::string::npos) << r.err;
    if (!args.empty()) {
      EXPECT_NE(r.err.find("unknown command '" + args.substr(0, args.find(' ')) + "'"), std::string::npos);
    }
  }
}

TEST(CliExitStatusTest, SolveNotOptimalExits0AndWithStrict4) {
  const fs::path dir = fresh_dir("strict");
  const std::string solve = "solve studies/kick.toml --quiet --set solver.max_iter=2" + kCoarse + " --out ";
  const RunResult plain = run_motopt(solve + shell_quote((dir / "a").string()));
  EXPECT_EQ(plain.exit_code, 0) << plain.err;
  EXPECT_NE(plain.err.find("Maximum_Iterations_Exceeded, not Optimal Solution Found"), std::string::npos) << plain.err;
  EXPECT_TRUE(fs::exists(dir / "a" / "result.json"));
  const RunResult strict = run_motopt(solve + shell_quote((dir / "b").string()) + " --strict");
  EXPECT_EQ(strict.exit_code, 4) << strict.err;
  EXPECT_TRUE(fs::exists(dir / "b" / "result.json"));  // the result is still written
}

TEST(CliExitStatusTest, RunWithStrictExits4WhenACaseIsNotOptimalAnd3WhenOneFailed) {
  const fs::path dir = fresh_dir("run_strict");
  const std::string db = shell_quote((dir / "r.sqlite").string());
  const std::string study = (dir / "s.toml").string();
  std::ofstream(study) << "name = \"s\"\nbase = \"" MOTOPT_SOURCE_DIR "/studies/kick.toml\"\n"
                       << "set = { \"motion.npj\" = 7, \"discretization.constraint_instants\" = 7, "
                          "\"discretization.integration_points\" = 31, \"solver.max_iter\" = 2 }\n";
  const RunResult plain = run_motopt("run " + shell_quote(study) + " --jobs 1 --quiet --db " + db);
  EXPECT_EQ(plain.exit_code, 0) << plain.err;
  EXPECT_NE(plain.err.find("1 case(s) of the study ended without Optimal Solution Found"), std::string::npos) << plain.err;
  const RunResult strict = run_motopt("run " + shell_quote(study) + " --jobs 1 --quiet --strict --db " + db);
  EXPECT_EQ(strict.exit_code, 4) << strict.err;  // the case done earlier counts: the study is judged whole
  // A case that fails (here: killed by the timeout) has no result: exit 3, with or without --strict.
  const RunResult failed = run_motopt("run " + shell_quote(study) + " --jobs 1 --quiet --timeout 0.001 --db " +
                                      shell_quote((dir / "f.sqlite").string()));
  EXPECT_EQ(failed.exit_code, 3) << failed.err;
}

/// SIGTERM and SIGINT from the first milliseconds on end every command with 130, and a stopped
/// run loses nothing: the same command then finishes the study. The study has more coarse kicks
/// (about 0.3 s each) than the 14 stops can finish, so each stop finds the run still at work.
TEST(CliExitStatusTest, AStopAtAnyMomentExits130AndTheRunResumes) {
  const fs::path dir = fresh_dir("stop");
  const std::string db = (dir / "r.sqlite").string();
  const std::string study = (dir / "s.toml").string();
  constexpr int kCases = 12;
  std::ofstream(study) << "name = \"s\"\nbase = \"" MOTOPT_SOURCE_DIR "/studies/kick.toml\"\n"
                       << "set = { \"motion.npj\" = 7, \"discretization.constraint_instants\" = 7, "
                          "\"discretization.integration_points\" = 31 }\n"
                       << "[[grid]]\nname = \"cr\"\n[grid.axes]\n\"friction.cr\" = { linspace = [20.0, 75.0, " << kCases
                       << "] }\n";
  const std::vector<std::string> run = {"run", study, "--jobs", "1", "--quiet", "--db", db};
  const std::vector<std::string> solve = {"solve", "studies/kick.toml", "--quiet", "--out", (dir / "solve").string()};
  for (const int ms : {0, 1, 3, 10, 30, 100, 400}) {
    for (const int sig : {SIGTERM, SIGINT}) {
      SCOPED_TRACE("signal " + std::to_string(sig) + " after " + std::to_string(ms) + " ms");
      const std::string log = (dir / "log").string();
      const int st_run = run_and_signal(run, std::chrono::milliseconds(ms), sig, log);
      EXPECT_TRUE(WIFEXITED(st_run) && WEXITSTATUS(st_run) == 130) << "run: wait status " << st_run << "\n" << slurp(log);
      const int st_solve = run_and_signal(solve, std::chrono::milliseconds(ms), sig, log);
      EXPECT_TRUE(WIFEXITED(st_solve) && WEXITSTATUS(st_solve) == 130) << "solve: wait status " << st_solve << "\n"
                                                                        << slurp(log);
      EXPECT_FALSE(fs::exists(dir / "solve" / "result.json"));  // a stopped solve writes nothing
    }
  }
  // Nothing was lost: the database (if the runner got as far as creating it) is whole, and the
  // same command solves the rest.
  const RunResult resume = run_motopt("run " + shell_quote(study) + " --jobs 2 --quiet --db " + shell_quote(db));
  EXPECT_EQ(resume.exit_code, 0) << resume.err;
  EXPECT_NE(resume.out.find("failed 0, interrupted 0"), std::string::npos) << resume.out;
  const RunResult done = run_motopt("query " + shell_quote(db) + " \"SELECT count(*) FROM cases WHERE status = 'done'\" --format csv");
  EXPECT_EQ(done.out, "count(*)\n" + std::to_string(kCases) + "\n");
}

TEST(CliExitStatusTest, OutputsThatCannotBeWrittenAreInputErrorsNamingThePath) {
  const fs::path dir = fresh_dir("outputs");
  const std::string file = (dir / "a_file").string();
  std::ofstream(file) << "x";
  expect_one_line_error(run_motopt("solve studies/kick.toml --quiet --out " + shell_quote(file + "/sub")), "--out " + file + "/sub");
  expect_one_line_error(run_motopt("solve studies/kick.toml --quiet --rate 1e9"), "--rate");
  // Standard output on a full disk: the table was lost, so no success.
  for (const std::string cmd : {"plan studies/knee.toml", "dynamics --robot robots/hrp2.urdf --state tests/data/hrp2_half_sitting_state.json"}) {
    const std::string err = (dir / "err").string();
    const int status = std::system(("cd " + shell_quote(MOTOPT_SOURCE_DIR) + " && " + shell_quote(MOTOPT_BINARY) + " " +
                                    cmd + " >/dev/full 2>" + shell_quote(err))
                                       .c_str());
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 2) << cmd << ": wait status " << status;
    EXPECT_NE(slurp(err).find("standard output: writing failed"), std::string::npos) << slurp(err);
  }
  expect_one_line_error(run_motopt("solve studies/kick.toml --quiet --rate nan"), "--rate");
  expect_one_line_error(run_motopt("solve studies/kick.toml --quiet --rate 0"), "--rate");
}

TEST(CliExitStatusTest, DynamicsOfARobotWithoutJointsGivesTheDocumentedKeys) {
  const fs::path dir = fresh_dir("zero");
  const std::string state = (dir / "s.json").string();
  std::ofstream(state) << "{}";
  const RunResult r = run_motopt("dynamics --robot tests/data/zero_dof.urdf --state " + shell_quote(state));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j.at("robot"), "zero_dof");
  EXPECT_TRUE(j.at("tau_rigid").is_object() && j.at("tau_rigid").empty());
  EXPECT_TRUE(j.at("tau").is_object() && j.at("tau").empty());
  // The base wrench is the link's weight: f_z = m g, and the moment of it about the origin.
  EXPECT_NEAR(j.at("base_wrench").at("force")[2].get<double>(), 2.0 * 9.81, 0.05);
  EXPECT_NEAR(j.at("base_wrench").at("moment")[0].get<double>(), 0.0, 1e-12);
}

TEST(CliExitStatusTest, StateValuesBeyondTheDocumentedBoundsOrGivenTwiceAreRefused) {
  const fs::path dir = fresh_dir("state");
  const std::vector<std::pair<std::string, std::string>> states = {
      {R"({"qd": {"RLEG_JOINT0": 1e200}})", "qd.RLEG_JOINT0"},
      {R"({"q": {"RLEG_JOINT0": -2e3}})", "q.RLEG_JOINT0"},
      {R"({"qdd": {"RLEG_JOINT0": 1e7}})", "qdd.RLEG_JOINT0"},
      {R"({"qd": {"RLEG_JOINT0": 1e400}})", "number overflow"},
      {R"({"q": {"RLEG_JOINT0": 0.1}, "q": {}})", "'q' is given twice"},
      {R"({"q": {"RLEG_JOINT0": 0.1, "RLEG_JOINT0": 0.2}})", "'RLEG_JOINT0' is given twice"}};
  int k = 0;
  for (const auto& [text, key] : states) {
    SCOPED_TRACE(text);
    const std::string path = (dir / ("s" + std::to_string(k++) + ".json")).string();
    std::ofstream(path) << text;
    const RunResult r = run_motopt("dynamics --robot robots/hrp2.urdf --root RLEG_LINK5 --state " + shell_quote(path));
    expect_one_line_error(r, path);
    EXPECT_NE(r.err.find(key), std::string::npos) << r.err;
  }
}

}  // namespace
}  // namespace motopt
