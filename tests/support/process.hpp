// A child process for tests: started with posix_spawn, stdout (and stderr, when asked) on pipes the test reads
// without blocking forever, and a clean end (signal, wait, SIGKILL after a generous deadline) in the destructor, so a
// failing test leaves no process behind. Header-only. sim_process.hpp builds the simulator and CLI helpers on it.
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <string>
#include <thread>
#include <utility>
#include <vector>

extern char** environ;

namespace imurt::test {

/// Where a child's stderr goes.
enum class Stderr {
  kInherit,  ///< the test's own stderr (shows up in the ctest log)
  kPipe,     ///< a pipe of its own: err()
  kMerge,    ///< into the stdout pipe: out() holds both, in the order written
};

/// A child process with stdout (and optionally stderr) on pipes; stdin is /dev/null. One thread.
class Process {
 public:
  Process() = default;
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;
  ~Process() { (void)stop(SIGTERM); }

  /// Spawns argv (argv[0] is the program path). False if the process could not be started.
  bool start(const std::vector<std::string>& argv, Stderr err = Stderr::kInherit) {
    if (pid_ > 0 || argv.empty()) return false;
    int out_pipe[2] = {-1, -1}, err_pipe[2] = {-1, -1};
    if (::pipe2(out_pipe, O_CLOEXEC) != 0) return false;
    if (err == Stderr::kPipe && ::pipe2(err_pipe, O_CLOEXEC) != 0) {
      ::close(out_pipe[0]);
      ::close(out_pipe[1]);
      return false;
    }
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_adddup2(&fa, out_pipe[1], 1);  // dup2 clears O_CLOEXEC on the child's copy
    if (err == Stderr::kMerge) posix_spawn_file_actions_adddup2(&fa, out_pipe[1], 2);
    if (err == Stderr::kPipe) posix_spawn_file_actions_adddup2(&fa, err_pipe[1], 2);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    pid_t pid = -1;
    const int rc = ::posix_spawn(&pid, args[0], &fa, nullptr, args.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    ::close(out_pipe[1]);
    if (err_pipe[1] >= 0) ::close(err_pipe[1]);
    out_fd_ = out_pipe[0];
    err_fd_ = err_pipe[0];
    if (rc != 0) {
      close_fds();
      return false;
    }
    pid_ = pid;
    out_.clear();
    err_.clear();
    line_pos_ = 0;
    exited_ = false;
    status_ = 0;
    return true;
  }

  [[nodiscard]] pid_t pid() const noexcept { return pid_; }
  /// Everything read so far from stdout (and stderr with Stderr::kMerge) / from stderr (Stderr::kPipe).
  [[nodiscard]] const std::string& out() const noexcept { return out_; }
  [[nodiscard]] const std::string& err() const noexcept { return err_; }

  /// Reads what the pipes hold, waiting up to timeout_ms for the first byte. False when every pipe is at EOF.
  bool pump(int timeout_ms) {
    pollfd p[2];
    nfds_t n = 0;
    if (out_fd_ >= 0) p[n++] = {out_fd_, POLLIN, 0};
    if (err_fd_ >= 0) p[n++] = {err_fd_, POLLIN, 0};
    if (n == 0) return false;
    const int pr = ::poll(p, n, timeout_ms);
    if (pr < 0 && errno != EINTR) return false;
    for (nfds_t i = 0; i < n && pr > 0; ++i) {
      if ((p[i].revents & (POLLIN | POLLHUP | POLLERR)) == 0) continue;
      int& fd = p[i].fd == out_fd_ ? out_fd_ : err_fd_;
      std::string& text = p[i].fd == out_fd_ ? out_ : err_;
      char buf[4096];
      const ssize_t got = ::read(fd, buf, sizeof buf);
      if (got > 0) {
        text.append(buf, static_cast<std::size_t>(got));
      } else if (got == 0 || (errno != EINTR && errno != EAGAIN)) {
        ::close(fd);
        fd = -1;
      }
    }
    return out_fd_ >= 0 || err_fd_ >= 0;
  }

  /// The next line of stdout (without '\n'), waiting up to timeout_ms; what there is (possibly "") on timeout/EOF.
  std::string read_line(int timeout_ms) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    for (;;) {
      const std::size_t nl = out_.find('\n', line_pos_);
      if (nl != std::string::npos) {
        std::string line = out_.substr(line_pos_, nl - line_pos_);
        line_pos_ = nl + 1;
        return line;
      }
      const long left = ms_until(end);
      if (left <= 0 || !pump(static_cast<int>(std::min(left, 100L)))) {
        if (left > 0 && out_.find('\n', line_pos_) != std::string::npos) continue;  // EOF after a last full line
        std::string rest = out_.substr(line_pos_);
        line_pos_ = out_.size();
        return rest;
      }
    }
  }

  /// Waits up to timeout_ms until stderr (in_stderr, Stderr::kPipe) or stdout holds needle at or after `from`.
  /// Returns its position, or std::string::npos on timeout, EOF or exit without it.
  std::size_t wait_for_text(const std::string& needle, bool in_stderr, int timeout_ms, std::size_t from = 0) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    const std::string& text = in_stderr ? err_ : out_;
    for (;;) {
      const std::size_t at = text.find(needle, from);
      if (at != std::string::npos) return at;
      const long left = ms_until(end);
      if (left <= 0) return std::string::npos;
      if (!pump(static_cast<int>(std::min(left, 100L)))) return text.find(needle, from);  // EOF: nothing more comes
    }
  }

  /// True while the child has not exited (reaps it when it has; exit_code() then tells how).
  bool running() {
    if (pid_ <= 0 || exited_) return false;
    int st = 0;
    const pid_t r = ::waitpid(pid_, &st, WNOHANG);
    if (r == pid_) {
      exited_ = true;
      status_ = st;
      return false;
    }
    return r == 0;
  }

  /// Sends sig (0: none) to a running child. False if it is not running.
  bool signal(int sig) { return running() && (sig == 0 || ::kill(pid_, sig) == 0); }

  /// Waits up to timeout_ms for the child to exit, reading its output meanwhile (and the rest after it exits);
  /// SIGKILL when the deadline passes. Returns the exit code, 128 + signal if killed, -1 if never started.
  int wait(int timeout_ms) {
    if (pid_ <= 0) return -1;
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    while (running()) {
      if (std::chrono::steady_clock::now() >= end) {
        ::kill(pid_, SIGKILL);
        int st = 0;
        ::waitpid(pid_, &st, 0);
        exited_ = true;
        status_ = st;
        break;
      }
      if (!pump(20)) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    // The rest of the output (a grandchild holding the pipe open would only delay this by the short deadline).
    const auto drain_end = std::chrono::steady_clock::now() + std::chrono::seconds(2);
    while (std::chrono::steady_clock::now() < drain_end && pump(50)) {
    }
    close_fds();
    return exit_code();
  }

  /// signal(sig) then wait(timeout_ms): the exit code as wait() gives it (also when the child had already ended).
  int stop(int sig = SIGTERM, int timeout_ms = 30000) {
    if (pid_ <= 0) return -1;
    (void)signal(sig);
    const int code = wait(timeout_ms);
    pid_ = -1;
    return code;
  }

  /// After the child ended: its exit code, or 128 + the signal that killed it; -1 while running / not started.
  [[nodiscard]] int exit_code() const noexcept {
    if (!exited_) return -1;
    if (WIFEXITED(status_)) return WEXITSTATUS(status_);
    if (WIFSIGNALED(status_)) return 128 + WTERMSIG(status_);
    return -1;
  }

 private:
  static long ms_until(std::chrono::steady_clock::time_point end) {
    return static_cast<long>(
        std::chrono::duration_cast<std::chrono::milliseconds>(end - std::chrono::steady_clock::now()).count());
  }
  void close_fds() {
    if (out_fd_ >= 0) ::close(out_fd_);
    if (err_fd_ >= 0) ::close(err_fd_);
    out_fd_ = err_fd_ = -1;
  }

  pid_t pid_ = -1;
  bool exited_ = false;
  int status_ = 0;
  int out_fd_ = -1, err_fd_ = -1;
  std::string out_, err_;
  std::size_t line_pos_ = 0;  // read_line() cursor into out_
};

}  // namespace imurt::test
