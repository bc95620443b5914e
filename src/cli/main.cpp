// motopt command line: a thin layer over the library. Bad input → one line on stderr, exit 2.
#include <cstdio>
#include <iostream>

#include <CLI/CLI.hpp>

#include "cli/commands.hpp"
#include "model/errors.hpp"
#include "motopt/version.hpp"

int main(int argc, char** argv) {
  CLI::App app{"motopt — energy-optimal robot motions and parameter studies"};
  app.set_version_flag("--version", std::string(motopt::kVersion) + " (" + motopt::kGitCommit + ")");
  app.require_subcommand(1);
  motopt::cli::add_dynamics_command(app);
  motopt::cli::add_solve_command(app);
  motopt::cli::add_plan_command(app);
  motopt::cli::add_run_command(app);
  motopt::cli::add_worker_command(app);
  motopt::cli::add_query_command(app);
  motopt::cli::add_show_command(app);
  motopt::cli::add_export_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const motopt::cli::ExitCode& e) {
    return e.code;
  } catch (const CLI::ParseError& e) {
    std::cerr << "motopt: error: " << e.what() << "\n";
    return 2;
  } catch (const motopt::InputError& e) {
    std::cerr << "motopt: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "motopt: internal error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
