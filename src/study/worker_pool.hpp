#pragma once
// A pool of `motopt worker` processes, one case each at a time: the process management every
// executor runs on its node (src/study/executor.hpp).
//
// Debian's MUMPS is not thread-safe and can end a process through a Fortran STOP with exit
// status 0 (src/problem/README.md §13), so every case is solved in its own process: the request
// goes in on stdin, the result comes back on stdout (src/study/case_request.hpp reads it). The
// pool knows nothing of cases: a worker is a tag (the caller's case index), a request text, and
// what came out.
#include <signal.h>
#include <sys/types.h>

#include <string>
#include <vector>

namespace motopt::study {

/// What a worker left when it ended: everything it wrote, how it ended, how long it took.
struct WorkerOutcome {
  int tag = -1;          // the caller's, given to start()
  std::string out, err;  // its whole stdout and stderr
  int wait_status = 0;   // waitpid's
  bool timed_out = false;  // killed by the pool at the case timeout
  double wall = 0.0;     // s from start() to its end
};

class WorkerPool {
 public:
  /// `executable` is the motopt binary (normally /proc/self/exe), run as `executable worker`;
  /// at most `slots` workers at once; each is killed after `case_timeout` s (0 = never).
  WorkerPool(std::string executable, int slots, double case_timeout);
  /// Ends any worker still running (SIGKILL) and reaps it.
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int slots() const { return slots_; }
  int running() const;
  int free_slots() const { return slots_ - running(); }

  /// Starts a worker on `request` (written to its stdin, which is then closed). Throws
  /// std::runtime_error when the process cannot be made; std::logic_error without a free slot.
  void start(int tag, std::string request);

  /// Waits at most `timeout_ms` for any worker's pipes, feeds their stdin, collects their output,
  /// kills those past the case timeout, and returns the workers that ended (reaped).
  std::vector<WorkerOutcome> poll(int timeout_ms);

  /// Asks every running worker to stop (SIGTERM; SIGKILL after a grace of kTermGraceSeconds) and
  /// returns them all, reaped, with whatever they had written: a worker that had already sent its
  /// result keeps it (the caller decides, src/study/case_request.hpp).
  std::vector<WorkerOutcome> stop();

  /// A worker asked to stop gets this long before SIGKILL, s.
  static constexpr double kTermGraceSeconds = 2.0;

 private:
  struct Worker;
  std::string executable_;
  int slots_;
  double case_timeout_;
  std::vector<Worker> workers_;
  struct sigaction old_sigpipe_ {};
};

}  // namespace motopt::study
