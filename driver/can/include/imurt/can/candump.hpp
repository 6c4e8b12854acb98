// can-utils' log format (candump -L, canplayer, log2asc): one frame per line,
//   (1436509052.249713) can0 123#DEADBEEF            standard id, 3 hex digits; data as hex pairs ('.' allowed)
//   (1436509052.249713) can0 12345678#00112233      extended id, 8 hex digits
//   (1436509052.249713) can0 123#R  / 123#R8        remote frame, optional DLC digit
//   (1436509052.249713) can0 20000040#0000000000000000   error frame (CAN_ERR_FLAG 0x20000000 | class bits)
// The seconds are CLOCK_REALTIME with 6 (candump's default) or 9 fraction digits; an optional trailing " R" / " T"
// (candump -x: received / transmitted) and a raw DLC suffix "_9".."_F" after 8 data bytes are accepted. CAN FD
// ("123##1...") and CAN XL lines are refused: the IG1-CAN sends classic frames only.
// Pure code: parse_line / format_line allocate nothing and touch no file (the files are driver/can_source's).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "imurt/can/can.hpp"

namespace imurt::can {

/// What parse_line found.
enum class LineStatus : std::uint8_t {
  kFrame,         ///< a classic frame (out, iface filled)
  kBlank,         ///< empty or whitespace only: skip
  kBadTimestamp,  ///< not "(SECONDS.FRACTION)" with 6 or 9 fraction digits
  kBadInterface,  ///< no interface name (1-15 printable ASCII bytes) after the timestamp
  kBadId,         ///< not 3 or 8 hex digits followed by '#'
  kCanFd,         ///< "ID##FLAGS DATA": CAN FD
  kCanXl,         ///< 5-digit id: CAN XL
  kBadData,       ///< odd or non-hex data, more than 8 bytes, bad RTR DLC
  kTrailing,      ///< something other than " R" / " T" after the frame
};

/// What a line with that status was expected to be (for "file:line: <this>").
const char* describe(LineStatus s) noexcept;

/// Parses one line (without or with its '\n' / "\r\n"). iface points into line.
LineStatus parse_line(std::string_view line, Frame& out, std::string_view& iface) noexcept;

/// Longest line format_line writes (interface names are at most 15 characters, IFNAMSIZ - 1).
inline constexpr std::size_t kMaxLineSize = 64;

/// Formats one frame as candump -L does (6 fraction digits, upper-case hex, '\n' at the end) into buf; returns the
/// length, 0 when buf is too small or the interface name is longer than 15 characters. realtime_ns: the receive
/// time, CLOCK_REALTIME ns (>= 0).
std::size_t format_line(const Frame& f, Nanoseconds realtime_ns, std::string_view iface, char* buf,
                        std::size_t size) noexcept;

}  // namespace imurt::can
