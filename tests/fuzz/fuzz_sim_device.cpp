// The simulator's command handler: any bytes a host may send (commands, garbage, partial frames) get answers or
// nothing, never a crash; the device still produces data frames afterwards.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "imurt/lpbus/lpbus.hpp"
#include "imurt/sim/config.hpp"
#include "imurt/sim/device.hpp"
#include "imurt/sim/generator.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace imurt;
  static const sim::SimConfig cfg = [] {
    sim::SimConfig c;
    c.duration_s = 1;
    return c;
  }();
  sim::Device dev(cfg);
  std::vector<std::uint8_t> replies;
  const std::size_t half = size / 2;
  dev.receive(std::span<const std::uint8_t>(data, half), replies);
  dev.receive(std::span<const std::uint8_t>(data + half, size - half), replies);
  // What it answered parses as LPBUS frames, and nothing else.
  lpbus::Parser p;
  p.feed(replies, 0, [](const lpbus::Frame&) {});
  if (p.stats().bytes_skipped != 0 || p.pending() != 0) __builtin_trap();
  sim::Generator gen(cfg, true);
  sim::TrueSample ts;
  sim::RawSample rs;
  std::vector<std::uint8_t> frame(lpbus::kMaxEncodedFrame);
  for (int i = 0; i < 3 && gen.next(ts, rs); ++i) (void)dev.on_sample(ts, rs, frame, nullptr);
  return 0;
}
