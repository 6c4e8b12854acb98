// The rolling raw capture (rolling_capture.hpp).
#include "imurt/daemon/rolling_capture.hpp"

#include <algorithm>
#include <ctime>
#include <filesystem>
#include <system_error>
#include <vector>

#include "imurt/text/format.hpp"

namespace imurt::daemon {

RollingCapture::RollingCapture(transport::Transport& inner, RecordingConfig cfg, std::string stem)
    : inner_(inner), cfg_(std::move(cfg)), stem_(std::move(stem)) {}

RollingCapture::~RollingCapture() {
  (void)writer_.close();  // the last file as it is; a failed close leaves it truncated, nothing else to do
}

void RollingCapture::start(const capture::CaptureInfo& info) noexcept {
  info_ = info;
  if (writer_.is_open()) {
    if (const Status s = writer_.update_info(info_); !s) stop_with(s.error().message);
  }
  recording_ = !failed_.load(std::memory_order_relaxed);
}

transport::IoResult RollingCapture::read(std::span<std::uint8_t> buf, Nanoseconds deadline_ns) noexcept {
  transport::IoResult r = inner_.read(buf, deadline_ns);
  if (!recording_ || !r.ok() || r.bytes == 0) return r;
  if (!writer_.is_open() || file_bytes_ >= cfg_.max_file_bytes ||
      static_cast<double>(r.host_time_ns - file_start_ns_) >= cfg_.max_file_seconds * 1e9)
    rotate(r.host_time_ns);
  if (!recording_) return r;
  if (const Status s = writer_.write(r.host_time_ns, std::span<const std::uint8_t>(buf.data(), r.bytes)); !s) {
    stop_with(s.error().message);
    return r;
  }
  file_bytes_ += r.bytes;
  bytes_.store(bytes_.load(std::memory_order_relaxed) + r.bytes, std::memory_order_relaxed);
  return r;
}

void RollingCapture::rotate(Nanoseconds host_time_ns) noexcept {
  try {
    if (const Status s = writer_.close(); !s) return stop_with(s.error().message);
    const std::time_t now = std::time(nullptr);
    std::tm tm{};
    gmtime_r(&now, &tm);
    char stamp[32];
    std::strftime(stamp, sizeof stamp, "%Y%m%dT%H%M%SZ", &tm);
    const std::uint64_t n = files_.load(std::memory_order_relaxed);
    const std::string path = text::format("%s/%s-%s-%06llu.cap", cfg_.directory.c_str(), stem_.c_str(), stamp,
                                          static_cast<unsigned long long>(n));
    if (const Status s = writer_.open(path, info_); !s) return stop_with(s.error().message);
    files_.store(n + 1, std::memory_order_relaxed);
    file_bytes_ = 0;
    file_start_ns_ = host_time_ns;
    prune();
  } catch (const std::exception& e) {  // bad_alloc while naming the file: stop recording, keep streaming
    stop_with(e.what());
  }
}

void RollingCapture::prune() noexcept {
  try {
    std::vector<std::filesystem::path> mine;
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(cfg_.directory, ec)) {
      const std::string name = e.path().filename().string();
      if (name.rfind(stem_ + "-", 0) == 0 && e.path().extension() == ".cap") mine.push_back(e.path());
    }
    std::sort(mine.begin(), mine.end());  // the names sort by time, then by number
    while (mine.size() > cfg_.max_files) {
      std::filesystem::remove(mine.front(), ec);
      mine.erase(mine.begin());
    }
  } catch (const std::exception&) {  // a listing that failed: the old files stay, the recording goes on
  }
}

void RollingCapture::stop_with(const std::string& error) noexcept {
  recording_ = false;
  if (failed_.load(std::memory_order_relaxed)) return;
  try {
    error_ = error;
  } catch (const std::exception&) {
  }
  failed_.store(true, std::memory_order_release);
}

std::string RollingCapture::status() const {
  if (failed_.load(std::memory_order_acquire)) return "stopped: " + error_;
  return text::format("%llu files, %llu bytes in %s", static_cast<unsigned long long>(files_.load()),
                      static_cast<unsigned long long>(bytes_.load()), cfg_.directory.c_str());
}

}  // namespace imurt::daemon
