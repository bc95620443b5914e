#pragma once
// What goes to a `motopt worker` and what comes back: the request JSON of one case (written on
// the worker's stdin) and the reading of a finished worker's output (one line "MOTOPT-RESULT
// {json}" on its stdout) into a result or a failure reason. A worker that ends without that line
// failed, whatever its exit status (MUMPS's Fortran STOP exits 0). The worker's side too.
#include <optional>
#include <string>

#include "solver/solve.hpp"
#include "study/study.hpp"
#include "study/worker_pool.hpp"

namespace motopt::study {

/// The line a worker prints its result on starts with this.
inline constexpr const char* kResultMarker = "MOTOPT-RESULT ";

/// The request for `c` of `study`: its resolved case, where it comes from (for error messages),
/// the OpenMP threads of its solve and, when given, the optimum to start from. One line of JSON.
std::string worker_request(const Study& study, const StudyCase& c, int threads,
                           const std::optional<solver::WarmStart>& warm_start);

/// `request` with its thread count replaced (a node's own share of cores; changes no result).
std::string with_threads(const std::string& request, int threads);

/// What became of a case: its result, or why it has none.
struct CaseOutcome {
  std::optional<solver::SolveResult> result;
  std::string failure;  // when there is no result
};

/// Reads a finished worker's outcome; `case_timeout` is the limit it was run with (for the text).
CaseOutcome read_outcome(const WorkerOutcome& w, double case_timeout);

/// Whether the worker had written its whole result line (it is kept when the run is stopped).
bool has_result_line(const WorkerOutcome& w);

/// The outcome with only what read_outcome and has_result_line read (the result line, stderr's
/// last line): what a node sends to the one that records it. Reads the same as the whole.
WorkerOutcome compact(const WorkerOutcome& w);

/// "1.23s", "42s", "3m07s", "2h05m"; "?" for a negative or non-finite time.
std::string format_duration(double seconds);

/// The worker side: reads the request from stdin, solves, prints the result line. Returns the
/// process exit status.
int worker_main();

}  // namespace motopt::study
