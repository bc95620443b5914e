#include "study/executor.hpp"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>

#include "model/clock.hpp"
#include "model/stop_signal.hpp"
#include "study/case_request.hpp"

namespace motopt::study {
namespace {

/// Index of the finished case of `c`'s grid nearest to it in the design's scaled space (Euclidean;
/// the first in study order among equals).
std::optional<int> nearest_finished(const Study& s, const StudyCase& c, const std::set<std::string>& finished) {
  std::optional<int> best;
  double best_d = 0;
  for (size_t i = 0; i < s.cases.size(); ++i) {
    const StudyCase& o = s.cases[i];
    if (o.grid != c.grid || o.hash == c.hash || !finished.count(o.hash)) continue;
    double d = 0;
    for (size_t a = 0; a < c.position.size() && a < o.position.size(); ++a)
      d += (c.position[a] - o.position[a]) * (c.position[a] - o.position[a]);
    if (!best || d < best_d) best = static_cast<int>(i), best_d = d;
  }
  return best;
}

}  // namespace

CaseQueue::CaseQueue(const Study& study, const std::vector<int>& todo, const std::vector<std::string>& finished_hashes,
                     const RunOptions& options, ResultSink& sink)
    : study_(study), todo_(todo), finished_(finished_hashes.begin(), finished_hashes.end()), options_(options), sink_(sink) {}

Handout CaseQueue::next() {
  const double t0 = steady_seconds();
  const int idx = todo_.at(next_++);
  const StudyCase& c = study_.cases[idx];
  std::optional<solver::WarmStart> warm;
  std::string warm_from;
  if (options_.warm_start) {
    if (auto n = nearest_finished(study_, c, finished_)) {
      if ((warm = sink_.warm_start(study_.cases[*n].hash))) warm_from = study_.cases[*n].hash;
    }
  }
  Handout h{idx, worker_request(study_, c, options_.threads_per_job, warm)};
  warm_from_[idx] = warm_from;
  sink_.started(c);
  ++costs_.handouts;
  costs_.handout_seconds += steady_seconds() - t0;
  return h;
}

void CaseQueue::record(int case_index, const WorkerOutcome& w) {
  const StudyCase& c = study_.cases.at(case_index);
  const double t0 = steady_seconds();
  const CaseOutcome o = read_outcome(w, options_.case_timeout);
  const double t1 = steady_seconds();
  if (o.result) {
    sink_.finished(c, *o.result, warm_from_[case_index], w.wall);
    finished_.insert(c.hash);
    ++summary_.done;
  } else {
    sink_.failed(c, o.failure, w.wall);
    ++summary_.failed;
  }
  warm_from_.erase(case_index);
  ++costs_.results;
  costs_.read_seconds += t1 - t0;
  costs_.sink_seconds += steady_seconds() - t1;
}

void CaseQueue::record_ended(int case_index, const WorkerOutcome& w) {
  const bool asked_to_stop = !w.timed_out && WIFSIGNALED(w.wait_status) &&
                             (WTERMSIG(w.wait_status) == SIGTERM || WTERMSIG(w.wait_status) == SIGINT);
  if (asked_to_stop || stop_signal()) record_stopped(case_index, w);
  else record(case_index, w);
}

void CaseQueue::record_stopped(int case_index, const WorkerOutcome& w) {
  // A worker that had already sent its result keeps it: a finished solve is never lost.
  if (has_result_line(w)) record(case_index, w);
  else interrupted(case_index);
}

void CaseQueue::interrupted(int case_index) {
  sink_.interrupted(study_.cases.at(case_index));
  warm_from_.erase(case_index);
  ++summary_.interrupted;
}

ProgressLine::ProgressLine(bool enabled) : enabled_(enabled), tty_(isatty(2)), t0_(steady_seconds()) {}

void ProgressLine::update(const CaseQueue& queue, int running, bool force) {
  if (!enabled_) return;
  const double t = steady_seconds();
  if (!force && t - last_ < (tty_ ? 0.5 : 10.0)) return;
  last_ = t;
  const RunSummary& s = queue.summary();
  const int completed = s.done + s.failed;
  const double rate = completed > 0 ? completed / ((t - t0_) / 60.0) : 0.0;
  const int left = queue.left();
  const double eta = rate > 0 ? left / rate * 60.0 : NAN;
  std::fprintf(stderr, "%s[run] done %d | failed %d | running %d | left %d | %.1f cases/min | ETA %s%s",
               tty_ ? "\r" : "", s.done, s.failed, running, left, rate, format_duration(eta).c_str(), tty_ ? "   " : "\n");
  std::fflush(stderr);
}

void ProgressLine::finish() {
  if (enabled_ && tty_) std::fprintf(stderr, "\n");
}

}  // namespace motopt::study
