// motopt solve: one case → Ipopt → result JSON + trajectory CSV.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <thread>

#include "cli/commands.hpp"
#include "cli/output.hpp"
#include "model/errors.hpp"
#include "problem/case.hpp"
#include "solver/solve.hpp"

namespace motopt::cli {
namespace {

struct SolveCommandOptions {
  std::string case_file;
  std::vector<std::string> overrides;
  std::string out_dir;
  double rate = 100.0;
  int threads = 0;
  bool quiet = false;
};

void run_solve(const SolveCommandOptions& o) {
  if (!(o.rate > 0.0) || !std::isfinite(o.rate)) throw InputError("--rate: must be a positive number of Hz");
  problem::Case c = problem::load_case(o.case_file, o.overrides);
  if (o.threads < 0) throw InputError("--threads: must be ≥ 1");
  // One solve alone may use every core (per-instant dynamics and Hessian columns in parallel; the
  // result does not depend on the thread count).
  c.threads = o.threads > 0 ? o.threads : std::max(1u, std::thread::hardware_concurrency());
  const Model model = solver::load_case_model(c);
  solver::SolveOptions opts;
  if (!o.quiet) {
    opts.on_iteration = [](const solver::IterationLog& it) {
      std::fprintf(stderr, "iter %4d%s  objective %.6e  inf_pr %.2e  inf_du %.2e  mu %.1e  %.2f s\n", it.iter,
                   it.restoration ? "r" : " ", it.objective, it.inf_pr, it.inf_du, it.mu, it.wall);
    };
  }
  const solver::SolveResult r = solver::solve(c, model, opts);
  problem::MotionProblem problem(c, model);
  const std::string stem = std::filesystem::path(o.case_file).stem().string();
  const std::string dir = o.out_dir.empty() ? "results/" + stem : o.out_dir;
  std::filesystem::create_directories(dir);
  write_result_json(dir + "/result.json", c, model, r);
  write_trajectory_csv(dir + "/trajectory.csv", model, problem.sample(r.x.data(), o.rate));
  print_result_summary(std::cout, c, r);
  std::cout << "wrote " << dir << "/result.json and " << dir << "/trajectory.csv\n";
}

}  // namespace

void add_solve_command(CLI::App& app) {
  auto o = std::make_shared<SolveCommandOptions>();
  CLI::App* sub = app.add_subcommand("solve", "Solve one case file with Ipopt; write result.json and trajectory.csv");
  sub->add_option("case", o->case_file, "CASE.toml")->required();
  sub->add_option("--set", o->overrides, "override a case key: KEY=VALUE (TOML value), repeatable");
  sub->add_option("--out", o->out_dir, "output directory (default results/<case name>)");
  sub->add_option("--rate", o->rate, "trajectory CSV sample rate, Hz")->capture_default_str();
  sub->add_option("--threads", o->threads, "OpenMP threads (default: all cores; overrides solver.threads)");
  sub->add_flag("--quiet", o->quiet, "no progress line per Ipopt iteration");
  sub->callback([o] { run_solve(*o); });
}

}  // namespace motopt::cli
