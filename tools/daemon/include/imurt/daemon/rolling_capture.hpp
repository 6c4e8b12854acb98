// The daemon's rolling raw capture per IMU (docs/daemon.md, "Recording"): a Transport decorator that writes every
// chunk the device sends, with its host time, into capture files (driver/capture: what `imurt record` writes and
// `imurt replay` reads), starting a new file when the current one passes max_file_bytes or max_file_seconds and
// deleting the oldest beyond max_files, so a field problem can be reproduced at the desk.
// Threads: read() and start() run on the thread that reads the device (the driver thread; start() from the
// session's on_streaming hook). Writing is a buffered fwrite per chunk; a rotation (close, open, directory listing)
// allocates and is rare (one per file). A failed write stops the recording, never the session. status() from any
// thread.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

#include "imurt/capture/capture.hpp"
#include "imurt/core/expected.hpp"
#include "imurt/core/types.hpp"
#include "imurt/daemon/config.hpp"
#include "imurt/transport/transport.hpp"

namespace imurt::daemon {

class RollingCapture final : public transport::Transport {
 public:
  /// stem: the files' name prefix (the IMU's namespace with '/' as '_'): DIR/STEM-YYYYmmddTHHMMSSZ-NNNNNN.cap.
  RollingCapture(transport::Transport& inner, RecordingConfig cfg, std::string stem);
  ~RollingCapture() override;
  RollingCapture(const RollingCapture&) = delete;
  RollingCapture& operator=(const RollingCapture&) = delete;

  [[nodiscard]] Status open() override { return inner_.open(); }
  [[nodiscard]] transport::IoResult read(std::span<std::uint8_t> buf, Nanoseconds deadline_ns) noexcept override;
  [[nodiscard]] transport::IoResult write(std::span<const std::uint8_t> bytes,
                                          Nanoseconds deadline_ns) noexcept override {
    return inner_.write(bytes, deadline_ns);
  }
  void close() noexcept override { inner_.close(); }
  [[nodiscard]] bool is_open() const noexcept override { return inner_.is_open(); }
  [[nodiscard]] std::string_view name() const noexcept override { return inner_.name(); }

  /// The device streams in this format (the session's on_streaming): files from now on carry it; recording starts.
  void start(const capture::CaptureInfo& info) noexcept;
  /// "N files, B bytes in DIR", or the error that stopped the recording.
  [[nodiscard]] std::string status() const;
  [[nodiscard]] std::uint64_t files_started() const noexcept { return files_.load(std::memory_order_relaxed); }

 private:
  void rotate(Nanoseconds host_time_ns) noexcept;
  void prune() noexcept;
  void stop_with(const std::string& error) noexcept;

  transport::Transport& inner_;
  RecordingConfig cfg_;
  std::string stem_;
  capture::CaptureWriter writer_;
  capture::CaptureInfo info_;
  bool recording_ = false;
  std::uint64_t file_bytes_ = 0;
  Nanoseconds file_start_ns_ = 0;
  std::atomic<std::uint64_t> files_{0}, bytes_{0};
  std::atomic<bool> failed_{false};
  std::string error_;  // written once before failed_ is set
};

}  // namespace imurt::daemon
