#include "recording.hpp"

#include <cstdio>

namespace imurt::cli {

Status Recording::open(const std::string& port, std::uint32_t baud) {
  std::string err;
  if (!writer_.open(path_, capture::CaptureInfo{}, err)) return fail(err);
  serial_ = transport::make_serial_transport(port, baud);
  recorder_.emplace(*serial_, writer_);
  return {};
}

void Recording::attach(session::Session& session, std::uint32_t stream_rate_hz) {
  session.on_streaming = [this, stream_rate_hz](const DeviceIdentity& dev, const lpbus::DataFormat& format) {
    capture::CaptureInfo info;
    info.format = format;
    info.stream_rate_hz = stream_rate_hz;
    info.device = dev;
    if (!writer_.update_info(info)) std::fprintf(stderr, "%s: error: %s\n", command_.c_str(), writer_.error().c_str());
    recorder_->set_recording(true);
  };
}

void Recording::discard() noexcept {
  writer_.close();
  std::remove(path_.c_str());
}

Status Recording::finish() {
  const bool write_failed = recorder_ && recorder_->write_failed();
  if (!writer_.close() || write_failed)
    return fail(writer_.error().empty() ? "writing " + path_ + " failed" : writer_.error());
  return {};
}

}  // namespace imurt::cli
