// motopt command line: a thin layer over the library. Exit statuses (README "Errors and exit
// statuses"): 0 success, 1 internal error, 2 bad input, 3 a case failed, 4 --strict and a case
// not solved to Ipopt's success, 130 stopped by SIGINT/SIGTERM.
#include <signal.h>

#include <cstdio>
#include <cstring>
#include <string>
#include <iostream>

#include <CLI/CLI.hpp>

#include "cli/commands.hpp"
#include "model/errors.hpp"
#include "model/stop_signal.hpp"
#include "motopt/version.hpp"

namespace {

// Runs before any shared library's initializer (ELF .preinit_array): when motopt-core is started
// directly (not by the launcher), SIGINT and SIGTERM are held from then until main has installed
// its handlers, and delivered to them.
void hold_stop_signals() {
  const sigset_t stop = motopt::stop_signal_set();
  sigprocmask(SIG_BLOCK, &stop, nullptr);
}
__attribute__((section(".preinit_array"), used)) void (*const hold_stop_signals_at_start)() = hold_stop_signals;

void release_stop_signals() {
  const sigset_t stop = motopt::stop_signal_set();
  sigprocmask(SIG_UNBLOCK, &stop, nullptr);
}

/// An error message on one line: control characters (a newline in a --set value, say) escaped.
std::string one_line(const std::string& s) {
  std::string out;
  for (const unsigned char c : s) {
    if (c == '\n') out += "\\n";
    else if (c == '\r') out += "\\r";
    else if (c == '\t') out += "\\t";
    else if (c < 0x20 || c == 0x7f) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02x", c);
      out += hex;
    } else out += static_cast<char>(c);
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  // First of all: a signal from now on is a request to stop, answered with exit 130. A worker
  // keeps the default actions: its runner stops it with SIGTERM and decides on Ctrl-C itself.
  const bool worker = argc > 1 && std::strcmp(argv[1], "worker") == 0;
  if (!worker) motopt::install_stop_handlers();
  release_stop_signals();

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
  motopt::cli::add_view_command(app);
  motopt::cli::add_merge_command(app);
  motopt::cli::add_keys_command(app);
  int code = 0;
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const motopt::cli::ExitCode& e) {
    code = e.code;
  } catch (const CLI::ParseError& e) {
    // No subcommand, or an unknown one: the user needs the list of commands.
    if (app.get_subcommands().empty()) {
      const bool unknown = argc > 1 && argv[1][0] != '-';
      std::cerr << "motopt: error: " << one_line(unknown ? "unknown command '" + std::string(argv[1]) + "'" : e.what())
                << "\n\n" << app.help();
      return motopt::cli::kExitInput;
    }
    std::cerr << "motopt: error: " << one_line(e.what()) << "\n";
    return motopt::cli::kExitInput;
  } catch (const motopt::InputError& e) {
    std::cerr << "motopt: error: " << one_line(e.what()) << "\n";
    code = motopt::cli::kExitInput;
  } catch (const std::exception& e) {
    std::cerr << "motopt: internal error: " << one_line(e.what()) << "\n";
    code = motopt::cli::kExitInternal;
  }
  // What a command printed must have arrived (a full disk, say): a lost table is no success.
  std::cout.flush();
  std::fflush(stdout);
  if ((!std::cout || std::ferror(stdout)) && code == 0) {
    std::cerr << "motopt: error: standard output: writing failed\n";
    code = motopt::cli::kExitInput;
  }
  if (const int sig = motopt::stop_signal(); sig != 0 && code != motopt::kExitStopped && !worker) {
    std::cerr << "motopt: stopped by signal " << sig << " (" << strsignal(sig) << ")\n";
    return motopt::kExitStopped;
  }
  return code;
}
