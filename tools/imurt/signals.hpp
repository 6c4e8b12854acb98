// Signal handling of the imurt executable: SIGINT and SIGTERM (and SIGHUP for the streaming daemon) set lock-free
// flags instead of ending the process, and the commands' loops poll them. Libraries never install handlers: a
// command hands them the flag (sim::RunOptions::stop) or polls it and calls their request_stop().
#pragma once

#include <atomic>

namespace imurt::cli {

struct SignalOptions {
  /// SIGHUP sets the reload flag instead of terminating the process: the daemon convention for "re-read your
  /// configuration" (imurt stream re-reads its --calib file).
  bool reload = false;
  /// Ignore SIGPIPE: a write to a closed pipe fails with EPIPE instead of killing the process.
  bool ignore_sigpipe = false;
};

/// The one installer: SIGINT and SIGTERM set the stop flag, plus what options asks for. No SA_RESTART: blocking calls
/// return EINTR, so the loops see a flag at once (the driver retries on EINTR). Call it from the command's thread
/// before it starts waiting.
void install_signal_handlers(const SignalOptions& options = {}) noexcept;

/// Set by SIGINT/SIGTERM; never cleared. For code that polls a flag itself (the simulator's run loop).
[[nodiscard]] const std::atomic<bool>& stop_flag() noexcept;
[[nodiscard]] bool stop_signal_received() noexcept;

/// True once for any number of SIGHUPs since the last call (they coalesce). Poll it from a control or consumer
/// thread, never the RT one.
[[nodiscard]] bool take_reload_request() noexcept;

}  // namespace imurt::cli
