// Captures: the bytes a device sent, with host receive times, so any live session can be replayed as a test.
// Two kinds of file are read alike (docs/formats.md):
//   - raw byte dump: any file not starting with the capture magic; no host times, no device configuration;
//   - capture: magic, a header with the device configuration (transmit mask, precision, units, rate, model/serial),
//     then records of (host time ns, chunk of bytes).
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "imurt/lpbus/lpbus.hpp"
#include "imurt/types.hpp"

namespace imurt::io {

/// What a capture header records about the device.
struct CaptureInfo {
  std::optional<lpbus::DataFormat> format;  ///< known for captures, unknown for raw dumps
  std::uint32_t stream_rate_hz = 0;         ///< 0 when unknown
  std::string model, firmware, serial;      ///< empty when unknown
};

/// Reads a capture or raw dump chunk by chunk.
class CaptureReader {
 public:
  /// Opens path. On failure returns false and an error naming the file and what was wrong.
  bool open(const std::string& path, std::string& error);
  [[nodiscard]] bool is_raw_dump() const noexcept { return raw_; }
  [[nodiscard]] const CaptureInfo& info() const noexcept { return info_; }
  /// Next chunk: its host receive time (0 for raw dumps) and bytes (valid until the next call).
  /// Returns false at end of file, or on a truncated/corrupt record (then error() is set).
  bool next(Nanoseconds& host_time_ns, std::span<const std::uint8_t>& bytes);
  [[nodiscard]] const std::string& error() const noexcept { return error_; }

 private:
  struct Impl;
  std::string path_;
  bool raw_ = true;
  CaptureInfo info_;
  std::string error_;
  std::vector<std::uint8_t> chunk_;
  void* file_ = nullptr;  // FILE*
 public:
  CaptureReader() = default;
  CaptureReader(const CaptureReader&) = delete;
  CaptureReader& operator=(const CaptureReader&) = delete;
  ~CaptureReader();
};

/// Writes a capture.
class CaptureWriter {
 public:
  bool open(const std::string& path, const CaptureInfo& info, std::string& error);
  bool write(Nanoseconds host_time_ns, std::span<const std::uint8_t> bytes);
  bool close();
  CaptureWriter() = default;
  CaptureWriter(const CaptureWriter&) = delete;
  CaptureWriter& operator=(const CaptureWriter&) = delete;
  ~CaptureWriter();

 private:
  void* file_ = nullptr;  // FILE*
};

}  // namespace imurt::io
