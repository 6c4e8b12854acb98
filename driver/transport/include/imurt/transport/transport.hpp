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
};

/// termios + poll on any tty (ptys in particular): cfmakeraw, 8N1, IXON/IXOFF/IXANY off, CRTSCTS off,
/// CLOCAL|CREAD, the chosen baud (ignored by ptys). Hang-up (POLLHUP, EIO, ENXIO, ENODEV, read()==0) -> kEof.
class TermiosTransport final : public Transport {
 public:
  TermiosTransport(std::string path, std::uint32_t baud);
  ~TermiosTransport() override;
  [[nodiscard]] Status open() override;
  [[nodiscard]] IoResult read(std::span<std::uint8_t> buf, Nanoseconds deadline_ns) noexcept override;
  [[nodiscard]] IoResult write(std::span<const std::uint8_t> bytes, Nanoseconds deadline_ns) noexcept override;
  void close() noexcept override;
  [[nodiscard]] bool is_open() const noexcept override { return fd_ >= 0; }
  [[nodiscard]] std::string_view name() const noexcept override { return path_; }
  [[nodiscard]] int fd() const noexcept { return fd_; }

 private:
  std::string path_;
  static constexpr Nanoseconds kVtimeNs = 100'000'000;  ///< VTIME of the tty: one blocking read's longest wait

  std::uint32_t baud_;
  int fd_ = -1;          ///< O_NONBLOCK: writes, and reads after poll()
  int rfd_ = -1;         ///< blocking, same tty: reads that wait up to one VTIME in one syscall
  bool drained_ = true;  ///< the last read emptied the kernel buffer: wait before the next read
};

/// libserialport for real serial devices: 8N1, no flow control (XON/XOFF off, RTS/CTS and DTR/DSR off), chosen baud.
/// Reads/writes poll the port's file descriptor. (libserialport cannot open ptys: it needs /sys/class/tty.)
class SerialPortTransport final : public Transport {
 public:
  SerialPortTransport(std::string path, std::uint32_t baud);
  ~SerialPortTransport() override;
  [[nodiscard]] Status open() override;
  [[nodiscard]] IoResult read(std::span<std::uint8_t> buf, Nanoseconds deadline_ns) noexcept override;
  [[nodiscard]] IoResult write(std::span<const std::uint8_t> bytes, Nanoseconds deadline_ns) noexcept override;
  void close() noexcept override;
  [[nodiscard]] bool is_open() const noexcept override { return port_ != nullptr; }
  [[nodiscard]] std::string_view name() const noexcept override { return path_; }

 private:
  std::string path_;
  std::uint32_t baud_;
  void* port_ = nullptr;  // sp_port*
  int fd_ = -1;
  bool drained_ = true;  ///< the last read emptied the kernel buffer: poll before the next read
};

/// Which implementation opens a serial path.
enum class TransportKind : std::uint8_t { kAuto, kTermios, kSerialPort };

/// kAuto: termios for ptys (/dev/pts/N or a symlink resolving to one), libserialport otherwise; decided at each
/// open(), so a stable symlink may point to a new pty after a reconnect.
[[nodiscard]] TransportKind resolve_transport_kind(const std::string& path, TransportKind requested);
[[nodiscard]] std::unique_ptr<Transport> make_serial_transport(const std::string& path, std::uint32_t baud,
                                                               TransportKind kind = TransportKind::kAuto);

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
