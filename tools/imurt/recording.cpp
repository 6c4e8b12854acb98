#include "recording.hpp"

#include <cstdio>

#include "signals.hpp"

namespace imurt::cli {

Status Recording::open(const std::string& port, std::uint32_t baud) {
  if (Status opened = writer_.open(path_, capture::CaptureInfo{}); !opened) return opened;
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
    if (const Status s = writer_.update_info(info); !s)
      std::fprintf(stderr, "%s: error: %s\n", command_.c_str(), s.error().message.c_str());
    recorder_->set_recording(true);
  };
}

Status Recording::connect(session::Session& session, std::uint32_t stream_rate_hz) {
  attach(session, stream_rate_hz);
  install_signal_handlers();
  Status connected = session.connect();
  if (!connected) discard();
  return connected;
}

void Recording::discard() noexcept {
  (void)writer_.close();  // the capture is removed: its close result does not matter
  std::remove(path_.c_str());
}

Status Recording::finish() {
  const Status closed = writer_.close();
  if (recorder_ && !recorder_->write_status()) return recorder_->write_status();  // the first failure, not the close's
  return closed;
}

}  // namespace imurt::cli
