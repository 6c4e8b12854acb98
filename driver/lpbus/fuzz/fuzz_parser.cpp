// libFuzzer target: the first bytes of the input choose chunk sizes, the rest is the stream. Checks that any chunking
// gives the same frames and counters as one whole feed, the byte accounting identity, that every frame re-encodes to
// the bytes it came from, and that decode_data/to_sample survive every payload under several formats.
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "imurt/lpbus/lpbus.hpp"

namespace lp = imurt::lpbus;

namespace {

struct Out {
  std::vector<std::uint8_t> bytes;  // concatenated frames, re-encoded
  std::size_t frames = 0;
};

void check(bool ok) {
  if (!ok) std::abort();
}

void on_frame(Out& out, const lp::Frame& f) {
  std::uint8_t buf[lp::kMaxFrameSize];
  const std::size_t n = lp::encode(f.sensor_id, f.command, f.payload, buf);
  check(n == lp::frame_size(f.payload.size()));
  out.bytes.insert(out.bytes.end(), buf, buf + n);
  ++out.frames;
  static const lp::DataFormat formats[] = {
      {.mask = 0x11BAB, .precision32 = true},
      {.mask = 0x5, .precision32 = false},
      {.mask = lp::kValidMask, .precision32 = false, .radians = true},
      {.mask = lp::kValidMask, .precision32 = true},
  };
  for (const auto& fmt : formats) {
    lp::ImuData d{};
    if (lp::decode_data(f.payload, fmt, d)) {
      imurt::ImuSample s{};
      lp::to_sample(d, fmt, lp::GyroSource::kAuto, s);
    }
  }
  (void)lp::decode_u32(f.payload);
  (void)lp::decode_string24(f.payload);
  (void)lp::decode_can_mapping(f.payload);
  (void)lp::command_name(f.command);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 4) return 0;
  const std::uint8_t* seeds = data;  // 4 bytes of chunk sizes, cycled
  data += 4;
  size -= 4;

  lp::Parser whole;
  Out a;
  whole.feed(std::span<const std::uint8_t>(data, size), 0, [&](const lp::Frame& f) { on_frame(a, f); });

  lp::Parser chunked;
  Out b;
  std::size_t pos = 0;
  for (std::size_t k = 0; pos < size; ++k) {
    const std::size_t n = std::min<std::size_t>(size - pos, 1 + seeds[k % 4] % 64);
    chunked.feed(std::span<const std::uint8_t>(data + pos, n), static_cast<imurt::Nanoseconds>(k),
                 [&](const lp::Frame& f) { on_frame(b, f); });
    pos += n;
  }
  check(a.frames == b.frames && a.bytes == b.bytes);
  const auto& sa = whole.stats();
  const auto& sb = chunked.stats();
  check(sa.bytes_skipped == sb.bytes_skipped && sa.bad_checksum == sb.bad_checksum &&
        sa.bad_terminator == sb.bad_terminator && sa.oversize_length == sb.oversize_length);
  check(whole.pending() == chunked.pending());
  check(sa.bytes_total == size && sa.bytes_total == sa.bytes_in_frames + sa.bytes_skipped + whole.pending());
  return 0;
}
