// candump -L logs (can-utils' format, what `imurt replay --format candump` and `imurt record --can` read and write):
// the input's first byte picks the decoder's configuration (mode, precision, node id), the rest is log text. Each
// line goes through can::parse_line; a frame is formatted back with can::format_line and parsed again (the round
// trip must give the same frame), then fed to the CAN decoder, whose samples must be finite and in sequence
// (a step of more than one only with the gap flag).
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "imurt/can/can.hpp"
#include "imurt/can/candump.hpp"
#include "imurt/core/types.hpp"

namespace {

// A failed check names itself (the crash report then says which property broke).
#define IMURT_FUZZ_CHECK(cond)                                         \
  do {                                                                 \
    if (!(cond)) {                                                     \
      std::fprintf(stderr, "fuzz_candump: check failed: %s\n", #cond); \
      std::abort();                                                    \
    }                                                                  \
  } while (false)

bool same_frame(const imurt::can::Frame& a, const imurt::can::Frame& b) {
  if (a.id != b.id || a.ext != b.ext || a.rtr != b.rtr || a.err != b.err || a.len != b.len) return false;
  if (a.rtr) return true;  // a remote frame carries no data
  for (std::size_t i = 0; i < a.len; ++i) {
    if (a.data[i] != b.data[i]) return false;
  }
  return true;
}

bool finite(const std::array<float, 3>& v) {
  return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace imurt;
  if (size < 1) return 0;
  can::CanConfig cfg;
  cfg.mode = (data[0] & 1) != 0 ? can::Mode::kSequential : can::Mode::kCanOpen;
  cfg.precision = (data[0] & 2) != 0 ? can::Precision::k32 : can::Precision::k16;
  cfg.node_id = static_cast<std::uint8_t>(1 + ((data[0] >> 2) & 3));
  IMURT_FUZZ_CHECK(can::validate(cfg));
  can::Decoder decoder(cfg);
  const std::string_view text(reinterpret_cast<const char*>(data + 1), size - 1);
  std::uint32_t last_sequence = 0;
  bool have_sample = false;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    can::Frame frame;
    std::string_view iface;
    const can::LineStatus status = can::parse_line(line, frame, iface);
    if (status != can::LineStatus::kFrame) {
      IMURT_FUZZ_CHECK(can::describe(status) != nullptr && *can::describe(status) != '\0');
      continue;
    }
    char buf[can::kMaxLineSize];
    const std::size_t n = can::format_line(frame, frame.rx_time_ns, iface, buf, sizeof buf);
    if (n > 0) {  // 0: an interface name longer than IFNAMSIZ - 1, which the writer refuses
      can::Frame again;
      std::string_view iface_again;
      IMURT_FUZZ_CHECK(can::parse_line(std::string_view(buf, n), again, iface_again) == can::LineStatus::kFrame);
      IMURT_FUZZ_CHECK(same_frame(frame, again) && iface_again == iface);
      IMURT_FUZZ_CHECK(again.rx_time_ns / 1000 == frame.rx_time_ns / 1000);  // microseconds survive
    }
    ImuSample s;
    if (decoder.feed(frame, s)) {
      IMURT_FUZZ_CHECK(finite(s.acc) && finite(s.gyr));
      // the sequence advances by one, or by more with the gap flag set (it wraps at 2^32 like the serial one)
      const bool gap = (s.flags & kFlagGapBefore) != 0;
      IMURT_FUZZ_CHECK(!have_sample || gap || s.sequence == last_sequence + 1);
      last_sequence = s.sequence;
      have_sample = true;
    }
  }
  return 0;
}
