// SocketCAN raw socket link (link.hpp). Linux only: linux/can.h, linux/can/raw.h, linux/can/error.h.
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "imurt/can_source/link.hpp"

namespace imurt::can_source {

// The decoder's error classes are the kernel's (can.hpp keeps OS headers out of the pure component).
static_assert(can::kErrTxTimeout == CAN_ERR_TX_TIMEOUT && can::kErrLostArbitration == CAN_ERR_LOSTARB &&
              can::kErrController == CAN_ERR_CRTL && can::kErrProtocol == CAN_ERR_PROT &&
              can::kErrTransceiver == CAN_ERR_TRX && can::kErrNoAck == CAN_ERR_ACK &&
              can::kErrBusOff == CAN_ERR_BUSOFF && can::kErrBusError == CAN_ERR_BUSERROR &&
              can::kErrRestarted == CAN_ERR_RESTARTED);
static_assert(can::kCtrlRxPassive == CAN_ERR_CRTL_RX_PASSIVE && can::kCtrlTxPassive == CAN_ERR_CRTL_TX_PASSIVE &&
              can::kCtrlRxWarning == CAN_ERR_CRTL_RX_WARNING && can::kCtrlTxWarning == CAN_ERR_CRTL_TX_WARNING);
static_assert(can::kErrFlag == CAN_ERR_FLAG && can::kErrMask == CAN_ERR_MASK && can::kEffMask == CAN_EFF_MASK &&
              can::kSffMask == CAN_SFF_MASK);

namespace {

Nanoseconds clock_ns(clockid_t id) noexcept {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<Nanoseconds>(ts.tv_sec) * 1'000'000'000LL + ts.tv_nsec;
}

bool is_down(int e) noexcept {
  return e == ENETDOWN || e == ENODEV || e == ENXIO || e == ENETUNREACH;
}

}  // namespace

Nanoseconds realtime_now() noexcept {
  return clock_ns(CLOCK_REALTIME);
}

const char* to_string(LinkStatus s) noexcept {
  switch (s) {
    case LinkStatus::kOk:
      return "ok";
    case LinkStatus::kTimeout:
      return "timeout";
    case LinkStatus::kDown:
      return "down";
    case LinkStatus::kError:
      return "error";
  }
  return "?";
}

std::vector<std::uint32_t> node_ids(const can::CanConfig& cfg) {
  std::vector<std::uint32_t> ids;
  ids.reserve(can::kFramesPerCycle + 1);
  for (int j = 0; j < can::kFramesPerCycle; ++j) ids.push_back(can::frame_id(cfg, j));
  ids.push_back(can::heartbeat_id(cfg));
  return ids;
}

SocketCanLink::SocketCanLink(std::string iface, SocketCanOptions opt)
    : iface_(std::move(iface)), opt_(std::move(opt)) {}

Status SocketCanLink::open() {
  close();
  if (iface_.empty() || iface_.size() >= IFNAMSIZ)
    return fail("'" + iface_ + "': expected a CAN interface name of 1.." + std::to_string(IFNAMSIZ - 1) +
                " characters (e.g. can0, vcan0)");
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    const int e = errno;
    std::string hint;
    if (e == EAFNOSUPPORT || e == EPROTONOSUPPORT)
      hint = " (this kernel has no SocketCAN: load the can and can-raw modules, or run on a kernel that has them)";
    return fail(iface_ + ": cannot open a SocketCAN raw socket: " + std::strerror(e) + hint, e);
  }
  auto bail = [&](const std::string& what) -> Status {
    const int e = errno;
    ::close(fd);
    return fail(iface_ + ": " + what + ": " + std::strerror(e), e);
  };
  ifreq ifr{};
  std::memcpy(ifr.ifr_name, iface_.c_str(), iface_.size() + 1);
  if (::ioctl(fd, SIOCGIFINDEX, &ifr) < 0) return bail("no such CAN interface");
  if (!opt_.ids.empty()) {
    std::vector<can_filter> filters;
    for (std::uint32_t id : opt_.ids)
      filters.push_back({id & CAN_SFF_MASK, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG});
    if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, filters.data(),
                     static_cast<socklen_t>(filters.size() * sizeof(can_filter))) < 0)
      return bail("CAN_RAW_FILTER");
  }
  if (opt_.error_frames) {
    const can_err_mask_t mask = CAN_ERR_MASK;
    if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &mask, sizeof mask) < 0) return bail("CAN_RAW_ERR_FILTER");
  }
  const int on = 1;
  if (::setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on) < 0) return bail("SO_TIMESTAMPNS");
  if (opt_.rcvbuf_bytes > 0 &&
      ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &opt_.rcvbuf_bytes, sizeof opt_.rcvbuf_bytes) < 0)
    return bail("SO_RCVBUF");
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifr.ifr_ifindex;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0) return bail("cannot bind");
  fd_ = fd;
  return {};
}

void SocketCanLink::close() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

LinkResult SocketCanLink::read(std::span<can::Frame> out, Nanoseconds deadline_ns) noexcept {
  constexpr std::size_t kBatch = 16;
  LinkResult r;
  if (fd_ < 0) return {LinkStatus::kDown, 0, EBADF};
  const std::size_t want = out.size() < kBatch ? out.size() : kBatch;
  // Fixed buffers on the stack: no allocation per read.
  can_frame frames[kBatch];
  iovec iov[kBatch];
  mmsghdr msgs[kBatch];
  alignas(cmsghdr) char ctrl[kBatch][CMSG_SPACE(sizeof(timespec))];
  for (;;) {
    const Nanoseconds now = monotonic_now();
    if (now >= deadline_ns) return {LinkStatus::kTimeout, 0, 0};
    pollfd pfd{fd_, POLLIN, 0};
    const Nanoseconds wait = deadline_ns - now;
    const timespec rel{static_cast<time_t>(wait / 1'000'000'000LL), static_cast<long>(wait % 1'000'000'000LL)};
    const int pr = ::ppoll(&pfd, 1, &rel, nullptr);
    if (pr < 0) {
      if (errno == EINTR) continue;
      return {LinkStatus::kError, 0, errno};
    }
    if (pr == 0) return {LinkStatus::kTimeout, 0, 0};
    if (pfd.revents & (POLLHUP | POLLNVAL)) return {LinkStatus::kDown, 0, ENODEV};
    for (std::size_t i = 0; i < want; ++i) {
      iov[i] = {&frames[i], sizeof(can_frame)};
      msgs[i] = {};
      msgs[i].msg_hdr.msg_iov = &iov[i];
      msgs[i].msg_hdr.msg_iovlen = 1;
      msgs[i].msg_hdr.msg_control = ctrl[i];
      msgs[i].msg_hdr.msg_controllen = sizeof ctrl[i];
    }
    const int n = ::recvmmsg(fd_, msgs, static_cast<unsigned>(want), MSG_DONTWAIT, nullptr);
    if (n < 0) {
      const int e = errno;
      if (e == EAGAIN || e == EINTR) continue;
      return {is_down(e) ? LinkStatus::kDown : LinkStatus::kError, 0, e};
    }
    const Nanoseconds real = clock_ns(CLOCK_REALTIME);
    const Nanoseconds to_mono = keep_realtime_ ? 0 : clock_ns(CLOCK_MONOTONIC) - real;
    std::size_t k = 0;
    for (int i = 0; i < n; ++i) {
      if (msgs[i].msg_len < sizeof(can_frame)) continue;  // not a classic frame (CAN FD is not enabled)
      const can_frame& cf = frames[i];
      can::Frame& f = out[k++];
      f = can::Frame{};
      f.err = (cf.can_id & CAN_ERR_FLAG) != 0;
      f.ext = !f.err && (cf.can_id & CAN_EFF_FLAG) != 0;
      f.rtr = (cf.can_id & CAN_RTR_FLAG) != 0;
      f.id = f.err ? cf.can_id & CAN_ERR_MASK : (f.ext ? cf.can_id & CAN_EFF_MASK : cf.can_id & CAN_SFF_MASK);
      f.len = cf.len > 8 ? 8 : cf.len;
      std::memcpy(f.data.data(), cf.data, 8);
      Nanoseconds t = real;
      for (cmsghdr* c = CMSG_FIRSTHDR(&msgs[i].msg_hdr); c != nullptr; c = CMSG_NXTHDR(&msgs[i].msg_hdr, c)) {
        if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
          timespec ts{};
          std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
          t = static_cast<Nanoseconds>(ts.tv_sec) * 1'000'000'000LL + ts.tv_nsec;
        }
      }
      f.rx_time_ns = t + to_mono;
    }
    if (k == 0) continue;
    r.frames = k;
    return r;
  }
}

LinkResult SocketCanLink::write(const can::Frame& f) noexcept {
  if (fd_ < 0) return {LinkStatus::kDown, 0, EBADF};
  can_frame cf{};
  cf.can_id = f.err ? (f.id & CAN_ERR_MASK) | CAN_ERR_FLAG
                    : (f.ext ? (f.id & CAN_EFF_MASK) | CAN_EFF_FLAG : f.id & CAN_SFF_MASK);
  if (f.rtr) cf.can_id |= CAN_RTR_FLAG;
  cf.len = f.len > 8 ? 8 : f.len;
  std::memcpy(cf.data, f.data.data(), 8);
  for (;;) {
    const ssize_t w = ::write(fd_, &cf, sizeof cf);
    if (w == static_cast<ssize_t>(sizeof cf)) return {LinkStatus::kOk, 1, 0};
    const int e = w < 0 ? errno : EIO;
    if (e == EINTR) continue;
    if (e == ENOBUFS || e == EAGAIN) return {LinkStatus::kTimeout, 0, e};  // tx queue full: the frame is lost
    return {is_down(e) ? LinkStatus::kDown : LinkStatus::kError, 0, e};
  }
}

}  // namespace imurt::can_source
