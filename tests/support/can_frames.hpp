// CAN test helpers: cycles of frames built with the encoder the simulator uses, and a decoder run over a list of
// frames. Header-only.
#pragma once

#include <array>
#include <vector>

#include "imurt/can/can.hpp"

namespace imurt::test {

/// The four frames of one cycle carrying `values` (wire units per channel), received at rx_ns + j * 100 us.
inline std::array<can::Frame, can::kFramesPerCycle> can_cycle(const can::CanConfig& cfg,
                                                              const can::ChannelValues& values, Nanoseconds rx_ns) {
  std::array<can::Frame, can::kFramesPerCycle> f{};
  can::encode_cycle(values, cfg, f);
  for (int j = 0; j < can::kFramesPerCycle; ++j) f[static_cast<std::size_t>(j)].rx_time_ns = rx_ns + j * 100'000;
  return f;
}

/// Every sample the decoder completes from frames, in order.
inline std::vector<ImuSample> decode_all(can::Decoder& d, const std::vector<can::Frame>& frames) {
  std::vector<ImuSample> out;
  ImuSample s;
  for (const can::Frame& f : frames) {
    if (d.feed(f, s)) out.push_back(s);
  }
  return out;
}

}  // namespace imurt::test
