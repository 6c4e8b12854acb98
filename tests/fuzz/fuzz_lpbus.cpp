// LPBUS parser + data decoder: any bytes in any chunking; every frame the parser accepts is decoded with a data
// format taken from the input's first bytes (mask, precision, angle unit) and turned into a sample.
#include <cstddef>
#include <cstdint>
#include <span>

#include "imurt/core/types.hpp"
#include "imurt/lpbus/lpbus.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace imurt;
  if (size < 5) return 0;
  lpbus::DataFormat fmt;
  fmt.mask = (static_cast<std::uint32_t>(data[0]) | static_cast<std::uint32_t>(data[1]) << 8 |
              static_cast<std::uint32_t>(data[2]) << 16) &
             0x1FFFFu;
  fmt.precision32 = (data[3] & 1) != 0;
  fmt.radians = (data[3] & 2) != 0;
  const std::size_t chunk = 1 + data[4] % 64;  // the parser must give the same frames for any chunking
  lpbus::Parser parser;
  std::uint64_t frames = 0;
  for (std::size_t pos = 5; pos < size; pos += chunk) {
    const std::size_t n = pos + chunk <= size ? chunk : size - pos;
    parser.feed(std::span<const std::uint8_t>(data + pos, n), static_cast<Nanoseconds>(pos),
                [&](const lpbus::Frame& f) {
                  ++frames;
                  lpbus::ImuData d;
                  if (f.command == static_cast<std::uint16_t>(lpbus::Command::kGetImuData) &&
                      lpbus::decode_data(f.payload, fmt, d)) {
                    ImuSample s;
                    lpbus::to_sample(d, fmt, lpbus::GyroSource::kAuto, s);
                  }
                });
  }
  const lpbus::ParserStats& st = parser.stats();
  // Every byte fed is in exactly one place: a good frame, skipped, or pending.
  if (st.bytes_in_frames + st.bytes_skipped + parser.pending() != st.bytes_total) __builtin_trap();
  if (st.frames_ok != frames) __builtin_trap();
  return 0;
}
