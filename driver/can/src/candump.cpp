// candump -L log lines (candump.hpp). Checked against can-utils' lib.c (parse_canframe, snprintf_canframe) and
// candump.c (the "(%010llu.%06llu) iface frame" log line); written from that description, not copied.
#include "imurt/can/candump.hpp"

#include <cstdio>

namespace imurt::can {

namespace {

int nibble(char c) noexcept {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

bool is_space(char c) noexcept {
  return c == ' ' || c == '\t';
}

constexpr char kHex[] = "0123456789ABCDEF";
constexpr std::int64_t kMaxSeconds = 9'223'372'035;  // the last whole second whose nanoseconds fit an int64

}  // namespace

const char* describe(LineStatus s) noexcept {
  switch (s) {
    case LineStatus::kFrame:
      return "a frame";
    case LineStatus::kBlank:
      return "a blank line";
    case LineStatus::kBadTimestamp:
      return "expected a timestamp \"(SECONDS.FRACTION)\" with 6 or 9 fraction digits at the start of the line";
    case LineStatus::kBadInterface:
      return "expected an interface name (1-15 printable characters) after the timestamp";
    case LineStatus::kBadId:
      return "expected a CAN id of 3 (standard, up to 7FF) or 8 (extended up to 1FFFFFFF, or error frame) hex digits "
             "followed by '#'";
    case LineStatus::kCanFd:
      return "CAN FD frame (ID##FLAGS DATA) refused: the IG1-CAN sends classic frames (ID#DATA)";
    case LineStatus::kCanXl:
      return "CAN XL frame refused: the IG1-CAN sends classic frames (ID#DATA)";
    case LineStatus::kBadData:
      return "expected up to 8 data bytes as hex pairs (or R with an optional DLC digit 0-8 for a remote frame)";
    case LineStatus::kTrailing:
      return "unexpected text after the frame (only \" R\" or \" T\" may follow)";
  }
  return "?";
}

LineStatus parse_line(std::string_view line, Frame& out, std::string_view& iface) noexcept {
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.remove_suffix(1);
  std::size_t i = 0;
  while (i < line.size() && is_space(line[i])) ++i;
  if (i == line.size()) return LineStatus::kBlank;
  out = Frame{};
  // (SECONDS.FRACTION)
  if (line[i] != '(') return LineStatus::kBadTimestamp;
  ++i;
  std::int64_t sec = 0;
  std::size_t digits = 0;
  for (; i < line.size() && line[i] >= '0' && line[i] <= '9'; ++i, ++digits) {
    if (digits >= 12) return LineStatus::kBadTimestamp;
    sec = sec * 10 + (line[i] - '0');
  }
  if (digits == 0 || i >= line.size() || line[i] != '.') return LineStatus::kBadTimestamp;
  ++i;
  std::int64_t frac = 0;
  digits = 0;
  for (; i < line.size() && line[i] >= '0' && line[i] <= '9'; ++i, ++digits) {
    if (digits >= 9) return LineStatus::kBadTimestamp;
    frac = frac * 10 + (line[i] - '0');
  }
  if ((digits != 6 && digits != 9) || i >= line.size() || line[i] != ')') return LineStatus::kBadTimestamp;
  // Nanoseconds in an int64 reach 2262-04-11 (9,223,372,036 s): a later time is not a log's (found by fuzz_candump)
  if (sec > kMaxSeconds) return LineStatus::kBadTimestamp;
  ++i;
  out.rx_time_ns = sec * 1'000'000'000LL + (digits == 6 ? frac * 1000 : frac);
  // interface
  if (i >= line.size() || !is_space(line[i])) return LineStatus::kBadInterface;
  while (i < line.size() && is_space(line[i])) ++i;
  const std::size_t if0 = i;
  while (i < line.size() && !is_space(line[i])) ++i;
  if (i == if0 || i >= line.size()) return LineStatus::kBadInterface;
  iface = line.substr(if0, i - if0);
  // A Linux interface name: at most IFNAMSIZ - 1 bytes, printable (a NUL or a control byte would not survive the
  // round trip through format_line, and no kernel accepts it).
  if (iface.size() > 15) return LineStatus::kBadInterface;
  for (const char c : iface) {
    if (c < 0x21 || c > 0x7e) return LineStatus::kBadInterface;
  }
  while (i < line.size() && is_space(line[i])) ++i;
  // frame: the id's length is where the '#' is
  std::size_t f0 = i;
  std::size_t hash = f0;
  while (hash < line.size() && line[hash] != '#' && !is_space(line[hash])) ++hash;
  if (hash >= line.size() || line[hash] != '#') return LineStatus::kBadId;
  const std::size_t id_len = hash - f0;
  if (id_len == 5) return LineStatus::kCanXl;
  if (id_len != 3 && id_len != 8) return LineStatus::kBadId;
  std::uint32_t id = 0;
  for (std::size_t k = f0; k < hash; ++k) {
    const int n = nibble(line[k]);
    if (n < 0) return LineStatus::kBadId;
    id = (id << 4) | static_cast<std::uint32_t>(n);
  }
  if (id_len == 8) {
    if (id & kErrFlag) {
      if (id & ~(kErrFlag | kErrMask)) return LineStatus::kBadId;
      out.err = true;
      out.id = id & kErrMask;
    } else {
      if (id > kEffMask) return LineStatus::kBadId;
      out.ext = true;
      out.id = id;
    }
  } else {
    if (id > kSffMask) return LineStatus::kBadId;  // 11 bits: A16 is no standard id (found by fuzz_candump)
    out.id = id;
  }
  i = hash + 1;
  auto end_of_frame = [&](std::size_t k) {
    // optional " R" / " T" (candump -x), nothing else
    if (k == line.size()) return LineStatus::kFrame;
    if (!is_space(line[k])) return LineStatus::kBadData;
    while (k < line.size() && is_space(line[k])) ++k;
    if (k == line.size()) return LineStatus::kFrame;
    if ((line[k] == 'R' || line[k] == 'T') && k + 1 == line.size()) return LineStatus::kFrame;
    return LineStatus::kTrailing;
  };
  if (i < line.size() && line[i] == '#') return LineStatus::kCanFd;
  if (i < line.size() && (line[i] == 'R' || line[i] == 'r') && !out.err) {
    out.rtr = true;
    ++i;
    if (i < line.size() && !is_space(line[i])) {
      const int dlc = nibble(line[i]);
      if (dlc < 0 || dlc > 8) return LineStatus::kBadData;
      out.len = static_cast<std::uint8_t>(dlc);
      ++i;
      if (dlc == 8 && i + 1 < line.size() && line[i] == '_') {
        const int raw = nibble(line[i + 1]);
        if (raw <= 8) return LineStatus::kBadData;
        i += 2;
      }
    }
    return end_of_frame(i);
  }
  std::uint8_t n = 0;
  while (i < line.size() && !is_space(line[i]) && line[i] != '_') {
    if (line[i] == '.') {
      ++i;
      continue;
    }
    if (n >= 8 || i + 1 >= line.size()) return LineStatus::kBadData;
    const int hi = nibble(line[i]), lo = nibble(line[i + 1]);
    if (hi < 0 || lo < 0) return LineStatus::kBadData;
    out.data[n++] = static_cast<std::uint8_t>((hi << 4) | lo);
    i += 2;
  }
  out.len = n;
  if (i < line.size() && line[i] == '_') {  // raw DLC 9..F of a frame with 8 data bytes
    if (n != 8 || i + 1 >= line.size() || nibble(line[i + 1]) <= 8) return LineStatus::kBadData;
    i += 2;
  }
  return end_of_frame(i);
}

std::size_t format_line(const Frame& f, Nanoseconds realtime_ns, std::string_view iface, char* buf,
                        std::size_t size) noexcept {
  if (iface.size() > 15 || iface.empty() || realtime_ns < 0 || size < kMaxLineSize) return 0;
  const int head = std::snprintf(
      buf, size, "(%010lld.%06lld) %.*s ", static_cast<long long>(realtime_ns / 1'000'000'000LL),
      static_cast<long long>(realtime_ns % 1'000'000'000LL / 1000), static_cast<int>(iface.size()), iface.data());
  if (head < 0) return 0;
  std::size_t n = static_cast<std::size_t>(head);
  auto put_id = [&](std::uint32_t id, int digits) {
    for (int d = digits - 1; d >= 0; --d) buf[n++] = kHex[(id >> (4 * d)) & 0xF];
  };
  if (f.err) {
    put_id(kErrFlag | (f.id & kErrMask), 8);
  } else if (f.ext) {
    put_id(f.id & kEffMask, 8);
  } else {
    put_id(f.id & kSffMask, 3);
  }
  buf[n++] = '#';
  const std::size_t len = f.len > 8 ? 8 : f.len;
  if (f.rtr && !f.err) {
    buf[n++] = 'R';
    if (len > 0) buf[n++] = kHex[len];
  } else {
    for (std::size_t k = 0; k < len; ++k) {
      buf[n++] = kHex[f.data[k] >> 4];
      buf[n++] = kHex[f.data[k] & 0xF];
    }
  }
  buf[n++] = '\n';
  buf[n] = '\0';
  return n;
}

}  // namespace imurt::can
