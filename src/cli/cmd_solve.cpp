// motopt solve: one case → Ipopt → result JSON + trajectory CSV.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <thread>

#include "cli/commands.hpp"
#include "cli/output.hpp"
#include "model/clock.hpp"
#include "model/errors.hpp"
#include "model/stop_signal.hpp"
#include "problem/case.hpp"
#include "solver/sensitivity.hpp"
#include "solver/solve.hpp"

namespace motopt::cli {
namespace {

struct SolveCommandOptions {
  std::string case_file;
  std::vector<std::string> overrides;
  std::vector<std::string> sensitivities;  // dotted fields whose dJ*/dθ is computed after the solve
  std::string out_dir;
  double rate = 100.0;
  int threads = 0;
  bool quiet = false, strict = false;
};

int run_solve(const SolveCommandOptions& o) {
  check_sample_rate(o.rate);
  problem::Case c = problem::load_case(o.case_file, o.overrides);
  check_threads_option(o.threads);
  // Checked before the solve: a field that cannot have a sensitivity is a usage error.
  for (const std::string& f : o.sensitivities)
    if (auto why = solver::sensitivity_field_problem(c, f)) throw InputError("--sensitivity " + f + ": " + *why);
  // One solve alone may use every core (per-instant dynamics and Hessian columns in parallel; the
  // result does not depend on the thread count).
  c.solver.threads = o.threads > 0 ? o.threads : std::max(1u, std::thread::hardware_concurrency());
  const Model model = solver::load_case_model(c);
  const std::string stem = std::filesystem::path(o.case_file).stem().string();
  const std::string dir = o.out_dir.empty() ? "results/" + stem : o.out_dir;
  make_output_folder(dir, o.out_dir.empty() ? "the output folder" : "--out");
  solver::SolveOptions opts;
  if (!o.quiet) {
    opts.on_iteration = [](const solver::IterationLog& it) {
      std::fprintf(stderr, "iter %4d%s  objective %.6e  inf_pr %.2e  inf_du %.2e  mu %.1e  %.2f s\n", it.iter,
                   it.restoration ? "r" : " ", it.objective, it.inf_pr, it.inf_du, it.mu, it.wall);
    };
  }
  opts.should_stop = [] { return stop_signal() != 0; };
  solver::SolveResult r;
  try {
    r = solver::solve(c, model, opts);
  } catch (const solver::SolveFailed& e) {
    std::fprintf(stderr, "motopt: error: %s: the solve failed: %s\n", o.case_file.c_str(), e.what());
    return kExitCaseFailed;
  }
  if (stop_signal()) {
    std::fprintf(stderr, "motopt: stopped by a signal after %d iterations; nothing written\n", r.iterations);
    return kExitStopped;
  }
  const double t_sensitivities = steady_seconds();
  r.sensitivities = solver::sensitivities(c, model, r, o.sensitivities);
  const double sensitivity_seconds = steady_seconds() - t_sensitivities;
  problem::MotionProblem problem(c, model);
  write_result_json(dir + "/result.json", c, model, r);
  write_trajectory_csv(dir + "/trajectory.csv", model, problem.sample(r.x.data(), o.rate));
  print_result_summary(std::cout, c, r);
  print_sensitivities(std::cout, r.sensitivities);
  if (!r.sensitivities.empty()) {
    char line[96];
    std::snprintf(line, sizeof line, "            (%zu field%s in %.3f s)\n", r.sensitivities.size(),
                  r.sensitivities.size() == 1 ? "" : "s", sensitivity_seconds);
    std::cout << line;
  }
  std::cout << "wrote " << dir << "/result.json and " << dir << "/trajectory.csv\n";
  if (!r.optimal) {
    std::fprintf(stderr, "motopt: %s: Ipopt ended with %s, not Optimal Solution Found%s\n", o.case_file.c_str(),
                 r.status.c_str(), o.strict ? " (--strict: exit 4)" : "");
    if (o.strict) return kExitNotOptimal;
  }
  return 0;
}

}  // namespace

void add_solve_command(CLI::App& app) {
  auto o = std::make_shared<SolveCommandOptions>();
  CLI::App* sub = app.add_subcommand("solve", "Solve one case file with Ipopt; write result.json and trajectory.csv");
  sub->add_option("case", o->case_file, "CASE.toml")->required();
  sub->add_option("--set", o->overrides, "override a case key: KEY=VALUE (TOML value), repeatable");
  sub->add_option("--out", o->out_dir, "output directory (default results/<case name>)");
  sub->add_option("--sensitivity", o->sensitivities,
                  "after the solve, dJ*/dθ of a case field (dotted path to a number, e.g. friction.cr), repeatable");
  sub->add_option("--rate", o->rate, "trajectory CSV sample rate, Hz (at most 10000)")->capture_default_str();
  sub->add_option("--threads", o->threads, "OpenMP threads (default: all cores; overrides solver.threads)");
  sub->add_flag("--quiet", o->quiet, "no progress line per Ipopt iteration");
  sub->add_flag("--strict", o->strict, "exit 4 when Ipopt ends without Optimal Solution Found");
  sub->callback([o] {
    if (const int code = run_solve(*o); code != 0) throw ExitCode{code};
  });
}

}  // namespace motopt::cli
