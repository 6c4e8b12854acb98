// termios/poll and libserialport transports, and the selection between them.
#include "imurt/transport/transport.hpp"

#include <fcntl.h>
#include <libserialport.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <string>

#include "imurt/core/enum_names.hpp"

namespace imurt::transport {

const char* to_string(IoStatus s) noexcept {
  using enum IoStatus;
  static constexpr EnumNames<IoStatus, 4> kNames{
      {{kOk, "ok"}, {kTimeout, "timeout"}, {kEof, "hang-up"}, {kError, "error"}}};
  return enum_name(s, kNames);
}

bool is_absent(const Error& e) noexcept {
  return e.code == ENOENT || e.code == ENXIO || e.code == ENODEV;
}

bool is_supported_baud(std::uint32_t baud) noexcept {
  switch (baud) {
    case 9600:
    case 19200:
    case 38400:
    case 57600:
    case 115200:
    case 230400:
    case 256000:
    case 460800:
    case 921600:
      return true;
    default:
      return false;
  }
}

namespace {

// Errors that mean the device went away (unplugged USB adapter, closed pty master) rather than a failed call.
bool is_hangup_errno(int e) noexcept {
  return e == EIO || e == ENXIO || e == ENODEV || e == EPIPE || e == EBADF;
}

// `r` as it stands when the transfer stops: why, and the errno behind it (0 when none).
IoResult ended(IoResult r, IoStatus status, int error_code = 0) noexcept {
  r.status = status;
  r.error_code = error_code;
  return r;
}

// A read() or write() that failed with errno `e`: a hang-up errno ends the stream, any other is an error.
IoResult failed(IoResult r, int e) noexcept {
  return ended(r, is_hangup_errno(e) ? IoStatus::kEof : IoStatus::kError, e);
}

int poll_timeout_ms(Nanoseconds deadline_ns) noexcept {
  const Nanoseconds left = deadline_ns - monotonic_now();
  if (left <= 0) return 0;
  const Nanoseconds ms = (left + 999'999) / 1'000'000;
  return ms > INT_MAX ? INT_MAX : static_cast<int>(ms);
}

// A read() that returned n > 0 bytes into a buffer of `size`: the result, stamped now; `drained` tells whether the
// kernel buffer was emptied (the read returned less than it could take).
IoResult got_bytes(std::size_t n, std::size_t size, bool& drained) noexcept {
  IoResult r;
  r.status = IoStatus::kOk;
  r.bytes = n;
  r.host_time_ns = monotonic_now();
  drained = n < size;
  return r;
}

// Reads from a non-blocking fd, waiting with poll until data, hang-up or the deadline.
// `drained` (in/out): the previous read left the kernel buffer empty (it returned less than its buffer), so this
// one polls first instead of trying a read() that would only say EAGAIN: one syscall less per frame when frames
// arrive one at a time (400 Hz). A full read leaves it false: more bytes may wait, read at once.
IoResult fd_read(int fd, std::span<std::uint8_t> buf, Nanoseconds deadline_ns, bool& drained) noexcept {
  IoResult r;
  if (fd < 0) return ended(r, IoStatus::kError, EBADF);
  bool wait_first = drained;
  for (;;) {
    if (!wait_first) {
      const ssize_t n = ::read(fd, buf.data(), buf.size());
      if (n > 0) return got_bytes(static_cast<std::size_t>(n), buf.size(), drained);
      if (n == 0) return ended(r, IoStatus::kEof);  // a tty returns 0 after hang-up
      if (errno == EINTR) continue;
      if (errno != EAGAIN && errno != EWOULDBLOCK) return failed(r, errno);
    }
    wait_first = false;
    pollfd p{fd, POLLIN, 0};
    const int pr = ::poll(&p, 1, poll_timeout_ms(deadline_ns));
    if (pr < 0) {
      if (errno == EINTR) continue;
      return ended(r, IoStatus::kError, errno);
    }
    if (pr == 0) return ended(r, IoStatus::kTimeout);
    if ((p.revents & POLLIN) == 0 && (p.revents & (POLLHUP | POLLERR | POLLNVAL)) != 0)
      return ended(r, IoStatus::kEof, (p.revents & POLLNVAL) ? EBADF : EIO);
    // readable (possibly with POLLHUP: drain the remaining bytes first)
  }
}

IoResult fd_write(int fd, std::span<const std::uint8_t> bytes, Nanoseconds deadline_ns) noexcept {
  IoResult r;
  if (fd < 0) return ended(r, IoStatus::kError, EBADF);
  while (r.bytes < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + r.bytes, bytes.size() - r.bytes);
    if (n > 0) {
      r.bytes += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) return failed(r, errno);
    pollfd p{fd, POLLOUT, 0};
    const int pr = ::poll(&p, 1, poll_timeout_ms(deadline_ns));
    if (pr < 0 && errno == EINTR) continue;
    if (pr < 0) return ended(r, IoStatus::kError, errno);
    if (pr == 0) return ended(r, IoStatus::kTimeout);
    if (p.revents & (POLLHUP | POLLERR | POLLNVAL)) return ended(r, IoStatus::kEof, EIO);
  }
  r.status = IoStatus::kOk;
  return r;
}

speed_t to_speed(std::uint32_t baud) noexcept {
  switch (baud) {
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    case 460800:
      return B460800;
    case 921600:
      return B921600;
    default:
      return 0;  // 256000 has no termios constant (needs termios2/BOTHER); see open()
  }
}

std::string errno_text(int e) {
  return std::string(std::strerror(e));
}

}  // namespace

// ---- what both serial transports share ----------------------------------------------------------------------

std::string open_error(const std::string& path, int err) {
  std::string m = "cannot open " + path + ": " + errno_text(err);
  switch (err) {
    case ENOENT:
      return "serial port " + path + " does not exist";
    case EACCES:
    case EPERM:
      return m + " (add the user to the dialout group, or see the udev rule in docs/daemon.md)";
    case EBUSY:
      return m + " (another program has it open)";
    case ENXIO:
    case ENODEV:
      return m + " (no device behind it: unplugged?)";
    default:
      return m;
  }
}

namespace {

// The path with every symlink followed (a simulator's --link, /dev/serial/by-id/..., a udev /dev/imu); the path as
// given when it cannot be resolved (it does not exist yet).
std::string real_path(const std::string& path) {
  std::string target = path;
  if (char* real = ::realpath(path.c_str(), nullptr)) {
    target = real;
    std::free(real);
  }
  return target;
}

std::string tty_sysfs_name(const std::string& path) {
  const std::string target = real_path(path);
  const auto slash = target.rfind('/');
  return slash == std::string::npos ? target : target.substr(slash + 1);
}

bool read_int_file(const std::string& file, int& value) {
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  char buf[32] = {};
  const ssize_t n = ::read(fd, buf, sizeof buf - 1);
  ::close(fd);
  if (n <= 0) return false;
  char* end = nullptr;
  const long v = std::strtol(buf, &end, 10);
  if (end == buf) return false;
  value = static_cast<int>(v);
  return true;
}

}  // namespace

LatencyTimer apply_latency_timer(const std::string& path, int ms) {
  LatencyTimer t;
  const std::string attr = "/sys/class/tty/" + tty_sysfs_name(path) + "/device/latency_timer";
  if (!read_int_file(attr, t.before_ms)) return t;  // no such attribute: not a USB-serial bridge with a timer
  t.present = true;
  t.after_ms = t.before_ms;
  if (ms <= 0 || t.before_ms == ms) return t;
  const int fd = ::open(attr.c_str(), O_WRONLY | O_CLOEXEC);
  const std::string text = std::to_string(ms);
  if (fd < 0 || ::write(fd, text.data(), text.size()) != static_cast<ssize_t>(text.size())) {
    t.error = attr + ": " + errno_text(errno);
    if (fd >= 0) ::close(fd);
    return t;
  }
  ::close(fd);
  if (!read_int_file(attr, t.after_ms) || t.after_ms != ms)
    t.error = attr + ": reads " + std::to_string(t.after_ms) + " after writing " + text;
  return t;
}

std::string describe(const LatencyTimer& t, int wanted_ms) {
  if (!t.present) return {};
  std::string s = "FTDI latency timer ";
  if (!t.error.empty())
    return s + std::to_string(t.before_ms) + " ms (cannot set " + std::to_string(wanted_ms) + " ms: " + t.error + ")";
  if (t.after_ms != t.before_ms)
    return s + std::to_string(t.before_ms) + " ms -> " + std::to_string(t.after_ms) + " ms";
  return s + std::to_string(t.after_ms) + " ms";
}

namespace {

// The part of open() both transports share, once fd is open and its baud set: raw 8N1 without flow control,
// VMIN = 0 / VTIME = 1, DTR and RTS up, the blocking read descriptor, exclusive use, the latency timer, the input
// flushed. On failure fd is left open (the caller closes it) and rfd is -1.
Status finish_tty_open(int fd, const std::string& path, const SerialOptions& opt, int& rfd, std::string& note) {
  rfd = -1;
  termios tio{};
  if (::tcgetattr(fd, &tio) != 0) {
    const int e = errno;
    return fail(path + " is not a terminal device (tcgetattr: " + errno_text(e) + ")", e);
  }
  ::cfmakeraw(&tio);  // leaves the speed bits: set by the caller (libserialport may have used termios2)
  tio.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);  // the real capture lost 0x11/0x13 to XON/XOFF
  tio.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | PARENB | CSIZE | CRTSCTS);
  tio.c_cflag |= CS8 | CLOCAL | CREAD;
  // VMIN=0, VTIME=1: a blocking read (rfd) returns as soon as one byte is there, or 0 after 100 ms. On the
  // non-blocking descriptor (fd) an empty line still reads EAGAIN (VTIME > 0), so there read() == 0 is a hang-up.
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = static_cast<cc_t>(kTtyVtimeNs / 100'000'000);
  if (::tcsetattr(fd, TCSANOW, &tio) != 0) {
    const int e = errno;
    return fail("cannot configure " + path + " (tcsetattr: " + errno_text(e) + ")", e);
  }
  int lines = TIOCM_DTR | TIOCM_RTS;
  (void)::ioctl(fd, TIOCMBIS, &lines);  // a pty has no modem lines (EINVAL/ENOTTY): nothing to raise
  // A second, blocking descriptor of the same tty for reads that may wait a whole VTIME (see tty_read()). CLOCAL is
  // set, so opening it does not wait for a carrier. Before TIOCEXCL, which would refuse it to a non-root user.
  rfd = ::open(path.c_str(), O_RDONLY | O_NOCTTY | O_CLOEXEC);
  if (rfd < 0) {
    const int e = errno;
    return fail(open_error(path, e) + " (blocking read descriptor)", e);
  }
  (void)::ioctl(fd, TIOCEXCL);  // further opens fail with EBUSY (root excepted)
  note = describe(apply_latency_timer(path, opt.latency_timer_ms), opt.latency_timer_ms);
  ::tcflush(fd, TCIFLUSH);  // stale bytes from before we opened are not this session's
  return {};
}

// Two ways to wait for bytes:
//  - a wait of about one VTIME or more (>= 90 ms; the session's poll interval is 100 ms) with the line drained:
//    ONE blocking read() on rfd, which returns as soon as a byte arrives (VMIN = 0, VTIME = 1) or after 100 ms
//    with 0. That is one syscall per frame at 400 Hz instead of poll() + read(). A 0 is a timeout unless poll()
//    then reports a hang-up (a hung-up tty also reads 0);
//  - a shorter wait (ACK deadlines, the end of a run): poll() until the deadline, then read what is there.
IoResult tty_read(int fd, int rfd, bool& drained, std::span<std::uint8_t> buf, Nanoseconds deadline_ns) noexcept {
  if (fd < 0 || rfd < 0) return fd_read(fd, buf, deadline_ns, drained);
  const Nanoseconds left = deadline_ns - monotonic_now();
  if (!drained || left < kTtyVtimeNs - kTtyVtimeNs / 10) {  // a wait of >= 90 ms may end up to 10 ms late
    bool wait_first = true;  // the read descriptor blocks: never read before poll() says there is something
    const IoResult r = fd_read(rfd, buf, deadline_ns, wait_first);
    if (r.ok()) drained = wait_first;
    return r;
  }
  IoResult r;
  bool retried = false;
  for (;;) {
    const ssize_t n = ::read(rfd, buf.data(), buf.size());
    if (n > 0) return got_bytes(static_cast<std::size_t>(n), buf.size(), drained);
    if (n < 0 && errno == EINTR) {
      // A signal (stop request): report a timeout so the caller re-checks its flags.
      return ended(r, IoStatus::kTimeout);
    }
    if (n < 0) return failed(r, errno);
    // n == 0: VTIME passed without a byte, or the tty hung up (a hung-up tty polls POLLIN | POLLHUP and reads 0).
    pollfd p{rfd, POLLIN, 0};
    const int pr = ::poll(&p, 1, 0);
    if (pr > 0 && (p.revents & (POLLHUP | POLLERR | POLLNVAL)) != 0)
      return ended(r, IoStatus::kEof, (p.revents & POLLNVAL) ? EBADF : EIO);
    if (pr > 0 && (p.revents & POLLIN) != 0 && !retried) {  // a byte arrived just after the timeout
      retried = true;
      continue;
    }
    return ended(r, IoStatus::kTimeout);
  }
}

void close_fd(int& fd) noexcept {
  if (fd >= 0) ::close(fd);
  fd = -1;
}

}  // namespace

// ---- termios ----------------------------------------------------------------------------------------------------

TermiosTransport::TermiosTransport(std::string path, const SerialOptions& opt) : path_(std::move(path)), opt_(opt) {}
TermiosTransport::~TermiosTransport() {
  close();
}

Status TermiosTransport::open() {
  close();
  const speed_t sp = to_speed(opt_.baud);
  if (sp == 0) {
    return fail("unsupported baud " + std::to_string(opt_.baud) + " for " + path_ +
                " (termios supports 9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600)");
  }
  const int fd = ::open(path_.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    const int e = errno;
    return fail(open_error(path_, e), e);
  }
  termios tio{};
  if (::tcgetattr(fd, &tio) == 0) {
    ::cfsetispeed(&tio, sp);
    ::cfsetospeed(&tio, sp);
    (void)::tcsetattr(fd, TCSANOW, &tio);  // a failure shows in finish_tty_open's tcsetattr
  }
  int rfd = -1;
  if (Status s = finish_tty_open(fd, path_, opt_, rfd, note_); !s) {
    ::close(fd);
    return s;
  }
  fd_ = fd;
  rfd_ = rfd;
  drained_ = true;
  return {};
}

IoResult TermiosTransport::read(std::span<std::uint8_t> buf, Nanoseconds deadline_ns) noexcept {
  return tty_read(fd_, rfd_, drained_, buf, deadline_ns);
}

IoResult TermiosTransport::write(std::span<const std::uint8_t> bytes, Nanoseconds deadline_ns) noexcept {
  return fd_write(fd_, bytes, deadline_ns);
}

void TermiosTransport::close() noexcept {
  close_fd(rfd_);
  close_fd(fd_);
}

// ---- libserialport ----------------------------------------------------------------------------------------------

SerialPortTransport::SerialPortTransport(std::string path, const SerialOptions& opt)
    : path_(std::move(path)), opt_(opt) {}
SerialPortTransport::~SerialPortTransport() {
  close();
}

namespace {
std::string sp_error_text() {
  char* msg = sp_last_error_message();
  std::string s = msg ? msg : "unknown error";
  if (msg) sp_free_error_message(msg);
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
  return s;
}
}  // namespace

Status SerialPortTransport::open() {
  close();
  // libserialport finds the port by its node's name in /sys/class/tty: resolve a stable link (/dev/serial/by-id/...,
  // a udev /dev/imu) to the node first.
  const std::string node = real_path(path_);
  sp_port* port = nullptr;
  if (sp_get_port_by_name(node.c_str(), &port) != SP_OK || port == nullptr) {
    struct stat st {};
    if (::stat(path_.c_str(), &st) != 0) return fail(open_error(path_, ENOENT), ENOENT);
    return fail("libserialport cannot use " + path_ + ": " + sp_error_text() + " (a pty? use the termios transport)");
  }
  if (sp_open(port, SP_MODE_READ_WRITE) != SP_OK) {
    const int e = sp_last_error_code();  // the errno of the failed open(2) on Linux
    sp_free_port(port);
    return fail(open_error(path_, e), e);
  }
  // libserialport reports the OS error of a failed call through sp_last_error_code() (errno on Linux).
  auto port_fail = [&](const char* what) -> Status {
    const int e = sp_last_error_code();
    Status s = fail(std::string("cannot ") + what + " on " + path_ + ": " + sp_error_text(), e);
    sp_close(port);
    sp_free_port(port);
    return s;
  };
  if (sp_set_baudrate(port, static_cast<int>(opt_.baud)) != SP_OK) return port_fail("set the baud rate");
  if (sp_set_bits(port, 8) != SP_OK) return port_fail("set 8 data bits");
  if (sp_set_parity(port, SP_PARITY_NONE) != SP_OK) return port_fail("set no parity");
  if (sp_set_stopbits(port, 1) != SP_OK) return port_fail("set 1 stop bit");
  if (sp_set_flowcontrol(port, SP_FLOWCONTROL_NONE) != SP_OK) return port_fail("disable flow control");
  if (sp_set_xon_xoff(port, SP_XONXOFF_DISABLED) != SP_OK) return port_fail("disable XON/XOFF");
  int fd = -1;
  if (sp_get_port_handle(port, &fd) != SP_OK || fd < 0) return port_fail("get the file descriptor");
  const int fl = ::fcntl(fd, F_GETFL);
  if (fl < 0 || ::fcntl(fd, F_SETFL, fl | O_NONBLOCK) != 0) return port_fail("make the port non-blocking");
  int rfd = -1;
  if (Status s = finish_tty_open(fd, path_, opt_, rfd, note_); !s) {
    sp_close(port);
    sp_free_port(port);
    return s;
  }
  port_ = port;
  fd_ = fd;
  rfd_ = rfd;
  drained_ = true;
  return {};
}

IoResult SerialPortTransport::read(std::span<std::uint8_t> buf, Nanoseconds deadline_ns) noexcept {
  return tty_read(fd_, rfd_, drained_, buf, deadline_ns);
}

IoResult SerialPortTransport::write(std::span<const std::uint8_t> bytes, Nanoseconds deadline_ns) noexcept {
  return fd_write(fd_, bytes, deadline_ns);
}

void SerialPortTransport::close() noexcept {
  close_fd(rfd_);
  if (port_ != nullptr) {
    auto* p = static_cast<sp_port*>(port_);
    sp_close(p);
    sp_free_port(p);
    port_ = nullptr;
    fd_ = -1;
  }
}

// ---- port listing -----------------------------------------------------------------------------------------------

Expected<std::vector<PortInfo>> list_serial_ports() {
  std::vector<PortInfo> out;
  sp_port** ports = nullptr;
  if (sp_list_ports(&ports) != SP_OK) return fail("cannot list serial ports: " + sp_error_text(), sp_last_error_code());
  auto str = [](const char* c) { return c ? std::string(c) : std::string(); };
  for (sp_port** p = ports; p && *p; ++p) {
    PortInfo info;
    info.name = str(sp_get_port_name(*p));
    info.description = str(sp_get_port_description(*p));
    switch (sp_get_port_transport(*p)) {
      case SP_TRANSPORT_USB:
        info.transport = "usb";
        break;
      case SP_TRANSPORT_BLUETOOTH:
        info.transport = "bluetooth";
        break;
      default:
        info.transport = "native";
        break;
    }
    if (sp_get_port_transport(*p) == SP_TRANSPORT_USB) {
      int vid = -1, pid = -1;
      if (sp_get_port_usb_vid_pid(*p, &vid, &pid) == SP_OK) {
        info.usb_vid = vid;
        info.usb_pid = pid;
      }
      info.manufacturer = str(sp_get_port_usb_manufacturer(*p));
      info.product = str(sp_get_port_usb_product(*p));
      info.serial = str(sp_get_port_usb_serial(*p));
    }
    out.push_back(std::move(info));
  }
  sp_free_port_list(ports);
  return out;
}

// ---- selection --------------------------------------------------------------------------------------------------

TransportKind resolve_transport_kind(const std::string& path, TransportKind requested) {
  if (requested != TransportKind::kAuto) return requested;
  if (real_path(path).rfind("/dev/pts/", 0) == 0) return TransportKind::kTermios;  // also through a stable link
  return TransportKind::kSerialPort;
}

Expected<std::string> resolve_port_name(const std::string& port) {
  constexpr std::string_view kUsb = "usb:";
  if (port.rfind(kUsb, 0) != 0) return port;
  const std::string serial = port.substr(kUsb.size());
  if (serial.empty()) return fail("--port usb: needs a USB serial number after the colon (imurt ports lists them)");
  const auto ports = list_serial_ports();
  if (!ports) return fail(ports.error());
  for (const PortInfo& p : *ports)
    if (p.usb_vid >= 0 && p.serial == serial) return p.name;
  return fail("no USB serial port with serial number " + serial + " is plugged in (imurt ports lists them)", ENOENT);
}

namespace {
// A port by name, resolved at every open(): "usb:SERIAL" may come back as another ttyUSBn after an unplug, and with
// kAuto a simulator's stable symlink may not exist yet, or point to a new pty after a reconnect.
class PortTransport final : public Transport {
 public:
  PortTransport(std::string port, const SerialOptions& opt, TransportKind kind)
      : port_(std::move(port)), opt_(opt), requested_(kind) {}
  Status open() override {
    Expected<std::string> path = resolve_port_name(port_);
    if (!path) return fail(std::move(path).error());
    const TransportKind k = resolve_transport_kind(*path, requested_);
    if (!impl_ || k != kind_ || *path != path_) {
      impl_.reset();
      if (k == TransportKind::kTermios)
        impl_ = std::make_unique<TermiosTransport>(*path, opt_);
      else
        impl_ = std::make_unique<SerialPortTransport>(*path, opt_);
      kind_ = k;
      path_ = *path;
    }
    return impl_->open();
  }
  IoResult read(std::span<std::uint8_t> buf, Nanoseconds deadline_ns) noexcept override {
    if (!impl_) return IoResult{IoStatus::kError, 0, 0, EBADF};
    return impl_->read(buf, deadline_ns);
  }
  IoResult write(std::span<const std::uint8_t> bytes, Nanoseconds deadline_ns) noexcept override {
    if (!impl_) return IoResult{IoStatus::kError, 0, 0, EBADF};
    return impl_->write(bytes, deadline_ns);
  }
  void close() noexcept override {
    if (impl_) impl_->close();
  }
  bool is_open() const noexcept override { return impl_ && impl_->is_open(); }
  std::string_view name() const noexcept override { return port_; }
  std::string_view open_note() const noexcept override { return impl_ ? impl_->open_note() : std::string_view(); }

 private:
  std::string port_, path_;
  SerialOptions opt_;
  TransportKind requested_;
  TransportKind kind_ = TransportKind::kAuto;
  std::unique_ptr<Transport> impl_;
};
}  // namespace

std::unique_ptr<Transport> make_serial_transport(const std::string& port, const SerialOptions& opt,
                                                 TransportKind kind) {
  if (port.rfind("usb:", 0) != 0) {
    if (kind == TransportKind::kTermios) return std::make_unique<TermiosTransport>(port, opt);
    if (kind == TransportKind::kSerialPort) return std::make_unique<SerialPortTransport>(port, opt);
  }
  return std::make_unique<PortTransport>(port, opt, kind);
}

std::unique_ptr<Transport> make_serial_transport(const std::string& port, std::uint32_t baud, TransportKind kind) {
  return make_serial_transport(port, SerialOptions{baud}, kind);
}

}  // namespace imurt::transport
