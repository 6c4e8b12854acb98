// Byte transports: the one small interface the device session talks through (docs/driver.md).
// open() returns a Status (docs/errors.md); read() and write() are on the driver thread's per-frame path and return
// an IoResult value (no allocation, no exception). Deadlines are absolute CLOCK_MONOTONIC nanoseconds
// (imurt::monotonic_now()). Thread context: a transport is used by one thread at a time (the session/driver thread);
// not thread-safe.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "imurt/core/expected.hpp"
#include "imurt/core/types.hpp"

namespace imurt::transport {

/// Outcome of one read or write.
enum class IoStatus : std::uint8_t {
  kOk,       ///< bytes > 0 transferred (a write transferred all of them)
  kTimeout,  ///< the deadline passed; bytes may be > 0 for a partial write
  kEof,      ///< end of data or hang-up: the device was unplugged / the pty closed / the capture ended
  kError,    ///< any other failure (errno in error_code)
};

const char* to_string(IoStatus s) noexcept;

struct IoResult {
  IoStatus status = IoStatus::kOk;
  std::size_t bytes = 0;         ///< bytes transferred
  Nanoseconds host_time_ns = 0;  ///< read: CLOCK_MONOTONIC right after the bytes arrived (recorded time on replay)
  int error_code = 0;            ///< errno (or libserialport code) for kError / kEof
  [[nodiscard]] bool ok() const noexcept { return status == IoStatus::kOk; }
};

/// A failed open() whose device is not there (yet): no such path (ENOENT), or a node with no device behind it
/// (ENXIO, ENODEV: an unplugged adapter, a pty whose other end has gone). Any other failure names a port that exists
/// but cannot be used as configured (permissions, not a terminal, unsupported baud).
[[nodiscard]] bool is_absent(const Error& e) noexcept;

class Transport {
 public:
  virtual ~Transport() = default;
  /// The error names the port and what failed; error().code is the errno (0 when the OS reported none).
  [[nodiscard]] virtual Status open() = 0;
  /// Reads up to buf.size() bytes; waits until at least one byte arrived or the deadline passed.
  [[nodiscard]] virtual IoResult read(std::span<std::uint8_t> buf, Nanoseconds deadline_ns) noexcept = 0;
  /// Writes all bytes or stops at the deadline (kTimeout with the count written).
  [[nodiscard]] virtual IoResult write(std::span<const std::uint8_t> bytes, Nanoseconds deadline_ns) noexcept = 0;
  virtual void close() noexcept = 0;
  [[nodiscard]] virtual bool is_open() const noexcept = 0;
  /// Human-readable name: the port path, or "replay:<file>".
  [[nodiscard]] virtual std::string_view name() const noexcept = 0;

  /// What open() did to the device beyond the line settings, for the log (e.g. "FTDI latency timer 16 ms -> 1 ms");
  /// empty when nothing.
  [[nodiscard]] virtual std::string_view open_note() const noexcept { return {}; }
};

/// How a serial transport opens its port (both implementations honour every field the same way).
struct SerialOptions {
  std::uint32_t baud = 921600;
  /// The USB-serial adapter's latency timer, ms (1..255), where the device has one (FTDI: sysfs latency_timer,
  /// 16 ms by default: bytes wait up to that long in the adapter). 0: leave it as it is.
  int latency_timer_ms = 1;
};

/// What both serial transports do at open(), so that the session sees one behaviour (docs/driver.md "Transports"):
/// raw 8N1, no flow control (XON/XOFF, RTS/CTS off), CLOCAL|CREAD, DTR and RTS asserted (where the line has them),
/// VMIN = 0 / VTIME = 1 with one blocking descriptor for reads that wait (one syscall per frame) and one
/// non-blocking descriptor for the rest, exclusive use (TIOCEXCL: a second program's open fails with "busy"), the
/// latency timer set, and the input flushed (stale bytes are not this session's). Open errors read the same
/// (open_error()). Hang-up (POLLHUP, EIO, ENXIO, ENODEV, read() == 0) -> kEof.
inline constexpr Nanoseconds kTtyVtimeNs = 100'000'000;  ///< VTIME: one blocking read's longest wait

/// termios + poll on any tty (ptys in particular, which libserialport cannot open); the baud is ignored by ptys.
class TermiosTransport final : public Transport {
 public:
  TermiosTransport(std::string path, const SerialOptions& opt);
  TermiosTransport(std::string path, std::uint32_t baud) : TermiosTransport(std::move(path), SerialOptions{baud}) {}
  ~TermiosTransport() override;
  [[nodiscard]] Status open() override;
  [[nodiscard]] IoResult read(std::span<std::uint8_t> buf, Nanoseconds deadline_ns) noexcept override;
  [[nodiscard]] IoResult write(std::span<const std::uint8_t> bytes, Nanoseconds deadline_ns) noexcept override;
  void close() noexcept override;
  [[nodiscard]] bool is_open() const noexcept override { return fd_ >= 0; }
  [[nodiscard]] std::string_view name() const noexcept override { return path_; }
  [[nodiscard]] std::string_view open_note() const noexcept override { return note_; }
  [[nodiscard]] int fd() const noexcept { return fd_; }

 private:
  std::string path_;
  SerialOptions opt_;
  std::string note_;
  int fd_ = -1;          ///< O_NONBLOCK: writes, and reads after poll()
  int rfd_ = -1;         ///< blocking, same tty: reads that wait up to one VTIME in one syscall
  bool drained_ = true;  ///< the last read emptied the kernel buffer: wait before the next read
};

/// libserialport for real serial devices (any baud the driver takes, 256000 included): it opens and sets the line;
/// the rest is as TermiosTransport does it. (libserialport cannot open ptys: it needs /sys/class/tty and TIOCMGET.)
class SerialPortTransport final : public Transport {
 public:
  SerialPortTransport(std::string path, const SerialOptions& opt);
  SerialPortTransport(std::string path, std::uint32_t baud)
      : SerialPortTransport(std::move(path), SerialOptions{baud}) {}
  ~SerialPortTransport() override;
  [[nodiscard]] Status open() override;
  [[nodiscard]] IoResult read(std::span<std::uint8_t> buf, Nanoseconds deadline_ns) noexcept override;
  [[nodiscard]] IoResult write(std::span<const std::uint8_t> bytes, Nanoseconds deadline_ns) noexcept override;
  void close() noexcept override;
  [[nodiscard]] bool is_open() const noexcept override { return port_ != nullptr; }
  [[nodiscard]] std::string_view name() const noexcept override { return path_; }
  [[nodiscard]] std::string_view open_note() const noexcept override { return note_; }

 private:
  std::string path_;
  SerialOptions opt_;
  std::string note_;
  void* port_ = nullptr;  // sp_port*
  int fd_ = -1;           ///< libserialport's descriptor, made non-blocking
  int rfd_ = -1;          ///< blocking, same tty (as TermiosTransport)
  bool drained_ = true;
};

/// Which implementation opens a serial path.
enum class TransportKind : std::uint8_t { kAuto, kTermios, kSerialPort };

/// kAuto: termios for ptys (/dev/pts/N or a symlink resolving to one), libserialport otherwise; decided at each
/// open(), so a stable symlink may point to a new pty after a reconnect.
[[nodiscard]] TransportKind resolve_transport_kind(const std::string& path, TransportKind requested);
/// A port by name: a path (/dev/ttyUSB0, /dev/serial/by-id/..., a simulator's link), or "usb:SERIAL", the USB serial
/// port whose adapter reports that serial number, looked up at every open() (it may come back as another ttyUSBn
/// after an unplug). kAuto picks the implementation per open().
[[nodiscard]] std::unique_ptr<Transport> make_serial_transport(const std::string& port, const SerialOptions& opt,
                                                               TransportKind kind = TransportKind::kAuto);
[[nodiscard]] std::unique_ptr<Transport> make_serial_transport(const std::string& port, std::uint32_t baud,
                                                               TransportKind kind = TransportKind::kAuto);

/// The device path of "usb:SERIAL" (the port whose USB serial number is SERIAL); any other name as it is. ENOENT
/// when no such adapter is plugged in.
[[nodiscard]] Expected<std::string> resolve_port_name(const std::string& port);

/// The message of a failed open(2) of a serial port, the same for both implementations: "cannot open PATH: <why>"
/// with a hint for the usual causes (missing, permission, busy, unplugged).
[[nodiscard]] std::string open_error(const std::string& path, int err);

/// The USB-serial latency timer of a tty: /sys/class/tty/<name>/device/latency_timer (FTDI adapters; the path may
/// be a symlink such as /dev/serial/by-id/...).
struct LatencyTimer {
  bool present = false;  ///< the device has one
  int before_ms = -1, after_ms = -1;
  std::string error;  ///< why it could not be set (e.g. permission), empty when it was
};
/// Reads the timer and sets it to ms (1..255) when it differs; a device without one is left alone (present false).
[[nodiscard]] LatencyTimer apply_latency_timer(const std::string& path, int ms);
/// The log line for it: "FTDI latency timer 16 ms -> 1 ms", "... 1 ms", "... 16 ms (cannot set 1 ms: ...)", or "".
[[nodiscard]] std::string describe(const LatencyTimer& t, int wanted_ms);

/// A serial port as libserialport sees it (`imurt ports`).
struct PortInfo {
  std::string name;                           ///< e.g. /dev/ttyUSB0
  std::string description;                    ///< libserialport's description
  std::string transport;                      ///< "usb", "native", "bluetooth"
  int usb_vid = -1, usb_pid = -1;             ///< -1 when not USB
  std::string manufacturer, product, serial;  ///< USB strings, empty when unknown
};
/// The serial ports libserialport finds (empty when there are none).
[[nodiscard]] Expected<std::vector<PortInfo>> list_serial_ports();

/// Baud rates the IG1 supports (ig1-protocol.md section 4).
[[nodiscard]] bool is_supported_baud(std::uint32_t baud) noexcept;

}  // namespace imurt::transport
