#pragma once
// `motopt run --mpi`: one study over the ranks of an MPI job (mpirun, srun), one rank per node,
// each with its own pool of worker processes. Rank 0 expands the study, owns the database (the
// one writer) and the queue, and hands cases out one at a time to whichever rank has a free
// worker, its own included; the other ranks never see the study or the database: they run the
// requests they get and send back what their workers wrote, which rank 0 records as the local
// executor would. Protocol and semantics: executors/mpi.cpp and README "Sweeps over MPI".
//
// executors/mpi.cpp is built when CMake finds MPI (MOTOPT_HAVE_MPI); otherwise
// executors/mpi_unavailable.cpp, whose join_mpi_job says so.
#include <memory>

#include "study/executor.hpp"

namespace motopt::study {

/// This process's part in the MPI job.
class MpiJob {
 public:
  /// Ends this process's part (rank 0 first tells the others the run is over; MPI_Finalize).
  virtual ~MpiJob() = default;
  virtual int rank() const = 0;
  virtual int ranks() const = 0;
  /// This rank's share of its node's cores: the cores ÷ the job's ranks on the node, at least 1.
  virtual int cores() const = 0;
  /// Rank ≠ 0: runs the cases rank 0 hands out until it ends the run. Returns the exit status
  /// (0, or 130 when a signal stopped it).
  virtual int serve() = 0;
  /// Rank 0: the executor handing cases to every rank. `options` are rank 0's; the other ranks
  /// size their own pools from the run's --jobs and --threads as given (0: their node's default)
  /// and take rank 0's case timeout.
  virtual std::unique_ptr<Executor> executor(const RunOptions& options, int jobs_option, int threads_option) = 0;
};

/// Joins the MPI job this process was started in (MPI_Init; a process started without mpirun is
/// a job of one rank). Rank 0 checks that every rank runs the same motopt build. Throws
/// InputError when motopt was built without MPI, or when the ranks' builds differ.
std::unique_ptr<MpiJob> join_mpi_job();

}  // namespace motopt::study
