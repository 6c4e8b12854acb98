// The simulator and the CLI as child processes for the hil tests (test::Process, process.hpp): `imurt sim --pty ...`
// (or `--connect SOCKET`), or any `imurt` command run to completion.
//
//   imurt::test::SimProcess sim;
//   ASSERT_TRUE(sim.start({"--rate", "100", "--duration", "0"})) << sim.first_line();  // waits for "pty: ..."
//   auto r = imurt::test::run_cli({"stream", "--port", sim.pty(), "--duration", "1"});    // exit code, out, err
//
// Header-only; needs IMURT_CLI (the imurt executable, set by the hil CMakeLists). Deadlines are generous on purpose
// (sanitizer builds run 3-10x slower): they bound a hang, they do not measure anything.
#pragma once

#include <string>
#include <vector>

#include "process.hpp"

#ifndef IMURT_CLI
#error "sim_process.hpp needs IMURT_CLI, the path of the imurt executable (see tests/hil/*/CMakeLists.txt)"
#endif

namespace imurt::test {

/// `imurt sim --pty ARGS` as a separate process. start() waits for the simulator's first stdout line,
/// "pty: /dev/pts/N" (printed once the slave and any --link symlink exist); later lines (a reappearing device prints
/// a new one) come from read_line().
class SimProcess : public Process {
 public:
  /// args: what follows `imurt sim --pty`. False (first_line() says what came instead) if no pty line came within
  /// timeout_ms, e.g. when the simulator refused its arguments and exited.
  bool start(const std::vector<std::string>& args, int timeout_ms = 20000, Stderr err = Stderr::kInherit) {
    return start_with({"--pty"}, "pty: ", args, timeout_ms, err);
  }
  /// `imurt sim --connect SOCKET ARGS`: waits for "connected: SOCKET" (pty() is then the socket's path).
  bool start_on_socket(const std::string& socket, const std::vector<std::string>& args, int timeout_ms = 20000,
                       Stderr err = Stderr::kInherit) {
    return start_with({"--connect", socket}, "connected: ", args, timeout_ms, err);
  }
  [[nodiscard]] const std::string& first_line() const noexcept { return first_line_; }
  /// The slave's path, e.g. /dev/pts/3 (with --link the symlink is the stable name across reappearances).
  [[nodiscard]] const std::string& pty() const noexcept { return pty_; }

 private:
  bool start_with(std::vector<std::string> argv, const std::string& ready, const std::vector<std::string>& args,
                  int timeout_ms, Stderr err) {
    argv.insert(argv.begin(), {IMURT_CLI, "sim"});
    argv.insert(argv.end(), args.begin(), args.end());
    if (!Process::start(argv, err)) return false;
    first_line_ = read_line(timeout_ms);
    if (first_line_.rfind(ready, 0) != 0) return false;
    pty_ = first_line_.substr(ready.size());
    return true;
  }

  std::string first_line_, pty_;
};

struct CliResult {
  int exit_code = -1;  ///< exit code, 128 + signal when killed (e.g. by the deadline), -1 if it could not start
  std::string out, err;
};

/// Runs `imurt ARGS` to completion, stdout and stderr collected apart (merged into out with Stderr::kMerge);
/// SIGKILL after timeout_ms.
inline CliResult run_cli(const std::vector<std::string>& args, int timeout_ms = 120000, Stderr err = Stderr::kPipe) {
  std::vector<std::string> argv = {IMURT_CLI};
  argv.insert(argv.end(), args.begin(), args.end());
  Process p;
  CliResult r;
  if (!p.start(argv, err == Stderr::kInherit ? Stderr::kPipe : err)) return r;
  r.exit_code = p.stop(0, timeout_ms);
  r.out = p.out();
  r.err = p.err();
  return r;
}

}  // namespace imurt::test
