// Replay and recording transports: every live session can become a test fixture, and a fixture replays through
// exactly the same session/parser path as a device (docs/driver.md).
// Thread context: one thread at a time, like every Transport.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "imurt/capture/capture.hpp"
#include "imurt/transport/transport.hpp"

namespace imurt::transport {

/// Reads a capture or a raw dump. Fast: every read returns the next chunk at once. Paced: a chunk is released when
/// (now - start) >= (its recorded host time - the first one's); raw dumps (no times) are paced at pace_baud (10 bits
/// per byte). Reads report the recorded host time (0 for raw dumps) so replays are deterministic.
/// Writes are accepted and dropped (counted). End of the capture -> kEof; a corrupt record -> kError and error().
class ReplayTransport final : public Transport {
 public:
  struct Options {
    bool paced = false;
    std::uint32_t pace_baud = 921600;  ///< raw dumps only
  };
  explicit ReplayTransport(std::string path) : ReplayTransport(std::move(path), Options{}) {}
  ReplayTransport(std::string path, Options options);
  /// The capture reader's error on failure (it names the file); code ENOENT when the file does not exist.
  [[nodiscard]] Status open() override;
  [[nodiscard]] IoResult read(std::span<std::uint8_t> buf, Nanoseconds deadline_ns) noexcept override;
  [[nodiscard]] IoResult write(std::span<const std::uint8_t> bytes, Nanoseconds deadline_ns) noexcept override;
  void close() noexcept override;
  [[nodiscard]] bool is_open() const noexcept override { return open_; }
  [[nodiscard]] std::string_view name() const noexcept override { return name_; }

  /// Valid after open().
  [[nodiscard]] const capture::CaptureInfo& info() const noexcept { return reader_.info(); }
  [[nodiscard]] bool is_raw_dump() const noexcept { return reader_.is_raw_dump(); }
  /// Set when a read returned kError (truncated/corrupt record), naming the file and byte offset; empty after a
  /// clean end. read() is on the per-chunk path and returns an IoResult value, so the text waits here.
  [[nodiscard]] const std::string& error() const noexcept { return reader_.error(); }
  [[nodiscard]] std::uint64_t bytes_written_dropped() const noexcept { return dropped_writes_; }

 private:
  std::string path_, name_;
  Options options_;
  capture::CaptureReader reader_;
  bool open_ = false;
  std::span<const std::uint8_t> pending_;  // rest of the current chunk
  Nanoseconds pending_time_ = 0;
  Nanoseconds first_time_ = -1;  // first recorded host time
  Nanoseconds start_mono_ = 0;   // monotonic time of the first read
  std::uint64_t bytes_released_ = 0;
  std::uint64_t dropped_writes_ = 0;
};

/// Decorator: forwards everything to inner and, while recording is on, writes every chunk read (with its host
/// time) to the capture writer. Writes to the device are not recorded (a capture holds what the device sent).
class RecordingTransport final : public Transport {
 public:
  RecordingTransport(Transport& inner, capture::CaptureWriter& writer) : inner_(inner), writer_(writer) {}
  [[nodiscard]] Status open() override { return inner_.open(); }
  [[nodiscard]] IoResult read(std::span<std::uint8_t> buf, Nanoseconds deadline_ns) noexcept override;
  [[nodiscard]] IoResult write(std::span<const std::uint8_t> bytes, Nanoseconds deadline_ns) noexcept override {
    return inner_.write(bytes, deadline_ns);
  }
  void close() noexcept override { inner_.close(); }
  [[nodiscard]] bool is_open() const noexcept override { return inner_.is_open(); }
  [[nodiscard]] std::string_view name() const noexcept override { return inner_.name(); }

  /// Off at construction: the record command turns it on once the device streams in the configured format, so a
  /// capture never mixes data frames of two formats.
  void set_recording(bool on) noexcept { recording_ = on; }
  [[nodiscard]] bool recording() const noexcept { return recording_; }
  [[nodiscard]] std::uint64_t bytes_recorded() const noexcept { return bytes_recorded_; }
  /// The first failed write into the capture (it names the file and the errno text); recording stops there while
  /// the live session goes on. read() cannot return it, so the owner checks it after the session.
  [[nodiscard]] const Status& write_status() const noexcept { return write_status_; }

 private:
  Transport& inner_;
  capture::CaptureWriter& writer_;
  bool recording_ = false;
  Status write_status_;
  std::uint64_t bytes_recorded_ = 0;
};

}  // namespace imurt::transport
