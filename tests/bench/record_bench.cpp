// What rank 0 of `motopt run --mpi` spends per result, piece by piece, on one real result (the
// first coarse case of studies/ci-small.toml, solved once): reading the worker's result line,
// parsing the case (the sink needs its joints and npj), and the database's transaction.
// tests/bench/mpi_throughput.sh measures the same inside a run.
#include <benchmark/benchmark.h>

#include <unistd.h>

#include <filesystem>

#include "solver/result_json.hpp"
#include "store/database.hpp"
#include "study/case_request.hpp"
#include "study/study.hpp"

namespace motopt {
namespace {

struct Recorded {
  study::Study s = study::load_study(std::string(MOTOPT_SOURCE_DIR) + "/studies/ci-small.toml");
  problem::Case c = study::parse_case_text(s.cases[0].case_toml, "bench");
  Model model = solver::load_case_model(c);
  solver::SolveResult r = solver::solve(c, model);
  study::WorkerOutcome line{0, std::string(study::kResultMarker) + solver::result_to_json(r, model).dump() + "\n", "", 0, false, 1.0};
};

Recorded& recorded() {
  static Recorded r;
  return r;
}

void BM_ReadResultLine(benchmark::State& state) {
  Recorded& rec = recorded();
  for (auto _ : state) benchmark::DoNotOptimize(study::read_outcome(rec.line, 0));
  state.counters["kB"] = static_cast<double>(rec.line.out.size()) / 1e3;
}
BENCHMARK(BM_ReadResultLine)->Unit(benchmark::kMillisecond);

void BM_ParseCaseText(benchmark::State& state) {
  Recorded& rec = recorded();
  for (auto _ : state) benchmark::DoNotOptimize(study::parse_case_text(rec.s.cases[0].case_toml, "bench"));
}
BENCHMARK(BM_ParseCaseText)->Unit(benchmark::kMillisecond);

/// One result's transaction (result row, iteration log, trajectory, status), replacing the
/// previous one, in a database on the temp folder's file system.
void BM_RecordResult(benchmark::State& state) {
  Recorded& rec = recorded();
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("motopt_record_bench_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  {
    store::Database db = store::Database::open((dir / "b.sqlite").string(), store::Access::kWrite);
    db.register_cases(db.begin_study(rec.s), rec.s);
    const std::string& hash = rec.s.cases[0].hash;
    for (auto _ : state) {
      db.mark_running(hash);
      db.record_result(hash, rec.r, rec.model.joint_names, rec.c.npj, "", 1.0);
    }
  }
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_RecordResult)->Unit(benchmark::kMillisecond)->MinTime(2.0);

}  // namespace
}  // namespace motopt
