// Built instead of executors/mpi.cpp when CMake found no MPI: `--mpi` is then bad input.
#include "model/errors.hpp"
#include "study/executors/mpi.hpp"

namespace motopt::study {

std::unique_ptr<MpiJob> join_mpi_job() {
  throw InputError("--mpi: motopt was built without MPI (install libopenmpi-dev and rebuild)");
}

}  // namespace motopt::study
