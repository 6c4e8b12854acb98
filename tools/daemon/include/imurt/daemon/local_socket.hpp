// The daemon's local socket (docs/daemon.md, "Local socket"): a Unix stream socket that clients connect to and read
// JSON lines from (json_lines.hpp); read-only, like gpsd's. Non-blocking throughout: each client has a pending
// buffer; a client that reads slower than the stream until its buffer passes 1 MiB is disconnected (counted), so a
// stuck client never holds the daemon up. One control thread.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "imurt/core/expected.hpp"

namespace imurt::daemon {

class LocalSocket {
 public:
  LocalSocket() = default;
  ~LocalSocket();
  LocalSocket(const LocalSocket&) = delete;
  LocalSocket& operator=(const LocalSocket&) = delete;

  /// Binds and listens at path (a stale socket file there is replaced). The error names the path and errno.
  [[nodiscard]] Status open(const std::string& path);
  /// Accepts waiting clients, then sends text to every client (queued when it cannot take it now).
  void broadcast(const std::string& text);
  [[nodiscard]] std::size_t clients() const noexcept { return clients_.size(); }
  [[nodiscard]] std::uint64_t dropped_clients() const noexcept { return dropped_; }

 private:
  struct Client {
    int fd = -1;
    std::string pending;
  };
  static constexpr std::size_t kMaxPending = 1u << 20;
  int listen_fd_ = -1;
  std::string path_;
  std::vector<Client> clients_;
  std::uint64_t dropped_ = 0;
};

/// A client of the local socket (`imurt echo`, `imurt monitor`): one line at a time.
class LocalClient {
 public:
  LocalClient() = default;
  ~LocalClient();
  LocalClient(const LocalClient&) = delete;
  LocalClient& operator=(const LocalClient&) = delete;
  /// The error names the path and errno (e.g. "socket /run/imurt/imurt.sock: No such file or directory").
  [[nodiscard]] Status connect(const std::string& path);
  /// The next line without its '\n'; false when the daemon closed the connection (or stop_flag is set, checked
  /// every 100 ms).
  [[nodiscard]] bool read_line(std::string& line, const std::atomic<bool>* stop_flag = nullptr);

 private:
  int fd_ = -1;
  std::string buf_;
};

}  // namespace imurt::daemon
