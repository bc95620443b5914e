// The local executor: a pool of worker processes on this machine, fed from the queue in study
// order, each case recorded as its worker ends.
#include "model/clock.hpp"
#include "model/stop_signal.hpp"
#include "study/executor.hpp"

namespace motopt::study {
namespace {

class LocalExecutor : public Executor {
 public:
  explicit LocalExecutor(const RunOptions& o) : o_(o) {}

  RunSummary run(const Study& study, const std::vector<int>& todo, const std::vector<std::string>& finished_hashes,
                 ResultSink& sink) override {
    const double t0 = steady_seconds();
    // A signal that arrived before (while the study was loaded) is kept: nothing is launched then.
    install_stop_handlers();
    CaseQueue queue(study, todo, finished_hashes, o_, sink);
    WorkerPool pool(o_.worker_executable, o_.jobs, o_.case_timeout);
    ProgressLine progress(o_.progress);
    while (!stop_signal() && (!queue.empty() || pool.running() > 0)) {
      while (!stop_signal() && !queue.empty() && pool.free_slots() > 0) {
        Handout h = queue.next();
        pool.start(h.case_index, std::move(h.request));
      }
      progress.update(queue, pool.running(), false);
      for (const WorkerOutcome& w : pool.poll(200)) {
        queue.record_ended(w.tag, w);
        progress.update(queue, pool.running(), true);
      }
    }
    RunSummary& summary = queue.summary();
    if (stop_signal()) {
      summary.stopped_by_signal = true;
      for (const WorkerOutcome& w : pool.stop()) queue.record_stopped(w.tag, w);
    }
    if (summary.stopped_by_signal || todo.empty()) progress.update(queue, pool.running(), true);
    progress.finish();
    summary.wall = steady_seconds() - t0;
    return summary;
  }

 private:
  RunOptions o_;
};

}  // namespace

std::unique_ptr<Executor> local_executor(const RunOptions& options) { return std::make_unique<LocalExecutor>(options); }

}  // namespace motopt::study
