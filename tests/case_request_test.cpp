// src/study/case_request.cpp: the worker's request, and the reading of a finished worker into a
// result or a reason, whole and compacted (what an MPI rank sends rank 0 reads the same).
#include <gtest/gtest.h>

#include <signal.h>

#include <nlohmann/json.hpp>

#include "study/case_request.hpp"

namespace motopt::study {
namespace {

/// A wait status as waitpid gives it: exited with `code`, or killed by `sig`.
int exited(int code) { return (code & 0xff) << 8; }
int killed(int sig) { return sig & 0x7f; }

Study one_case_study() {
  Study s;
  s.file = "studies/x.toml";
  StudyCase c;
  c.grid = "g";
  c.index = 3;
  c.case_toml = "[robot]\nurdf = \"r.urdf\"\n";
  s.cases.push_back(c);
  return s;
}

TEST(CaseRequestTest, RequestHoldsTheCaseItsOriginThreadsAndTheWarmStartWhenGiven) {
  const Study s = one_case_study();
  const std::string cold = worker_request(s, s.cases[0], 2, std::nullopt);
  ASSERT_EQ(cold.back(), '\n');
  const auto j = nlohmann::json::parse(cold);
  EXPECT_EQ(j["case_toml"], s.cases[0].case_toml);
  EXPECT_EQ(j["origin"], "studies/x.toml [g #3]");
  EXPECT_EQ(j["threads"], 2);
  EXPECT_FALSE(j.contains("warm_start"));

  const solver::WarmStart ws{{1.0, 0.1 + 0.2}, {3.0}, {4.0}, {5.0, 6.0}};
  const auto w = nlohmann::json::parse(worker_request(s, s.cases[0], 1, ws));
  ASSERT_TRUE(w.contains("warm_start"));
  EXPECT_EQ(w["warm_start"]["x"].get<std::vector<double>>(), ws.x);  // bit for bit through the text
  EXPECT_EQ(w["warm_start"]["lambda"].get<std::vector<double>>(), ws.lambda);

  const auto t = nlohmann::json::parse(with_threads(worker_request(s, s.cases[0], 1, ws), 8));
  EXPECT_EQ(t["threads"], 8);
  EXPECT_EQ(t["warm_start"], w["warm_start"]);
  EXPECT_EQ(t["case_toml"], w["case_toml"]);
}

TEST(CaseRequestTest, AWorkerWithoutAResultLineFailedWhateverItsExitStatus) {
  WorkerOutcome w;
  w.wall = 1.5;
  w.err = "some noise\nmotopt worker: robot.urdf: no such file\n\n";
  w.wait_status = exited(0);  // MUMPS's Fortran STOP
  CaseOutcome o = read_outcome(w, 0);
  EXPECT_FALSE(o.result);
  EXPECT_EQ(o.failure, "worker exited with status 0 without a result: motopt worker: robot.urdf: no such file");

  w.wait_status = killed(SIGSEGV);
  w.err.clear();
  o = read_outcome(w, 0);
  EXPECT_EQ(o.failure, "worker killed by signal 11 (Segmentation fault)");

  w.timed_out = true;
  w.wait_status = killed(SIGKILL);
  w.wall = 12.0;
  o = read_outcome(w, 10.0);
  EXPECT_EQ(o.failure, "timeout after 12s (limit 10s)");
}

TEST(CaseRequestTest, AnUnreadableResultLineIsAFailureNamingIt) {
  WorkerOutcome w;
  w.out = std::string(kResultMarker) + "{not json\n";
  w.wait_status = exited(0);
  const CaseOutcome o = read_outcome(w, 0);
  EXPECT_FALSE(o.result);
  EXPECT_EQ(o.failure.rfind("unreadable result from the worker: ", 0), 0u) << o.failure;
  EXPECT_TRUE(has_result_line(w));
  w.out.pop_back();  // cut before its newline: not whole
  EXPECT_FALSE(has_result_line(w));
}

TEST(CaseRequestTest, ACompactedOutcomeReadsAsTheWholeOne) {
  const std::string line = std::string(kResultMarker) + "{\"status\": 1}\n";
  std::vector<WorkerOutcome> outcomes;
  for (const std::string& out : {std::string(), "MUMPS chatter\n" + line + "after\n", line, line.substr(0, line.size() - 1)})
    for (const std::string& err : {std::string(), std::string("a\nb\n\n"), std::string("one line without newline")})
      for (int status : {exited(0), exited(3), killed(SIGKILL)})
        for (bool timed_out : {false, true}) outcomes.push_back({7, out, err, status, timed_out, 2.25});
  for (const WorkerOutcome& w : outcomes) {
    SCOPED_TRACE("out '" + w.out + "' err '" + w.err + "' status " + std::to_string(w.wait_status));
    const WorkerOutcome c = compact(w);
    EXPECT_EQ(c.tag, 7);
    EXPECT_LE(c.out.size(), w.out.size());
    EXPECT_EQ(has_result_line(c), has_result_line(w));
    const CaseOutcome a = read_outcome(w, 1.0), b = read_outcome(c, 1.0);
    EXPECT_EQ(a.failure, b.failure);
    EXPECT_EQ(a.result.has_value(), b.result.has_value());
  }
}

TEST(CaseRequestTest, DurationsReadAsTheProgressLineShowsThem) {
  EXPECT_EQ(format_duration(1.234), "1.23s");
  EXPECT_EQ(format_duration(42.4), "42s");
  EXPECT_EQ(format_duration(187), "3m07s");
  EXPECT_EQ(format_duration(7500), "2h05m");
  EXPECT_EQ(format_duration(-1), "?");
  EXPECT_EQ(format_duration(NAN), "?");
}

}  // namespace
}  // namespace motopt::study
