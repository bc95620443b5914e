#pragma once
// One function per subcommand; main.cpp only wires CLI11 to them.
#include <CLI/CLI.hpp>

namespace motopt::cli {

/// Exit statuses (README "Errors and exit statuses"; 130 is motopt::kExitStopped).
inline constexpr int kExitInternal = 1;    // a bug: an error that is not the input's
inline constexpr int kExitInput = 2;       // bad input: usage, file, key, value, SQL
inline constexpr int kExitCaseFailed = 3;  // solve/run: a case has no result (crash, timeout, error)
inline constexpr int kExitNotOptimal = 4;  // --strict: a case ended without Ipopt's success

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
void add_view_command(CLI::App& app);
void add_merge_command(CLI::App& app);
void add_keys_command(CLI::App& app);

}  // namespace motopt::cli
