#pragma once
// One function per subcommand; main.cpp only wires CLI11 to them.
#include <CLI/CLI.hpp>

namespace motopt::cli {

void add_dynamics_command(CLI::App& app);
void add_solve_command(CLI::App& app);

}  // namespace motopt::cli
