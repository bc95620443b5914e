#include "study/runner.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <map>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "model/clock.hpp"
#include "model/errors.hpp"
#include "model/stop_signal.hpp"
#include "solver/result_json.hpp"
#include "solver/sensitivity.hpp"

namespace motopt::study {
namespace {

constexpr const char* kResultMarker = "MOTOPT-RESULT ";
// A worker asked to stop (SIGTERM) gets this long before SIGKILL.
constexpr double kTermGraceSeconds = 2.0;

struct Worker {
  pid_t pid = -1;
  int in_fd = -1, out_fd = -1, err_fd = -1;
  int case_index = -1;
  double started = 0;
  std::string out, err, request;
  size_t written = 0;
  std::string warm_from;
  bool timed_out = false;
};

void set_nonblocking(int fd) { fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK); }

Worker spawn(const RunOptions& o, const std::string& request, int case_index) {
  int in[2], out[2], err[2];
  // O_CLOEXEC: no worker may inherit another worker's pipe ends (it would hold its stdin open).
  if (pipe2(in, O_CLOEXEC) || pipe2(out, O_CLOEXEC) || pipe2(err, O_CLOEXEC)) throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  const pid_t parent = getpid();
  // The stop signals are held across the fork: a SIGTERM the runner sends a worker that has not
  // yet reached its exec would otherwise run the runner's recording handler in the child and be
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
    // A worker dies with its runner (kill -9 of the runner leaves no orphan solving on).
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
    execl(o.worker_executable.c_str(), o.worker_executable.c_str(), "worker", static_cast<char*>(nullptr));
    _exit(127);
  }
  sigprocmask(SIG_SETMASK, &old_mask, nullptr);
  close(in[0]), close(out[1]), close(err[1]);
  Worker w;
  w.pid = pid;
  w.in_fd = in[1], w.out_fd = out[0], w.err_fd = err[0];
  set_nonblocking(w.in_fd), set_nonblocking(w.out_fd), set_nonblocking(w.err_fd);
  w.case_index = case_index;
  w.started = steady_seconds();
  w.request = request;
  return w;
}

std::string last_line(const std::string& s) {
  std::istringstream in(s);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return last;
}

std::string format_duration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  char buf[32];
  if (s < 10.0) {
    std::snprintf(buf, sizeof buf, "%.2fs", s);
    return buf;
  }
  const long t = std::lround(s);
  if (t >= 3600) std::snprintf(buf, sizeof buf, "%ldh%02ldm", t / 3600, (t % 3600) / 60);
  else if (t >= 60) std::snprintf(buf, sizeof buf, "%ldm%02lds", t / 60, t % 60);
  else std::snprintf(buf, sizeof buf, "%lds", t);
  return buf;
}

/// Index of the finished case of `c`'s grid nearest to it in the design's scaled space (Euclidean;
/// the first in study order among equals).
std::optional<int> nearest_finished(const Study& s, const StudyCase& c, const std::set<std::string>& finished) {
  std::optional<int> best;
  double best_d = 0;
  for (size_t i = 0; i < s.cases.size(); ++i) {
    const StudyCase& o = s.cases[i];
    if (o.grid != c.grid || o.hash == c.hash || !finished.count(o.hash)) continue;
    double d = 0;
    for (size_t a = 0; a < c.position.size() && a < o.position.size(); ++a)
      d += (c.position[a] - o.position[a]) * (c.position[a] - o.position[a]);
    if (!best || d < best_d) best = static_cast<int>(i), best_d = d;
  }
  return best;
}

}  // namespace

RunSummary run_cases(const Study& study, const std::vector<int>& todo, const std::vector<std::string>& finished_hashes,
                     const RunOptions& o, ResultSink& sink) {
  RunSummary summary;
  const double t0 = steady_seconds();
  std::set<std::string> finished(finished_hashes.begin(), finished_hashes.end());
  // A signal that arrived before (while the study was loaded) is kept: nothing is launched then.
  install_stop_handlers();
  struct sigaction old_pipe {}, ign {};
  ign.sa_handler = SIG_IGN;
  sigaction(SIGPIPE, &ign, &old_pipe);

  std::vector<Worker> running;
  size_t next = 0;
  double last_progress = 0;
  const bool tty = isatty(2);
  auto progress = [&](bool force) {
    if (!o.progress) return;
    const double t = steady_seconds();
    if (!force && t - last_progress < (tty ? 0.5 : 10.0)) return;
    last_progress = t;
    const int completed = summary.done + summary.failed;
    const double rate = completed > 0 ? completed / ((t - t0) / 60.0) : 0.0;
    const int left = static_cast<int>(todo.size()) - completed;
    const double eta = rate > 0 ? left / rate * 60.0 : NAN;
    std::fprintf(stderr, "%s[run] done %d | failed %d | running %zu | left %d | %.1f cases/min | ETA %s%s",
                 tty ? "\r" : "", summary.done, summary.failed, running.size(), left, rate,
                 format_duration(eta).c_str(), tty ? "   " : "\n");
    std::fflush(stderr);
  };

  auto launch = [&](int idx) {
    const StudyCase& c = study.cases[idx];
    nlohmann::json req = {{"case_toml", c.case_toml}, {"origin", study.file + " [" + c.grid + " #" + std::to_string(c.index) + "]"},
                          {"threads", o.threads_per_job}};
    req["sensitivities"] = c.sensitivity_fields;
    std::string warm_from;
    if (o.warm_start) {
      if (auto n = nearest_finished(study, c, finished)) {
        if (auto ws = sink.warm_start(study.cases[*n].hash)) {
          req["warm_start"] = {{"x", ws->x}, {"z_L", ws->z_L}, {"z_U", ws->z_U}, {"lambda", ws->lambda}};
          warm_from = study.cases[*n].hash;
        }
      }
    }
    sink.started(c);
    Worker w = spawn(o, req.dump() + "\n", idx);
    w.warm_from = warm_from;
    running.push_back(std::move(w));
  };

  auto finish = [&](Worker& w, int wait_status) {
    const StudyCase& c = study.cases[w.case_index];
    const double wall = steady_seconds() - w.started;
    const auto pos = w.out.find(kResultMarker);
    std::string reason;
    if (w.timed_out) {
      reason = "timeout after " + format_duration(wall) + " (limit " + format_duration(o.case_timeout) + ")";
    } else if (pos != std::string::npos) {
      try {
        const auto end = w.out.find('\n', pos);
        const auto j = nlohmann::json::parse(w.out.substr(pos + std::strlen(kResultMarker), end - pos - std::strlen(kResultMarker)));
        const solver::SolveResult r = solver::result_from_json(j);
        sink.finished(c, r, w.warm_from, wall);
        finished.insert(c.hash);
        ++summary.done;
        return;
      } catch (const std::exception& e) {
        reason = std::string("unreadable result from the worker: ") + e.what();
      }
    } else if (WIFSIGNALED(wait_status)) {
      reason = "worker killed by signal " + std::to_string(WTERMSIG(wait_status)) + " (" + strsignal(WTERMSIG(wait_status)) + ")";
    } else {
      // Exit status 0 without a result is MUMPS's Fortran STOP, not success.
      reason = "worker exited with status " + std::to_string(WEXITSTATUS(wait_status)) + " without a result";
    }
    const std::string err = last_line(w.err);
    if (!err.empty()) reason += ": " + err;
    sink.failed(c, reason, wall);
    ++summary.failed;
  };

  auto drain = [](int& fd, std::string& buf) {
    if (fd < 0) return;
    char chunk[65536];
    for (;;) {
      const ssize_t k = read(fd, chunk, sizeof chunk);
      if (k > 0) buf.append(chunk, static_cast<size_t>(k));
      else if (k == 0) { close(fd); fd = -1; return; }
      else if (errno == EINTR) continue;
      else return;  // EAGAIN
    }
  };

  while (!stop_signal() && (next < todo.size() || !running.empty())) {
    while (!stop_signal() && next < todo.size() && static_cast<int>(running.size()) < o.jobs) launch(todo[next++]);
    progress(false);

    std::vector<pollfd> fds;
    for (auto& w : running) {
      if (w.in_fd >= 0) fds.push_back({w.in_fd, POLLOUT, 0});
      if (w.out_fd >= 0) fds.push_back({w.out_fd, POLLIN, 0});
      if (w.err_fd >= 0) fds.push_back({w.err_fd, POLLIN, 0});
    }
    if (!fds.empty() && poll(fds.data(), fds.size(), 200) < 0 && errno != EINTR)
      throw std::runtime_error(std::string("poll: ") + std::strerror(errno));
    if (fds.empty()) usleep(20000);

    for (auto it = running.begin(); it != running.end();) {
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
      if (o.case_timeout > 0 && !w.timed_out && steady_seconds() - w.started > o.case_timeout) {
        w.timed_out = true;
        kill(w.pid, SIGKILL);
      }
      int status = 0;
      if (w.out_fd < 0 && w.err_fd < 0) {
        if (waitpid(w.pid, &status, 0) == w.pid) {
          if (w.in_fd >= 0) close(w.in_fd);
          finish(w, status);
          it = running.erase(it);
          progress(true);
          continue;
        }
      }
      ++it;
    }
  }

  if (stop_signal()) {
    summary.stopped_by_signal = true;
    for (auto& w : running) kill(w.pid, SIGTERM);
    const double deadline = steady_seconds() + kTermGraceSeconds;
    for (auto& w : running) {
      int status = 0;
      while (waitpid(w.pid, &status, WNOHANG) == 0) {
        if (steady_seconds() > deadline) { kill(w.pid, SIGKILL); waitpid(w.pid, &status, 0); break; }
        usleep(20000);
      }
      // A worker that had already sent its result keeps it: a finished solve is never lost.
      drain(w.out_fd, w.out);
      drain(w.err_fd, w.err);
      for (int fd : {w.in_fd, w.out_fd, w.err_fd}) if (fd >= 0) close(fd);
      if (w.out.find(kResultMarker) != std::string::npos && w.out.find('\n', w.out.find(kResultMarker)) != std::string::npos) {
        finish(w, status);
        continue;
      }
      sink.interrupted(study.cases[w.case_index]);
      ++summary.interrupted;
    }
    running.clear();
  }
  if (summary.stopped_by_signal || todo.empty()) progress(true);
  if (o.progress && tty) std::fprintf(stderr, "\n");
  sigaction(SIGPIPE, &old_pipe, nullptr);
  summary.wall = steady_seconds() - t0;
  return summary;
}

int worker_main() {
  std::string input((std::istreambuf_iterator<char>(std::cin)), std::istreambuf_iterator<char>());
  try {
    const auto req = nlohmann::json::parse(input);
    problem::Case c = parse_case_text(req.at("case_toml").get<std::string>(), req.at("origin").get<std::string>());
    c.solver.threads = std::max(1, req.value("threads", 1));
    const Model model = solver::load_case_model(c);
    solver::SolveOptions opts;
    if (req.contains("warm_start")) {
      const auto& w = req["warm_start"];
      opts.warm_start = solver::WarmStart{w.at("x").get<std::vector<double>>(), w.at("z_L").get<std::vector<double>>(),
                                          w.at("z_U").get<std::vector<double>>(), w.at("lambda").get<std::vector<double>>()};
    }
    solver::SolveResult r = solver::solve(c, model, opts);
    if (req.contains("sensitivities"))
      r.sensitivities = solver::sensitivities(c, model, r, req["sensitivities"].get<std::vector<std::string>>());
    std::cout << kResultMarker << solver::result_to_json(r, model).dump() << "\n" << std::flush;
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "motopt worker: " << e.what() << "\n";
    return 3;
  }
}

}  // namespace motopt::study
