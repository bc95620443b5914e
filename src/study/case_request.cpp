#include "study/case_request.hpp"

#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <iterator>
#include <sstream>

#include <nlohmann/json.hpp>

#include "solver/result_json.hpp"
#include "solver/sensitivity.hpp"

namespace motopt::study {
namespace {

std::string last_line(const std::string& s) {
  std::istringstream in(s);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return last;
}

}  // namespace

std::string worker_request(const Study& study, const StudyCase& c, int threads,
                           const std::optional<solver::WarmStart>& warm_start) {
  nlohmann::json req = {{"case_toml", c.case_toml}, {"origin", study.file + " [" + c.grid + " #" + std::to_string(c.index) + "]"},
                        {"threads", threads}};
  req["sensitivities"] = c.sensitivity_fields;
  if (warm_start)
    req["warm_start"] = {{"x", warm_start->x}, {"z_L", warm_start->z_L}, {"z_U", warm_start->z_U}, {"lambda", warm_start->lambda}};
  return req.dump() + "\n";
}

std::string with_threads(const std::string& request, int threads) {
  nlohmann::json req = nlohmann::json::parse(request);
  req["threads"] = threads;
  return req.dump() + "\n";
}

CaseOutcome read_outcome(const WorkerOutcome& w, double case_timeout) {
  const auto pos = w.out.find(kResultMarker);
  std::string reason;
  if (w.timed_out) {
    reason = "timeout after " + format_duration(w.wall) + " (limit " + format_duration(case_timeout) + ")";
  } else if (pos != std::string::npos) {
    try {
      const size_t start = pos + std::strlen(kResultMarker);
      const auto end = w.out.find('\n', pos);
      const auto j = nlohmann::json::parse(w.out.substr(start, end == std::string::npos ? end : end - start));
      return {solver::result_from_json(j), ""};
    } catch (const std::exception& e) {
      reason = std::string("unreadable result from the worker: ") + e.what();
    }
  } else if (WIFSIGNALED(w.wait_status)) {
    reason = "worker killed by signal " + std::to_string(WTERMSIG(w.wait_status)) + " (" + strsignal(WTERMSIG(w.wait_status)) + ")";
  } else {
    // Exit status 0 without a result is MUMPS's Fortran STOP, not success.
    reason = "worker exited with status " + std::to_string(WEXITSTATUS(w.wait_status)) + " without a result";
  }
  const std::string err = last_line(w.err);
  if (!err.empty()) reason += ": " + err;
  return {std::nullopt, reason};
}

bool has_result_line(const WorkerOutcome& w) {
  const auto pos = w.out.find(kResultMarker);
  return pos != std::string::npos && w.out.find('\n', pos) != std::string::npos;
}

WorkerOutcome compact(const WorkerOutcome& w) {
  WorkerOutcome c{w.tag, "", "", w.wait_status, w.timed_out, w.wall};
  if (const auto pos = w.out.find(kResultMarker); pos != std::string::npos) {
    const auto end = w.out.find('\n', pos);
    c.out = w.out.substr(pos, end == std::string::npos ? end : end - pos + 1);
  }
  if (const std::string err = last_line(w.err); !err.empty()) c.err = err + "\n";
  return c;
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
