// motopt plan / run / worker: study expansion, the parallel sweep, the worker process.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/output.hpp"
#include "model/errors.hpp"
#include "model/stop_signal.hpp"
#include "model/toml_util.hpp"
#include "store/database.hpp"
#include "store/runner_lock.hpp"
#include "study/case_request.hpp"
#include "study/executor.hpp"
#include "study/executors/mpi.hpp"
#include "study/shard.hpp"
#include "study/study.hpp"

namespace motopt::cli {
namespace {

std::string fields_text(const study::StudyCase& c, bool short_names = false) {
  std::string s;
  for (const auto& [k, v] : c.fields) {
    const std::string name = short_names && k.rfind('.') != std::string::npos ? k.substr(k.rfind('.') + 1) : k;
    s += (s.empty() ? "" : "  ") + name + "=" + v;
  }
  return s.empty() ? "(base case)" : s;
}

/// A case's value of a dotted field (from its resolved TOML), or nullptr when it has none.
const toml::node* field_node(const toml::table& resolved, const std::string& field) {
  return resolved.at_path(field).node();
}

/// A TOML value as JSON (numbers as numbers; arrays and tables as their TOML text).
nlohmann::json json_value(const toml::node* n) {
  if (!n) return nullptr;
  if (auto v = n->value_exact<int64_t>()) return *v;
  if (auto v = n->value_exact<double>()) return *v;
  if (auto v = n->value_exact<bool>()) return *v;
  if (auto v = n->value_exact<std::string>()) return *v;
  std::ostringstream s;
  n->visit([&](const auto& x) { s << x; });
  return s.str();
}

/// A value as one CSV cell: numbers in the shortest text that reads back to the same double (so a
/// plan's CSV is a points file giving the same cases), null as an empty cell.
std::string csv_cell(const nlohmann::json& v) {
  if (v.is_null()) return "";
  if (v.is_number_float()) return toml_util::number_text(v.get<double>());
  return csv_field(v.is_string() ? v.get<std::string>() : v.dump());
}

/// A study, or one shard of its cases with --shard (parsed first: a bad value is refused before
/// the study is read).
struct ShardedStudy {
  study::Study study;
  std::optional<study::Shard> shard;
  size_t all_cases = 0;  // the whole study's
};

ShardedStudy load_sharded(const std::string& file, const std::optional<std::string>& shard) {
  ShardedStudy r;
  if (shard) r.shard = study::parse_shard(*shard, study::process_environment());
  r.study = study::load_study(file);
  r.all_cases = r.study.cases.size();
  if (r.shard) r.study = study::select_shard(std::move(r.study), *r.shard);
  return r;
}

void run_plan(const std::string& file, const std::string& format, const std::optional<std::string>& shard) {
  const ShardedStudy loaded = load_sharded(file, shard);
  const study::Study& s = loaded.study;
  std::set<std::string> unique;
  for (const auto& c : s.cases) unique.insert(c.hash);
  if (format == "text") {
    const std::string which = loaded.shard ? ", shard " + study::to_string(*loaded.shard) : "";
    const std::string of = loaded.shard ? " of " + std::to_string(loaded.all_cases) : "";
    std::printf("study %s%s: %zu%s cases (%zu distinct)%s%s\n", s.name.c_str(), which.c_str(), s.cases.size(),
                of.c_str(), unique.size(), s.description.empty() ? "" : " — ", s.description.c_str());
    std::printf("%5s  %-12s  %-12s  %s\n", "#", "grid", "hash", "fields");
    for (const auto& c : s.cases)
      std::printf("%5d  %-12s  %-12s  %s\n", c.index, c.grid.c_str(), c.hash.substr(0, 12).c_str(), fields_text(c).c_str());
    return;
  }
  // Every swept field's value in each resolved case (its grid's, or the base's), as the database's
  // columns hold them.
  std::vector<nlohmann::json> rows;
  for (const auto& c : s.cases) {
    const toml::table resolved = toml::parse(c.case_toml, file);
    nlohmann::json fields = nlohmann::json::object();
    for (const auto& f : s.swept_fields) fields[f] = json_value(field_node(resolved, f));
    rows.push_back({{"index", c.index}, {"grid", c.grid}, {"hash", c.hash}, {"fields", fields},
                    {"position", c.position}, {"sensitivities", c.sensitivity_fields}});
  }
  if (format == "json") {
    const nlohmann::json out = {{"study", s.name}, {"description", s.description}, {"file", s.file},
                                {"swept_fields", s.swept_fields}, {"cases", rows}};
    std::cout << out.dump(1) << "\n";
    return;
  }
  std::cout << "index,grid,hash";
  for (const auto& f : s.swept_fields) std::cout << "," << csv_cell(f);
  std::cout << "\n";
  for (const auto& r : rows) {
    std::cout << r["index"].get<int>() << "," << csv_cell(r["grid"]) << "," << r["hash"].get<std::string>();
    for (const auto& f : s.swept_fields) std::cout << "," << csv_cell(r["fields"][f]);
    std::cout << "\n";
  }
}

/// Keeps the database in step with the runner, and the rows for the summary table.
class DatabaseSink : public study::ResultSink {
 public:
  explicit DatabaseSink(store::Database& db) : db_(db) {}
  void started(const study::StudyCase& c) override { db_.mark_running(c.hash); }
  void finished(const study::StudyCase& c, const solver::SolveResult& r, const std::string& warm_from, double wall) override {
    const problem::Case pc = study::parse_case_text(c.case_toml, c.grid);
    db_.record_result(c.hash, r, joints_for(pc), pc.npj, warm_from, wall);
    rows_[c.index] = {c.grid, fields_text(c, true), r.status, r.energy, r.iterations, r.time_total};
  }
  void failed(const study::StudyCase& c, const std::string& reason, double wall) override {
    db_.record_failure(c.hash, reason, wall);
    rows_[c.index] = {c.grid, fields_text(c, true), "FAILED: " + reason, NAN, 0, wall};
  }
  void interrupted(const study::StudyCase& c) override { db_.mark_pending(c.hash); }
  std::optional<solver::WarmStart> warm_start(const std::string& hash) override { return db_.warm_start(hash); }

  struct Row {
    std::string grid, fields, status;
    double energy;
    int iterations;
    double time;
  };
  const std::map<int, Row>& rows() const { return rows_; }

 private:
  std::vector<std::string> joints_for(const problem::Case& c) {
    auto it = joints_.find(c.urdf + "|" + c.support_link);
    if (it == joints_.end()) it = joints_.emplace(c.urdf + "|" + c.support_link, solver::load_case_model(c).joint_names).first;
    return it->second;
  }
  store::Database& db_;
  std::map<int, Row> rows_;
  std::map<std::string, std::vector<std::string>> joints_;
};

/// The integer in the first column of the first row of a count query.
int count_rows(store::Database& db, const std::string& sql) {
  const store::QueryTable t = db.query(sql);
  return t.rows.empty() || !t.rows[0][0] ? 0 : std::stoi(*t.rows[0][0]);
}

struct RunCommandOptions {
  std::string study_file, db_path;
  std::optional<std::string> shard;  // --shard: "i/N" or "auto"; none: the whole study
  int jobs = 0, threads = 0;  // threads 0: the cores left over by the jobs
  double timeout = 900.0;
  bool retry_failed = false, warm_start = false, quiet = false, strict = false, mpi = false;
};

int run_run(const RunCommandOptions& o) {
  // Under --mpi every rank starts here; rank 0 goes on as a local run does, with an executor that
  // hands cases out to every rank, and the others serve it (they never read the study or the
  // database). The job's part of this process ends with `mpi` (after the database is closed).
  std::unique_ptr<study::MpiJob> mpi;
  if (o.mpi) {
    mpi = study::join_mpi_job();
    if (mpi->rank() != 0) return mpi->serve();
  }
  // A shard's run registers and solves its cases only (the study's row records the study).
  const ShardedStudy loaded = load_sharded(o.study_file, o.shard);
  const study::Study& s = loaded.study;
  if (loaded.shard)
    std::fprintf(stderr, "motopt: shard %s: %zu of the study's %zu case(s)\n", study::to_string(*loaded.shard).c_str(),
                 s.cases.size(), loaded.all_cases);
  // Under MPI, this rank's share of its node (the ranks on one node split its cores).
  const int cores = mpi ? mpi->cores() : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (o.jobs < 0 || o.jobs > study::kMaxJobs)
    throw InputError("--jobs: must be in [1, " + std::to_string(study::kMaxJobs) + "] (default: all cores), got " +
                     std::to_string(o.jobs));
  const int jobs = o.jobs > 0 ? o.jobs : cores;
  check_threads_option(o.threads);
  if (!(o.timeout >= 0) || !std::isfinite(o.timeout)) throw InputError("--timeout: must be a number of seconds ≥ 0");
  int threads = std::max(1, o.threads);
  if (jobs * threads > cores) {
    threads = std::max(1, cores / jobs);
    if (threads != o.threads)
      std::fprintf(stderr, "motopt: note: %d jobs × %d threads exceed %d cores; using %d thread(s) per job\n", jobs,
                   o.threads, cores, threads);
  }
  const std::string db_path = o.db_path.empty() ? "results/" + s.name + ".sqlite" : o.db_path;

  // One runner per database: a second one would write the same cases. Declared before `db`, so
  // released after it is closed (closing the lock's descriptor first would drop SQLite's locks).
  const store::RunnerLock lock(db_path);
  store::Database db = store::Database::open(db_path, store::Access::kWrite);
  const int64_t study_id = db.begin_study(s);
  db.register_cases(study_id, s);
  const int reset = db.reset_running();
  if (reset > 0) std::fprintf(stderr, "motopt: %d case(s) left running by an earlier run are pending again\n", reset);

  std::vector<int> todo;
  std::vector<std::string> finished;
  std::set<std::string> queued;
  int skipped_done = 0, skipped_failed = 0;
  for (const auto& c : s.cases) {
    const std::string st = db.status(c.hash).value_or("pending");
    if (st == "done") {
      finished.push_back(c.hash);
      ++skipped_done;
    } else if (st == "failed" && !o.retry_failed) {
      ++skipped_failed;
    } else if (queued.insert(c.hash).second) {
      todo.push_back(static_cast<int>(&c - s.cases.data()));  // executors take positions (a shard's ≠ indices)
    }
  }
  std::fprintf(stderr, "motopt: study %s: %zu case(s), %d already done, %d failed earlier%s, %zu to solve with %d job(s)%s → %s\n",
               s.name.c_str(), s.cases.size(), skipped_done, skipped_failed,
               skipped_failed && !o.retry_failed ? " (--retry-failed reruns them)" : "", todo.size(), jobs,
               mpi ? (" on rank 0 of " + std::to_string(mpi->ranks()) + " MPI rank(s)").c_str() : "", db_path.c_str());

  // Fewer cases than jobs: the idle cores become OpenMP threads of the solves (a solve's result
  // does not depend on its thread count). Not under MPI, where this rank gets some of the cases.
  const int workers = std::max(1, std::min<int>(jobs, static_cast<int>(todo.size())));
  if (o.threads == 0 && !mpi) threads = std::max(1, cores / workers);
  study::RunOptions ro;
  // /proc/self/exe, not its target: the workers run this very binary even if a rebuild replaced
  // the file during a long sweep.
  ro.worker_executable = "/proc/self/exe";
  ro.jobs = jobs;
  ro.threads_per_job = threads;
  ro.case_timeout = o.timeout;
  ro.warm_start = o.warm_start;
  ro.progress = !o.quiet;
  DatabaseSink sink(db);
  const std::unique_ptr<study::Executor> executor = mpi ? mpi->executor(ro, o.jobs, o.threads) : study::local_executor(ro);
  const study::RunSummary sum = executor->run(s, todo, finished, sink);

  std::printf("%5s  %-10s  %-44s  %-28s  %10s  %6s  %8s\n", "#", "grid", "fields", "status", "energy J", "iter", "time s");
  int shown = 0;
  for (const auto& [idx, r] : sink.rows()) {
    if (++shown > 60) {
      std::printf("  … %zu more (motopt query %s \"SELECT …\")\n", sink.rows().size() - 60, db_path.c_str());
      break;
    }
    std::printf("%5d  %-10s  %-44s  %-28s  %10.4f  %6d  %8.2f\n", idx, r.grid.c_str(), r.fields.substr(0, 44).c_str(),
                r.status.substr(0, 28).c_str(), r.energy, r.iterations, r.time);
  }
  std::printf("solved %d, failed %d, interrupted %d, already done %d, in %.1f s → %s\n", sum.done, sum.failed,
              sum.interrupted, skipped_done, sum.wall, db_path.c_str());
  if (sum.stopped_by_signal || stop_signal()) {
    std::fprintf(stderr, "motopt: stopped by a signal; run the same command again to resume\n");
    return kExitStopped;
  }
  // The study as it stands in the database, this run and earlier ones together.
  const std::string id = std::to_string(study_id);
  const int failed = count_rows(db, "SELECT count(*) FROM study_cases s JOIN cases c ON c.id = s.case_id "
                                    "WHERE s.study_id = " + id + " AND c.status = 'failed'");
  const int not_optimal = count_rows(db, "SELECT count(*) FROM study_cases s JOIN cases c ON c.id = s.case_id "
                                         "JOIN results r ON r.case_id = c.id WHERE s.study_id = " + id +
                                         " AND c.status = 'done' AND r.optimal = 0");
  if (not_optimal > 0)
    std::fprintf(stderr, "motopt: %d case(s) of the study ended without Optimal Solution Found%s\n", not_optimal,
                 o.strict ? " (--strict: exit 4)" : "");
  if (failed > 0) {
    std::fprintf(stderr, "motopt: %d case(s) of the study failed (no result; their reasons: motopt query %s "
                 "\"SELECT id, reason FROM cases WHERE status = 'failed'\")\n", failed, db_path.c_str());
    return kExitCaseFailed;
  }
  if (o.strict && not_optimal > 0) return kExitNotOptimal;
  return 0;
}

}  // namespace

void add_plan_command(CLI::App& app) {
  auto file = std::make_shared<std::string>();
  auto format = std::make_shared<std::string>("text");
  auto shard = std::make_shared<std::optional<std::string>>();
  CLI::App* sub = app.add_subcommand("plan", "Expand a study file and print its cases without solving");
  sub->add_option("study", *file, "STUDY.toml")->required();
  sub->add_option("--format", *format, "text (a table), csv (index, grid, hash, one column per swept field) or json")
      ->check(CLI::IsMember({"text", "csv", "json"}))
      ->capture_default_str();
  sub->add_option("--shard", *shard, "only the cases of shard i of N, as `run --shard` takes them (i/N or auto)");
  sub->callback([file, format, shard] { run_plan(*file, *format, *shard); });
}

void add_run_command(CLI::App& app) {
  auto o = std::make_shared<RunCommandOptions>();
  CLI::App* sub = app.add_subcommand("run", "Solve every case of a study not yet done, in parallel, into SQLite");
  sub->add_option("study", o->study_file, "STUDY.toml")->required();
  sub->add_option("--jobs,-j", o->jobs, "worker processes (default: all cores)");
  sub->add_option("--threads", o->threads, "OpenMP threads per solve (default: cores ÷ workers; jobs × threads ≤ cores)");
  sub->add_option("--db", o->db_path, "results database (default results/<study name>.sqlite)");
  sub->add_option("--timeout", o->timeout, "wall-clock limit per case, s (0 = none)")->capture_default_str();
  sub->add_flag("--retry-failed", o->retry_failed, "solve again the cases that failed before");
  sub->add_flag("--warm-start", o->warm_start, "start each case from its nearest finished neighbour in the grid");
  sub->add_flag("--quiet", o->quiet, "no progress line");
  sub->add_option("--shard", o->shard,
                  "solve only shard i of N (0-based, by case hash): i/N, or auto (SLURM_ARRAY_TASK_ID − "
                  "SLURM_ARRAY_TASK_MIN of SLURM_ARRAY_TASK_COUNT)");
  sub->add_flag("--strict", o->strict, "exit 4 when a case of the study ended without Optimal Solution Found");
  sub->add_flag("--mpi", o->mpi, "one study over the ranks of an MPI job (mpirun/srun, one rank per node): rank 0 writes the database, --jobs workers per rank");
  sub->callback([o] {
    if (const int code = run_run(*o); code != 0) throw ExitCode{code};
  });
}

void add_worker_command(CLI::App& app) {
  CLI::App* sub = app.add_subcommand("worker", "(internal) solve one case read from stdin for `motopt run`");
  sub->group("");  // hidden from --help
  sub->callback([] {
    if (const int code = study::worker_main(); code != 0) throw ExitCode{code};
  });
}

}  // namespace motopt::cli
