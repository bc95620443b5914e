#pragma once
// SIGINT/SIGTERM as a request to stop: the handler only records the signal, and long loops (the
// study runner, an Ipopt solve, a query) poll it and end cleanly, so the command exits 130 with
// every finished result kept.
#include <signal.h>

namespace motopt {

/// Exit status of a command stopped by SIGINT or SIGTERM (128 + SIGINT, the shell's convention).
inline constexpr int kExitStopped = 130;

/// Installs the recording handler for SIGINT and SIGTERM (no SA_RESTART, so blocking calls such
/// as poll() return EINTR). Idempotent; a signal recorded before stays recorded.
void install_stop_handlers();

/// The signal that asked motopt to stop (SIGINT or SIGTERM), 0 when none.
int stop_signal();

/// {SIGINT, SIGTERM}, for sigprocmask: held while no handler of theirs may run.
sigset_t stop_signal_set();

}  // namespace motopt
