#include "signals.hpp"

#include <signal.h>

namespace imurt::cli {
namespace {

std::atomic<bool> g_stop{false};
std::atomic<bool> g_reload{false};
static_assert(std::atomic<bool>::is_always_lock_free, "signal handlers may only touch lock-free atomics");

extern "C" void on_stop_signal(int) {
  g_stop.store(true, std::memory_order_relaxed);
}
extern "C" void on_reload_signal(int) {
  g_reload.store(true, std::memory_order_relaxed);
}

void set_handler(int sig, void (*handler)(int)) noexcept {
  struct sigaction sa {};
  sa.sa_handler = handler;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART (signals.hpp)
  sigaction(sig, &sa, nullptr);
}

}  // namespace

void install_signal_handlers(const SignalOptions& options) noexcept {
  set_handler(SIGINT, on_stop_signal);
  set_handler(SIGTERM, on_stop_signal);
  if (options.reload) set_handler(SIGHUP, on_reload_signal);
  if (options.ignore_sigpipe) set_handler(SIGPIPE, SIG_IGN);
}

const std::atomic<bool>& stop_flag() noexcept {
  return g_stop;
}

bool stop_signal_received() noexcept {
  return g_stop.load(std::memory_order_relaxed);
}

bool take_reload_request() noexcept {
  return g_reload.exchange(false, std::memory_order_relaxed);
}

}  // namespace imurt::cli
