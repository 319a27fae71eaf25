// SIGINT and SIGTERM as a request to stop: the handler only sets a flag, which the
// program's loop reads and ends in order (closing logs, stopping servers).
#pragma once

#include <atomic>

namespace sail::cli {

struct StopSignalOptions {
  // Restart the system calls a signal interrupts (SA_RESTART, what std::signal installs)
  // instead of failing them with EINTR.
  bool restart_calls = false;
  // Ignore SIGPIPE, so a peer that hangs up is a write error rather than the program's end.
  bool ignore_sigpipe = false;
};

// The flag: false until SIGINT or SIGTERM arrives after stop_on_signals().
std::atomic<bool>& stop_requested();

// Installs the handler that sets stop_requested() for SIGINT and SIGTERM.
void stop_on_signals(const StopSignalOptions& options = {});

}  // namespace sail::cli
