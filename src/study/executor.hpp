#pragma once
// Executors run the cases of a study and report them to a ResultSink: the local one with a pool
// of worker processes on this machine (executors/local.cpp), the MPI one with such a pool on
// every rank of an MPI job (executors/mpi.cpp). What every executor shares on the process that
// owns the sink is here: the queue of cases (warm starts, the sink's bookkeeping, the summary)
// and the progress line.
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "solver/solve.hpp"
#include "study/study.hpp"
#include "study/worker_pool.hpp"

namespace motopt::study {

/// Most worker processes a runner starts at once: one per core of a large node.
inline constexpr int kMaxJobs = 256;

struct RunOptions {
  std::string worker_executable;   // the motopt binary (normally /proc/self/exe)
  int jobs = 1;                    // worker processes at once (per node, for MPI)
  int threads_per_job = 1;         // OpenMP threads inside each solve (jobs × threads ≤ cores)
  double case_timeout = 0.0;       // wall-clock seconds per case; 0 = none
  bool warm_start = false;         // start from the nearest finished neighbour in the grid
  bool progress = true;            // progress line on stderr
};

/// What the runner reports to whoever stores results (the CLI wires it to the database).
class ResultSink {
 public:
  virtual ~ResultSink() = default;
  virtual void started(const StudyCase& c) = 0;
  virtual void finished(const StudyCase& c, const solver::SolveResult& r, const std::string& warm_start_from,
                        double wall) = 0;
  virtual void failed(const StudyCase& c, const std::string& reason, double wall) = 0;
  /// A case that was running when the run was interrupted: back to pending.
  virtual void interrupted(const StudyCase& c) = 0;
  /// The stored optimum of a finished case, for warm starts.
  virtual std::optional<solver::WarmStart> warm_start(const std::string& hash) = 0;
};

struct RunSummary {
  int done = 0, failed = 0, interrupted = 0;
  bool stopped_by_signal = false;
  double wall = 0.0;
};

class Executor {
 public:
  virtual ~Executor() = default;
  /// Solves study.cases[i] for i in `todo`; `finished_hashes` lists cases already done (warm-start
  /// candidates). Stops launching on SIGINT/SIGTERM, ends the running workers and reports them as
  /// interrupted. Throws std::runtime_error when a worker cannot be started.
  virtual RunSummary run(const Study& study, const std::vector<int>& todo,
                         const std::vector<std::string>& finished_hashes, ResultSink& sink) = 0;
};

/// Worker processes on this machine, `options.jobs` at once.
std::unique_ptr<Executor> local_executor(const RunOptions& options);

/// A case handed out: which one, and the request its worker reads.
struct Handout {
  int case_index = -1;
  std::string request;
};

/// The cases of one run in study order, and what becomes of each, on the process that owns the
/// sink. Every executor hands cases out and records them through this, so they all record alike.
class CaseQueue {
 public:
  CaseQueue(const Study& study, const std::vector<int>& todo, const std::vector<std::string>& finished_hashes,
            const RunOptions& options, ResultSink& sink);

  bool empty() const { return next_ >= todo_.size(); }
  /// The next case, started in the sink, with its request (the nearest finished neighbour's
  /// optimum as warm start when the options ask for one and it has one).
  Handout next();
  /// A worker of the case ended: its result or its failure recorded.
  void record(int case_index, const WorkerOutcome& w);
  /// A worker of the case ended on its own, as far as the executor knows: record(), except for
  /// one killed by SIGTERM or SIGINT from outside, or seen once a stop was asked, which was
  /// stopped (record_stopped): mpirun signals each rank's whole process group, workers included.
  void record_ended(int case_index, const WorkerOutcome& w);
  /// A worker of the case was stopped (the run is stopping): its result recorded if it had sent
  /// it whole, else the case goes back to pending.
  void record_stopped(int case_index, const WorkerOutcome& w);
  /// The case went back to pending without a worker's outcome (its rank stopped or is gone).
  void interrupted(int case_index);

  RunSummary& summary() { return summary_; }
  const RunSummary& summary() const { return summary_; }
  int total() const { return static_cast<int>(todo_.size()); }
  /// Cases not yet done or failed (running ones included).
  int left() const { return total() - summary_.done - summary_.failed; }

  /// What the queue's bookkeeping cost this process: handing cases out (request, warm start,
  /// the sink's start), reading the workers' output, recording it in the sink.
  struct Costs {
    int handouts = 0, results = 0;  // cases handed out; outcomes recorded (results and failures)
    double handout_seconds = 0, read_seconds = 0, sink_seconds = 0;
  };
  const Costs& costs() const { return costs_; }

 private:
  const Study& study_;
  std::vector<int> todo_;
  size_t next_ = 0;
  std::set<std::string> finished_;
  std::map<int, std::string> warm_from_;  // case index → the hash its warm start came from ("": none)
  const RunOptions& options_;
  ResultSink& sink_;
  RunSummary summary_;
  Costs costs_;
};

/// The progress line on stderr: done, failed, running, left, rate, ETA; redrawn in place on a
/// terminal (at most every 0.5 s), one line every 10 s otherwise.
class ProgressLine {
 public:
  explicit ProgressLine(bool enabled);
  /// `force`: now, whatever the interval (a case just ended).
  void update(const CaseQueue& queue, int running, bool force);
  /// Ends the line on a terminal.
  void finish();

 private:
  bool enabled_, tty_;
  double t0_, last_ = 0;
};

}  // namespace motopt::study
