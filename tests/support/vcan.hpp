// Virtual CAN interfaces for the `can` tier (a kernel with vcan, e.g. the VM of tests/vm/): create and delete a vcan
// link over rtnetlink (RTM_NEWLINK / RTM_DELLINK, IFLA_INFO_KIND "vcan") and set it up or down (SIOCSIFFLAGS).
// Needs CAP_NET_ADMIN. Header-only, no library beyond libc (links statically).
#pragma once

#include <linux/if_link.h>
#include <linux/netlink.h>
#include <linux/rtnetlink.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

namespace imurt::test {

namespace vcan_detail {

struct Request {
  nlmsghdr nh;
  ifinfomsg ifi;
  char attrs[256];
};

inline rtattr* add_attr(Request& r, unsigned short type, const void* data, std::size_t len) {
  auto* a = reinterpret_cast<rtattr*>(reinterpret_cast<char*>(&r) + NLMSG_ALIGN(r.nh.nlmsg_len));
  a->rta_type = type;
  a->rta_len = static_cast<unsigned short>(RTA_LENGTH(len));
  if (len > 0) std::memcpy(RTA_DATA(a), data, len);
  r.nh.nlmsg_len = NLMSG_ALIGN(r.nh.nlmsg_len) + RTA_ALIGN(a->rta_len);
  return a;
}

// Sends the request and returns the kernel's answer: 0, or the errno it refused with.
inline int talk(Request& r) {
  const int fd = ::socket(AF_NETLINK, SOCK_RAW | SOCK_CLOEXEC, NETLINK_ROUTE);
  if (fd < 0) return errno;
  sockaddr_nl kernel{};
  kernel.nl_family = AF_NETLINK;
  int result = 0;
  if (::sendto(fd, &r, r.nh.nlmsg_len, 0, reinterpret_cast<sockaddr*>(&kernel), sizeof kernel) < 0) {
    result = errno;
  } else {
    char buf[1024];
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    const auto* h = reinterpret_cast<const nlmsghdr*>(buf);
    if (n < 0) {
      result = errno;
    } else if (h->nlmsg_type == NLMSG_ERROR) {
      result = -reinterpret_cast<const nlmsgerr*>(NLMSG_DATA(h))->error;
    }
  }
  ::close(fd);
  return result;
}

inline Request link_request(unsigned short type, unsigned short flags, const std::string& name) {
  Request r{};
  r.nh.nlmsg_len = NLMSG_LENGTH(sizeof(ifinfomsg));
  r.nh.nlmsg_type = type;
  r.nh.nlmsg_flags = static_cast<unsigned short>(NLM_F_REQUEST | NLM_F_ACK | flags);
  r.ifi.ifi_family = AF_UNSPEC;
  add_attr(r, IFLA_IFNAME, name.c_str(), name.size() + 1);
  return r;
}

}  // namespace vcan_detail

/// Creates vcan interface `name` (0 when created or already there, else the errno).
inline int vcan_add(const std::string& name) {
  using namespace vcan_detail;
  Request r = link_request(RTM_NEWLINK, NLM_F_CREATE | NLM_F_EXCL, name);
  rtattr* info = add_attr(r, IFLA_LINKINFO, nullptr, 0);
  add_attr(r, IFLA_INFO_KIND, "vcan", 4);
  info->rta_len =
      static_cast<unsigned short>(reinterpret_cast<char*>(&r) + r.nh.nlmsg_len - reinterpret_cast<char*>(info));
  const int e = talk(r);
  return e == EEXIST ? 0 : e;
}

/// Deletes interface `name` (0, or the errno).
inline int vcan_del(const std::string& name) {
  vcan_detail::Request r = vcan_detail::link_request(RTM_DELLINK, 0, name);
  return vcan_detail::talk(r);
}

/// Sets interface `name` up or down (0, or the errno).
inline int link_set_up(const std::string& name, bool up) {
  const int fd = ::socket(AF_NETLINK, SOCK_RAW | SOCK_CLOEXEC, NETLINK_ROUTE);
  if (fd < 0) return errno;
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, name.c_str(), IFNAMSIZ - 1);
  int result = 0;
  if (::ioctl(fd, SIOCGIFFLAGS, &ifr) < 0) {
    result = errno;
  } else {
    if (up) {
      ifr.ifr_flags = static_cast<short>(ifr.ifr_flags | IFF_UP);
    } else {
      ifr.ifr_flags = static_cast<short>(ifr.ifr_flags & ~IFF_UP);
    }
    if (::ioctl(fd, SIOCSIFFLAGS, &ifr) < 0) result = errno;
  }
  ::close(fd);
  return result;
}

}  // namespace imurt::test
