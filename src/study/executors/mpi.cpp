// The MPI executor. Rank 0 owns the study, the sink (the database) and the queue; every rank,
// rank 0 included, runs a WorkerPool. The protocol, point to point on a duplicate of
// MPI_COMM_WORLD, every send non-blocking (no two ranks ever wait on each other's receive):
//
//   start-up   rank r → 0  kHello {version, commit, host}       (checked before anything runs)
//   run        0 → r       kStart {jobs, threads, timeout}      (the run's options as given)
//              r → 0       kReady {slots, cores, share}         (r's pool: slots = credits)
//              0 → r       kWork  {case index, request}         (one per credit)
//              r → 0       kResult{case index, stopped, outcome}(the worker's result line and
//                                                                 stderr's last line; one credit back)
//   stop       0 → r       kStop                                 (a signal on rank 0, or on any rank)
//              r → 0       kStopped                              (after its workers' kResults)
//   end        0 → r       kExit;  r → 0  kBye                   (then MPI_Finalize)
//
// Cases go out one at a time to whichever rank has a free worker, so the ranks stay busy however
// unequal the solve times. Rank 0 records a remote case's outcome through the same CaseQueue as
// its own workers', from the same bytes its worker printed: the database is the local run's.

// The C API only: OpenMPI's and MPICH's mpi.h otherwise pull in their deprecated C++ bindings,
// whose library is not linked.
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
#include <sched.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <list>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "model/clock.hpp"
#include "model/errors.hpp"
#include "model/stop_signal.hpp"
#include "motopt/version.hpp"
#include "study/case_request.hpp"
#include "study/executors/mpi.hpp"

// Debian's sequential MUMPS (libdmumps_seq, libmumps_common_seq, linked before libmpi through
// Ipopt) exports stubs named MPI_Init, MPI_Comm_rank, MPI_Finalize and MPI_Wtime, which win the
// dynamic linker's lookup: MPI_Comm_rank answered 0 on every rank and MPI_Finalize did nothing.
// Those four are called here by their PMPI_ names, which only libmpi defines; MUMPS keeps its
// stubs (workers never initialize MPI).
#define MPI_Comm_rank PMPI_Comm_rank
#define MPI_Finalize PMPI_Finalize
#define MPI_Init PMPI_Init
#define MPI_Wtime PMPI_Wtime

namespace motopt::study {
namespace {

enum Tag : int { kHello = 1, kStart, kReady, kWork, kResult, kStop, kStopped, kExit, kBye };

/// How long a rank waits between two looks at its workers and its messages, ms: the latency a
/// result or a request can wait at a rank, for a few hundred wake-ups a second.
constexpr int kPollMs = 5;

/// Message bodies: fixed-width fields and length-prefixed strings. The ranks run one build
/// (checked at start-up), so one byte order and width.
class Writer {
 public:
  Writer& i(int64_t v) { return raw(&v, sizeof v); }
  Writer& d(double v) { return raw(&v, sizeof v); }
  Writer& s(const std::string& v) {
    i(static_cast<int64_t>(v.size()));
    buf_ += v;
    return *this;
  }
  std::string take() { return std::move(buf_); }

 private:
  Writer& raw(const void* p, size_t n) {
    buf_.append(static_cast<const char*>(p), n);
    return *this;
  }
  std::string buf_;
};

class Reader {
 public:
  explicit Reader(const std::string& buf) : buf_(buf) {}
  int64_t i() { return raw<int64_t>(); }
  double d() { return raw<double>(); }
  std::string s() {
    const int64_t n = i();
    if (n < 0 || static_cast<size_t>(n) > buf_.size() - at_) throw std::runtime_error("MPI message: string past its end");
    std::string v = buf_.substr(at_, static_cast<size_t>(n));
    at_ += static_cast<size_t>(n);
    return v;
  }

 private:
  template <class T>
  T raw() {
    if (buf_.size() - at_ < sizeof(T)) throw std::runtime_error("MPI message: shorter than its fields");
    T v;
    std::memcpy(&v, buf_.data() + at_, sizeof v);
    at_ += sizeof v;
    return v;
  }
  const std::string& buf_;
  size_t at_ = 0;
};

struct Message {
  int source = -1, tag = 0;
  std::string body;
  double receive_seconds = 0;  // in MPI_Recv
};

std::string result_body(const WorkerOutcome& full, bool stopped) {
  const WorkerOutcome w = compact(full);
  return Writer().i(w.tag).i(stopped).i(w.wait_status).i(w.timed_out).d(w.wall).s(w.out).s(w.err).take();
}

WorkerOutcome read_result_body(const std::string& body, bool& stopped) {
  Reader r(body);
  WorkerOutcome w;
  w.tag = static_cast<int>(r.i());
  stopped = r.i() != 0;
  w.wait_status = static_cast<int>(r.i());
  w.timed_out = r.i() != 0;
  w.wall = r.d();
  w.out = r.s();
  w.err = r.s();
  return w;
}

std::string host_name() {
  char buf[256] = {};
  if (gethostname(buf, sizeof buf - 1) != 0) return "?";
  return buf;
}

class MpiJobImpl;

class MpiExecutor : public Executor {
 public:
  MpiExecutor(MpiJobImpl& job, const RunOptions& o, int jobs_option, int threads_option)
      : job_(job), o_(o), jobs_option_(jobs_option), threads_option_(threads_option) {}
  RunSummary run(const Study& study, const std::vector<int>& todo, const std::vector<std::string>& finished_hashes,
                 ResultSink& sink) override;

 private:
  MpiJobImpl& job_;
  RunOptions o_;
  int jobs_option_, threads_option_;
};

class MpiJobImpl : public MpiJob {
 public:
  MpiJobImpl() {
    // OpenMPI warns when a process forks with fork-unsafe interconnects (InfiniBand); a worker
    // execs at once and touches none of the rank's memory. The user's setting wins.
    setenv("OMPI_MCA_mpi_warn_on_fork", "0", 0);
    int provided = 0;
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_SINGLE, &provided);
    MPI_Comm_dup(MPI_COMM_WORLD, &comm_);
    MPI_Comm_rank(comm_, &rank_);
    MPI_Comm_size(comm_, &size_);
    MPI_Comm node;
    MPI_Comm_split_type(comm_, MPI_COMM_TYPE_SHARED, rank_, MPI_INFO_NULL, &node);
    int on_node = 1;
    MPI_Comm_size(node, &on_node);
    MPI_Comm_free(&node);
    share_ = std::max(1, static_cast<int>(std::max(1u, std::thread::hardware_concurrency())) / std::max(1, on_node));
    // mpirun binds a rank to one core by default (up to 2 ranks), and its workers inherit that:
    // the rank's cores are those it may run on.
    cpu_set_t allowed;
    CPU_ZERO(&allowed);
    const int bound = sched_getaffinity(0, sizeof allowed, &allowed) == 0 ? CPU_COUNT(&allowed) : share_;
    cores_ = std::max(1, std::min(share_, bound));
    const std::string host = host_name();
    if (rank_ != 0) {
      send(0, kHello, Writer().s(kVersion).s(kGitCommit).s(host).take());
      return;
    }
    std::set<std::string> hosts = {host};
    for (int r = 1; r < size_; ++r) {
      const Message m = receive_blocking(r, kHello);
      Reader rd(m.body);
      const std::string version = rd.s(), commit = rd.s(), their_host = rd.s();
      hosts.insert(their_host);
      if ((version != kVersion || commit != kGitCommit) && mismatch_.empty())
        mismatch_ = "--mpi: rank " + std::to_string(r) + " (" + their_host + ") runs motopt " + version + " (" + commit +
                    "), rank 0 (" + host + ") runs " + kVersion + " (" + kGitCommit + "): every rank must run the same build";
    }
    nodes_ = static_cast<int>(hosts.size());
  }

  ~MpiJobImpl() override {
    if (rank_ == 0) end_run();
    flush();
    MPI_Comm_free(&comm_);
    MPI_Finalize();
  }

  int rank() const override { return rank_; }
  int ranks() const override { return size_; }
  int cores() const override { return cores_; }
  /// The cores of its node this rank would have unbound (its share among the node's ranks).
  int share() const { return share_; }
  int nodes() const { return nodes_; }
  const std::string& mismatch() const { return mismatch_; }

  int serve() override {
    try {
      return serve_rank();
    } catch (const std::exception& e) {
      // The job cannot go on without this rank: OpenMPI ends every rank, rank 0 included (its
      // running cases are pending again at the next run).
      std::fprintf(stderr, "motopt: internal error on MPI rank %d (%s): %s\n", rank_, host_name().c_str(), e.what());
      std::fflush(stderr);
      MPI_Abort(comm_, 1);
      return 1;
    }
  }

  std::unique_ptr<Executor> executor(const RunOptions& options, int jobs_option, int threads_option) override {
    return std::make_unique<MpiExecutor>(*this, options, jobs_option, threads_option);
  }

  void send(int dest, int tag, std::string body) {
    sends_.push_back({std::move(body), MPI_REQUEST_NULL});
    Send& s = sends_.back();
    MPI_Isend(s.body.data(), static_cast<int>(s.body.size()), MPI_BYTE, dest, tag, comm_, &s.request);
  }

  /// The next message from anyone, if one has arrived.
  std::optional<Message> receive() {
    int flag = 0;
    MPI_Status st;
    MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, comm_, &flag, &st);
    if (!flag) return std::nullopt;
    return receive_probed(st);
  }

  /// Completes the sends that are done (their buffers are freed).
  void progress_sends() {
    for (auto it = sends_.begin(); it != sends_.end();) {
      int done = 0;
      MPI_Test(&it->request, &done, MPI_STATUS_IGNORE);
      it = done ? sends_.erase(it) : std::next(it);
    }
  }

  /// Rank 0: tells every other rank the run is over and waits until each has said goodbye (every
  /// message it sent before has then arrived, and is dropped).
  void end_run() {
    if (ended_) return;
    ended_ = true;
    for (int r = 1; r < size_; ++r) send(r, kExit, "");
    std::set<int> gone;
    while (static_cast<int>(gone.size()) < size_ - 1) {
      if (auto m = receive()) {
        if (m->tag == kBye) gone.insert(m->source);
      } else {
        usleep(1000);
      }
      progress_sends();
    }
  }

 private:
  struct Send {
    std::string body;
    MPI_Request request;
  };

  Message receive_probed(const MPI_Status& st) {
    int n = 0;
    MPI_Get_count(&st, MPI_BYTE, &n);
    Message m{st.MPI_SOURCE, st.MPI_TAG, std::string(static_cast<size_t>(n), '\0'), 0};
    const double t = steady_seconds();
    MPI_Recv(m.body.data(), n, MPI_BYTE, st.MPI_SOURCE, st.MPI_TAG, comm_, MPI_STATUS_IGNORE);
    m.receive_seconds = steady_seconds() - t;
    return m;
  }

  Message receive_blocking(int source, int tag) {
    MPI_Status st;
    MPI_Probe(source, tag, comm_, &st);
    return receive_probed(st);
  }

  void flush() {
    for (auto& s : sends_) MPI_Wait(&s.request, MPI_STATUS_IGNORE);
    sends_.clear();
  }

  /// A rank other than 0: waits for the run's options, then runs the requests it gets in its own
  /// pool until rank 0 ends the run.
  int serve_rank() {
    install_stop_handlers();
    std::optional<WorkerPool> pool;
    int threads = 1;
    bool stopped = false;
    // Stops this rank's workers, sends what they had written, and says so; further work is
    // dropped (rank 0 counts it interrupted when kStopped arrives).
    auto stop = [&] {
      if (stopped) return;
      stopped = true;
      if (pool)
        for (const WorkerOutcome& w : pool->stop()) send(0, kResult, result_body(w, true));
      send(0, kStopped, "");
    };
    for (;;) {
      if (auto m = receive()) {
        Reader rd(m->body);
        switch (m->tag) {
          case kStart: {
            if (stopped) break;
            const int jobs_option = static_cast<int>(rd.i()), threads_option = static_cast<int>(rd.i());
            const double timeout = rd.d();
            // As `motopt run` sizes a local run, on this rank's share of its node.
            const int jobs = jobs_option > 0 ? jobs_option : cores_;
            threads = threads_option > 0 ? threads_option : std::max(1, cores_ / jobs);
            if (jobs * threads > cores_) threads = std::max(1, cores_ / jobs);
            pool.emplace("/proc/self/exe", jobs, timeout);
            send(0, kReady, Writer().i(jobs).i(cores_).i(share_).take());
            break;
          }
          case kWork: {
            if (stopped || !pool) break;
            const int tag = static_cast<int>(rd.i());
            pool->start(tag, with_threads(rd.s(), threads));
            break;
          }
          case kStop:
            stop();
            break;
          case kExit:
            pool.reset();  // kills any worker left (none after a finished or stopped run)
            send(0, kBye, "");
            flush();
            return stop_signal() ? kExitStopped : 0;
          default:
            throw std::runtime_error("unexpected MPI message (tag " + std::to_string(m->tag) + ") from rank " +
                                     std::to_string(m->source));
        }
        continue;  // every message that has arrived first
      }
      if (stop_signal()) stop();
      if (pool && !stopped) {
        // Seen once this rank was asked to stop: stopped (the signal reached its workers too).
        for (const WorkerOutcome& w : pool->poll(kPollMs)) send(0, kResult, result_body(w, stop_signal() != 0));
      } else {
        usleep(kPollMs * 1000);
      }
      progress_sends();
    }
  }

  MPI_Comm comm_ = MPI_COMM_NULL;
  int rank_ = 0, size_ = 1, cores_ = 1, share_ = 1, nodes_ = 1;
  std::string mismatch_;
  std::list<Send> sends_;  // a list: a pending send's buffer never moves
  bool ended_ = false;
};

/// What rank 0 knows of another rank.
struct Remote {
  bool ready = false, stopped = false;
  int slots = 0, credits = 0;  // its workers; those free as far as rank 0 knows
  int cores = 0, share = 0;    // the cores it may run on; its share of its node's
  std::set<int> cases;         // case indices sent and not yet answered
};

RunSummary MpiExecutor::run(const Study& study, const std::vector<int>& todo,
                            const std::vector<std::string>& finished_hashes, ResultSink& sink) {
  const double t0 = steady_seconds();
  install_stop_handlers();
  CaseQueue queue(study, todo, finished_hashes, o_, sink);
  WorkerPool pool(o_.worker_executable, o_.jobs, o_.case_timeout);
  ProgressLine progress(o_.progress);
  const int size = job_.ranks();
  std::vector<Remote> remotes(static_cast<size_t>(size));
  for (int r = 1; r < size; ++r)
    job_.send(r, kStart, Writer().i(jobs_option_).i(threads_option_).d(o_.case_timeout).take());
  if (job_.cores() < job_.share())
    std::fprintf(stderr, "motopt: note: MPI rank 0 may run on %d of its %d core(s), and so may its workers "
                 "(mpirun --bind-to none, or srun --cpus-per-task, gives a rank its node)\n", job_.cores(), job_.share());

  bool stop_asked = false;  // by another rank (a signal there)
  int ready = 1, result_messages = 0;
  double receive_seconds = 0, result_bytes = 0;
  auto running = [&] {
    int n = pool.running();
    for (const Remote& rm : remotes) n += static_cast<int>(rm.cases.size());
    return n;
  };
  auto handle = [&](const Message& m) {
    Remote& rm = remotes.at(static_cast<size_t>(m.source));
    Reader rd(m.body);
    switch (m.tag) {
      case kReady:
        rm.ready = true;
        rm.slots = rm.credits = static_cast<int>(rd.i());
        rm.cores = static_cast<int>(rd.i());
        rm.share = static_cast<int>(rd.i());
        if (++ready == size) {
          int slots = pool.slots(), narrow = -1;
          for (int r = 1; r < size; ++r) {
            slots += remotes[r].slots;
            if (narrow < 0 && remotes[r].cores < remotes[r].share) narrow = r;
          }
          std::fprintf(stderr, "motopt: MPI: %d ranks on %d node(s), %d worker processes in all\n", size, job_.nodes(), slots);
          if (narrow >= 0)
            std::fprintf(stderr, "motopt: note: MPI rank %d may run on %d of its %d core(s), and so may its workers "
                         "(mpirun --bind-to none, or srun --cpus-per-task, gives a rank its node)\n",
                         narrow, remotes[narrow].cores, remotes[narrow].share);
        }
        break;
      case kResult: {
        bool stopped = false;
        const WorkerOutcome w = read_result_body(m.body, stopped);
        if (!rm.cases.erase(w.tag)) throw std::runtime_error("MPI rank " + std::to_string(m.source) + " sent a case it was not given");
        ++result_messages;
        receive_seconds += m.receive_seconds;
        result_bytes += static_cast<double>(m.body.size());
        if (stopped) {
          queue.record_stopped(w.tag, w);
        } else {
          ++rm.credits;
          queue.record_ended(w.tag, w);
        }
        progress.update(queue, running(), true);
        break;
      }
      case kStopped:
        rm.stopped = true;
        rm.credits = 0;
        for (int idx : rm.cases) queue.interrupted(idx);  // sent, never started there
        rm.cases.clear();
        stop_asked = true;
        break;
      default:
        throw std::runtime_error("unexpected MPI message (tag " + std::to_string(m.tag) + ") from rank " +
                                 std::to_string(m.source));
    }
  };
  int turn = 0;  // round robin over the ranks with a free worker
  auto free_rank = [&]() -> int {
    for (int k = 0; k < size; ++k) {
      const int r = (turn + k) % size;
      if (r == 0 ? pool.free_slots() > 0 : remotes[r].credits > 0) {
        turn = (r + 1) % size;
        return r;
      }
    }
    return -1;
  };

  while (!stop_signal() && !stop_asked && (!queue.empty() || running() > 0)) {
    while (!stop_signal() && !queue.empty()) {
      const int r = free_rank();
      if (r < 0) break;
      Handout h = queue.next();
      if (r == 0) {
        pool.start(h.case_index, std::move(h.request));
      } else {
        --remotes[r].credits;
        remotes[r].cases.insert(h.case_index);
        job_.send(r, kWork, Writer().i(h.case_index).s(h.request).take());
      }
    }
    progress.update(queue, running(), false);
    for (const WorkerOutcome& w : pool.poll(size > 1 ? kPollMs : 200)) {
      queue.record_ended(w.tag, w);
      progress.update(queue, running(), true);
    }
    while (auto m = job_.receive()) handle(*m);
    job_.progress_sends();
  }

  RunSummary& summary = queue.summary();
  if (stop_signal() || stop_asked) {
    summary.stopped_by_signal = true;
    for (int r = 1; r < size; ++r)
      if (!remotes[r].stopped) job_.send(r, kStop, "");
    for (const WorkerOutcome& w : pool.stop()) queue.record_stopped(w.tag, w);
    // Every other rank answers within its workers' grace; one that does not (it died, and
    // OpenMPI is ending the job) leaves its cases pending.
    auto all_stopped = [&] {
      for (int r = 1; r < size; ++r)
        if (!remotes[r].stopped) return false;
      return true;
    };
    const double deadline = steady_seconds() + WorkerPool::kTermGraceSeconds + 1.0;
    while (!all_stopped() && steady_seconds() < deadline) {
      if (auto m = job_.receive()) handle(*m);
      else usleep(1000);
      job_.progress_sends();
    }
    for (Remote& rm : remotes) {
      for (int idx : rm.cases) queue.interrupted(idx);
      rm.cases.clear();
    }
  }
  job_.end_run();
  if (summary.stopped_by_signal || todo.empty()) progress.update(queue, running(), true);
  progress.finish();
  // Rank 0's cost per result, what bounds the ranks one rank 0 can serve (README "Sweeps over MPI").
  const CaseQueue::Costs& c = queue.costs();
  if (c.results > 0)
    std::fprintf(stderr,
                 "motopt: MPI: rank 0 per case: %.3f ms handing out (%d), %.3f ms reading and %.3f ms writing the "
                 "outcome (%d); %.3f ms receiving each of %d result message(s) from other ranks (%.1f kB)\n",
                 1e3 * c.handout_seconds / std::max(1, c.handouts), c.handouts, 1e3 * c.read_seconds / c.results,
                 1e3 * c.sink_seconds / c.results, c.results,
                 result_messages ? 1e3 * receive_seconds / result_messages : 0.0, result_messages,
                 result_messages ? result_bytes / result_messages / 1e3 : 0.0);
  summary.wall = steady_seconds() - t0;
  return summary;
}

}  // namespace

std::unique_ptr<MpiJob> join_mpi_job() {
  auto job = std::make_unique<MpiJobImpl>();
  // Thrown with the job made: its destructor ends the other ranks' part before MPI_Finalize.
  if (!job->mismatch().empty()) throw InputError(job->mismatch());
  return job;
}

}  // namespace motopt::study
