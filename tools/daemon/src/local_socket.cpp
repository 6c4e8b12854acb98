// The daemon's local socket (local_socket.hpp).
#include "imurt/daemon/local_socket.hpp"

#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace imurt::daemon {

LocalSocket::~LocalSocket() {
  for (Client& c : clients_) ::close(c.fd);
  if (listen_fd_ >= 0) {
    ::close(listen_fd_);
    ::unlink(path_.c_str());
  }
}

Status LocalSocket::open(const std::string& path) {
  sockaddr_un addr{};
  if (path.size() >= sizeof addr.sun_path)
    return fail("socket " + path + ": path longer than " + std::to_string(sizeof addr.sun_path - 1) + " bytes");
  addr.sun_family = AF_UNIX;
  std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) return fail("socket " + path + ": " + std::strerror(errno), errno);
  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0 && S_ISSOCK(st.st_mode)) ::unlink(path.c_str());  // a previous run's
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0 || ::listen(fd, 16) != 0) {
    const int e = errno;
    ::close(fd);
    return fail("socket " + path + ": " + std::strerror(e), e);
  }
  listen_fd_ = fd;
  path_ = path;
  return {};
}

void LocalSocket::broadcast(const std::string& text) {
  if (listen_fd_ < 0) return;
  for (;;) {
    const int c = ::accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (c < 0) break;  // EAGAIN: none waiting
    clients_.push_back({c, {}});
  }
  for (std::size_t i = 0; i < clients_.size();) {
    Client& c = clients_[i];
    c.pending += text;
    bool gone = false;
    while (!c.pending.empty()) {
      const ssize_t n = ::send(c.fd, c.pending.data(), c.pending.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
      if (n > 0) {
        c.pending.erase(0, static_cast<std::size_t>(n));
        continue;
      }
      gone = !(n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR));
      break;
    }
    if (!gone && c.pending.size() > kMaxPending) {
      gone = true;
      ++dropped_;
    }
    if (gone) {
      ::close(c.fd);
      clients_.erase(clients_.begin() + static_cast<std::ptrdiff_t>(i));
    } else {
      ++i;
    }
  }
}

LocalClient::~LocalClient() {
  if (fd_ >= 0) ::close(fd_);
}

Status LocalClient::connect(const std::string& path) {
  sockaddr_un addr{};
  if (path.size() >= sizeof addr.sun_path) return fail("socket " + path + ": path too long");
  addr.sun_family = AF_UNIX;
  std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
  fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0 || ::connect(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0)
    return fail("socket " + path + ": " + std::strerror(errno) + " (is imurtd running?)", errno);
  return {};
}

bool LocalClient::read_line(std::string& line, const std::atomic<bool>* stop_flag) {
  for (;;) {
    if (const std::size_t nl = buf_.find('\n'); nl != std::string::npos) {
      line.assign(buf_, 0, nl);
      buf_.erase(0, nl + 1);
      return true;
    }
    if (stop_flag != nullptr && stop_flag->load(std::memory_order_relaxed)) return false;
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, 100) <= 0) continue;  // timeout or EINTR: look at the stop flag
    char chunk[8192];
    const ssize_t n = ::read(fd_, chunk, sizeof chunk);
    if (n == 0 || (n < 0 && errno != EINTR && errno != EAGAIN)) return false;
    if (n > 0) buf_.append(chunk, static_cast<std::size_t>(n));
  }
}

}  // namespace imurt::daemon
