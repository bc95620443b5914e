#pragma once
// One function per subcommand; main.cpp only wires CLI11 to them.
#include <CLI/CLI.hpp>

namespace motopt::cli {

/// Thrown by a command to end motopt with a given exit status.
struct ExitCode {
  int code;
};

void add_dynamics_command(CLI::App& app);
void add_solve_command(CLI::App& app);
void add_plan_command(CLI::App& app);
void add_run_command(CLI::App& app);
void add_worker_command(CLI::App& app);
void add_query_command(CLI::App& app);
void add_show_command(CLI::App& app);
void add_export_command(CLI::App& app);

}  // namespace motopt::cli
