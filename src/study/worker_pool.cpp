#include "study/worker_pool.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include "model/clock.hpp"
#include "model/stop_signal.hpp"

namespace motopt::study {

struct WorkerPool::Worker {
  pid_t pid = -1;
  int in_fd = -1, out_fd = -1, err_fd = -1;
  int tag = -1;
  double started = 0;
  std::string out, err, request;
  size_t written = 0;
  bool timed_out = false;
};

namespace {

void set_nonblocking(int fd) { fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK); }

/// Reads what is there (non-blocking); closes the descriptor at end of file.
void drain(int& fd, std::string& buf) {
  if (fd < 0) return;
  char chunk[65536];
  for (;;) {
    const ssize_t k = read(fd, chunk, sizeof chunk);
    if (k > 0) buf.append(chunk, static_cast<size_t>(k));
    else if (k == 0) { close(fd); fd = -1; return; }
    else if (errno == EINTR) continue;
    else return;  // EAGAIN
  }
}

void close_all(int& a, int& b, int& c) {
  for (int* fd : {&a, &b, &c})
    if (*fd >= 0) close(*fd), *fd = -1;
}

}  // namespace

WorkerPool::WorkerPool(std::string executable, int slots, double case_timeout)
    : executable_(std::move(executable)), slots_(slots), case_timeout_(case_timeout) {
  // A worker that died before reading its request must not end this process by SIGPIPE.
  struct sigaction ign {};
  ign.sa_handler = SIG_IGN;
  sigaction(SIGPIPE, &ign, &old_sigpipe_);
}

WorkerPool::~WorkerPool() {
  for (auto& w : workers_) {
    kill(w.pid, SIGKILL);
    int status = 0;
    waitpid(w.pid, &status, 0);
    close_all(w.in_fd, w.out_fd, w.err_fd);
  }
  sigaction(SIGPIPE, &old_sigpipe_, nullptr);
}

int WorkerPool::running() const { return static_cast<int>(workers_.size()); }

void WorkerPool::start(int tag, std::string request) {
  if (free_slots() <= 0) throw std::logic_error("WorkerPool::start without a free slot");
  int in[2], out[2], err[2];
  // O_CLOEXEC: no worker may inherit another worker's pipe ends (it would hold its stdin open).
  if (pipe2(in, O_CLOEXEC) || pipe2(out, O_CLOEXEC) || pipe2(err, O_CLOEXEC))
    throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  const pid_t parent = getpid();
  // The stop signals are held across the fork: a SIGTERM the pool sends a worker that has not
  // yet reached its exec would otherwise run the owner's recording handler in the child and be
  // lost, and the worker would solve on.
  const sigset_t stop = stop_signal_set();
  sigset_t old_mask;
  sigprocmask(SIG_BLOCK, &stop, &old_mask);
  const pid_t pid = fork();
  if (pid < 0) {
    sigprocmask(SIG_SETMASK, &old_mask, nullptr);
    throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  }
  if (pid == 0) {
    // A worker dies with its pool's process (kill -9 of the runner leaves no orphan solving on).
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(127);
    signal(SIGINT, SIG_IGN);   // Ctrl-C reaches the whole process group; the runner decides
    signal(SIGTERM, SIG_DFL);  // the runner's SIGTERM ends the worker
    sigprocmask(SIG_SETMASK, &old_mask, nullptr);
    dup2(in[0], 0), dup2(out[1], 1), dup2(err[1], 2);
    for (int fd : {in[0], in[1], out[0], out[1], err[0], err[1]}) close(fd);
    // MUMPS may leave fort.6 in the working directory: give it a scratch one.
    const std::string scratch = std::filesystem::temp_directory_path().string();
    if (chdir(scratch.c_str()) != 0) _exit(126);
    setenv("OPENBLAS_NUM_THREADS", "1", 1);
    execl(executable_.c_str(), executable_.c_str(), "worker", static_cast<char*>(nullptr));
    _exit(127);
  }
  sigprocmask(SIG_SETMASK, &old_mask, nullptr);
  close(in[0]), close(out[1]), close(err[1]);
  Worker w;
  w.pid = pid;
  w.in_fd = in[1], w.out_fd = out[0], w.err_fd = err[0];
  set_nonblocking(w.in_fd), set_nonblocking(w.out_fd), set_nonblocking(w.err_fd);
  w.tag = tag;
  w.started = steady_seconds();
  w.request = std::move(request);
  workers_.push_back(std::move(w));
}

std::vector<WorkerOutcome> WorkerPool::poll(int timeout_ms) {
  std::vector<pollfd> fds;
  for (auto& w : workers_) {
    if (w.in_fd >= 0) fds.push_back({w.in_fd, POLLOUT, 0});
    if (w.out_fd >= 0) fds.push_back({w.out_fd, POLLIN, 0});
    if (w.err_fd >= 0) fds.push_back({w.err_fd, POLLIN, 0});
  }
  if (!fds.empty() && ::poll(fds.data(), fds.size(), timeout_ms) < 0 && errno != EINTR)
    throw std::runtime_error(std::string("poll: ") + std::strerror(errno));
  if (fds.empty()) usleep(static_cast<useconds_t>(std::min(timeout_ms, 20)) * 1000);

  std::vector<WorkerOutcome> ended;
  for (auto it = workers_.begin(); it != workers_.end();) {
    Worker& w = *it;
    if (w.in_fd >= 0) {
      while (w.written < w.request.size()) {
        const ssize_t k = write(w.in_fd, w.request.data() + w.written, w.request.size() - w.written);
        if (k > 0) w.written += static_cast<size_t>(k);
        else break;
      }
      if (w.written >= w.request.size()) { close(w.in_fd); w.in_fd = -1; }
    }
    drain(w.out_fd, w.out);
    drain(w.err_fd, w.err);
    if (case_timeout_ > 0 && !w.timed_out && steady_seconds() - w.started > case_timeout_) {
      w.timed_out = true;
      kill(w.pid, SIGKILL);
    }
    int status = 0;
    // Both output pipes at end of file: the worker is exiting, so the wait is short.
    if (w.out_fd < 0 && w.err_fd < 0 && waitpid(w.pid, &status, 0) == w.pid) {
      if (w.in_fd >= 0) close(w.in_fd);
      ended.push_back({w.tag, std::move(w.out), std::move(w.err), status, w.timed_out, steady_seconds() - w.started});
      it = workers_.erase(it);
      continue;
    }
    ++it;
  }
  return ended;
}

std::vector<WorkerOutcome> WorkerPool::stop() {
  for (auto& w : workers_) kill(w.pid, SIGTERM);
  const double deadline = steady_seconds() + kTermGraceSeconds;
  std::vector<WorkerOutcome> ended;
  for (auto& w : workers_) {
    int status = 0;
    while (waitpid(w.pid, &status, WNOHANG) == 0) {
      if (steady_seconds() > deadline) { kill(w.pid, SIGKILL); waitpid(w.pid, &status, 0); break; }
      usleep(20000);
    }
    drain(w.out_fd, w.out);
    drain(w.err_fd, w.err);
    close_all(w.in_fd, w.out_fd, w.err_fd);
    ended.push_back({w.tag, std::move(w.out), std::move(w.err), status, w.timed_out, steady_seconds() - w.started});
  }
  workers_.clear();
  return ended;
}

}  // namespace motopt::study
