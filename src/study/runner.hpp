#pragma once
// Runs the cases of a study in worker processes, one case per process at a time.
//
// Debian's MUMPS is not thread-safe and can end a process through a Fortran STOP with exit
// status 0 (src/problem/README.md §13), so every case is solved by `motopt worker` in its own process:
// the case goes in on stdin, the result comes back on stdout as one line "MOTOPT-RESULT {json}".
// A worker that ends without that line failed, whatever its exit status.
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "solver/solve.hpp"
#include "study/study.hpp"

namespace motopt::study {

/// Most worker processes a runner starts at once: one per core of a large node.
inline constexpr int kMaxJobs = 256;

struct RunOptions {
  std::string worker_executable;   // the motopt binary (normally /proc/self/exe)
  int jobs = 1;                    // worker processes at once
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

/// Solves study.cases[i] for i in `todo`; `finished_hashes` lists cases already done (warm-start
/// candidates). Stops launching on SIGINT/SIGTERM, ends the running workers and reports them as
/// interrupted. Throws std::runtime_error when a worker cannot be started.
RunSummary run_cases(const Study& study, const std::vector<int>& todo, const std::vector<std::string>& finished_hashes,
                     const RunOptions& options, ResultSink& sink);

/// The worker side: reads the request from stdin, solves, prints the result line. Returns the
/// process exit status.
int worker_main();

}  // namespace motopt::study
