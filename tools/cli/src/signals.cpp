#include "sail/cli/signals.hpp"

#include <csignal>

namespace sail::cli {

namespace {

std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free, "the signal handler may only touch a lock-free atomic");

extern "C" void on_stop_signal(int) { g_stop = true; }

}  // namespace

std::atomic<bool>& stop_requested() { return g_stop; }

void stop_on_signals(const StopSignalOptions& options) {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  if (options.restart_calls) sa.sa_flags = SA_RESTART;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  if (options.ignore_sigpipe) std::signal(SIGPIPE, SIG_IGN);
}

}  // namespace sail::cli
