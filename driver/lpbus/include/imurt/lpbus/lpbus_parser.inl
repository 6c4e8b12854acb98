// Parser::feed, included from lpbus.hpp (a template: the frame callback is inlined into the loop).
// Design (docs/protocol.md, "Parser"): the stream is a sequence of candidates, each starting at a 0x3A. The verdict on
// a candidate depends only on its own bytes, so the zero-copy path over the input chunk and the buffered path for
// frames that straddle chunks make the same decisions, and any chunking yields the same frames and the same counters.
#pragma once

#include <bit>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace imurt::lpbus {

namespace detail {
/// Sum of n bytes, mod 2^32 (the LRC is its low 16 bits). The sum is byte-order independent, so word loads are fine.
/// SSE2 psadbw sums 16 bytes per instruction into 64-bit lanes. The rest (with SSE2 less than 16 bytes; without it,
/// everything) adds byte pairs into the four 16-bit lanes of a u64, folded every 64 words (64 x 510 < 65536).
inline std::uint32_t sum_bytes(const std::uint8_t* p, std::size_t n) noexcept {
  constexpr std::uint64_t kLo = 0x00FF00FF00FF00FFull;
  const auto fold = [](std::uint64_t l) noexcept {
    return static_cast<std::uint32_t>((l & 0xFFFF) + ((l >> 16) & 0xFFFF) + ((l >> 32) & 0xFFFF) + (l >> 48));
  };
  std::uint32_t s = 0;
  std::size_t i = 0;
#if defined(__SSE2__)
  __m128i acc = _mm_setzero_si128();
  const __m128i zero = _mm_setzero_si128();
  for (; i + 16 <= n; i += 16) {
    const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + i));
    acc = _mm_add_epi64(acc, _mm_sad_epu8(v, zero));
  }
  s = static_cast<std::uint32_t>(_mm_cvtsi128_si32(acc)) +
      static_cast<std::uint32_t>(_mm_cvtsi128_si32(_mm_srli_si128(acc, 8)));
#endif
  std::uint64_t lanes = 0;
  for (unsigned words = 0; i + 8 <= n; i += 8) {
    std::uint64_t w;
    std::memcpy(&w, p + i, 8);
    lanes += (w & kLo) + ((w >> 8) & kLo);
    if (++words == 64) {
      s += fold(lanes);
      lanes = 0;
      words = 0;
    }
  }
  const std::size_t rem = n - i;  // 0..7
  if (rem > 0 && n >= 8) {
    // The last 8 bytes of the range in one load, minus the 8 - rem bytes already counted (no byte loop: compilers
    // turn a 0..7-byte loop into a long vectorised prologue, which dominated short frames).
    std::uint64_t w;
    std::memcpy(&w, p + n - 8, 8);
    if constexpr (std::endian::native == std::endian::little) {
      w >>= 8 * (8 - rem);
    } else {
      w <<= 8 * (8 - rem);
    }
    lanes += (w & kLo) + ((w >> 8) & kLo);
  } else {
    for (; i < n; ++i) s += p[i];
  }
  return s + fold(lanes);
}
inline std::uint16_t load_u16(const std::uint8_t* p) noexcept {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
}  // namespace detail

inline Parser::Check Parser::check(const std::uint8_t* p, std::size_t n, std::size_t* size) const noexcept {
  if (n < kHeaderSize) return Check::kNeedMore;
  const std::size_t len = detail::load_u16(p + 5);
  if (len > max_payload_) return Check::kOversize;
  const std::size_t total = kHeaderSize + len + kTrailerSize;
  if (n < total) return Check::kNeedMore;
  // Terminator before LRC: a wrong CRLF means the framing is off (dropped bytes, corrupt length); a wrong LRC with a
  // right CRLF means corrupted content. Counting them apart tells the two faults apart.
  if (p[kHeaderSize + len + 2] != 0x0D || p[kHeaderSize + len + 3] != 0x0A) return Check::kBadTerminator;
  std::uint32_t sum;
  if (checksum_ == HostChecksum::kStandard) {
    sum = detail::sum_bytes(p + 1, 6 + len);
  } else {
    sum = static_cast<std::uint32_t>(detail::load_u16(p + 3)) + static_cast<std::uint32_t>(len) +
          detail::sum_bytes(p + kHeaderSize, len);
  }
  if (static_cast<std::uint16_t>(sum) != detail::load_u16(p + kHeaderSize + len)) return Check::kBadChecksum;
  *size = total;
  return Check::kGood;
}

inline void Parser::count_bad(Check c) noexcept {
  switch (c) {
    case Check::kOversize:
      ++stats_.oversize_length;
      break;
    case Check::kBadTerminator:
      ++stats_.bad_terminator;
      break;
    case Check::kBadChecksum:
      ++stats_.bad_checksum;
      break;
    default:
      break;
  }
  ++stats_.bytes_skipped;  // the bad candidate's start byte; the hunt resumes right after it
}

// Processes what is buffered without new input: emits complete frames, resyncs past bad candidates, and leaves the
// buffer empty or holding one incomplete candidate at buf_[0].
template <typename OnFrame>
void Parser::drain_buffer(Nanoseconds host_time_ns, OnFrame& on_frame) {
  std::size_t off = 0;
  while (off < len_) {
    if (buf_[off] != kStartByte) {
      const void* q = std::memchr(buf_.data() + off, kStartByte, len_ - off);
      if (q == nullptr) {
        stats_.bytes_skipped += len_ - off;
        off = len_;
        break;
      }
      const auto at = static_cast<std::size_t>(static_cast<const std::uint8_t*>(q) - buf_.data());
      stats_.bytes_skipped += at - off;
      off = at;
    }
    std::size_t size = 0;
    const Check c = check(buf_.data() + off, len_ - off, &size);
    if (c == Check::kGood) {
      const std::uint8_t* f = buf_.data() + off;
      const Frame frame{detail::load_u16(f + 1), detail::load_u16(f + 3),
                        std::span<const std::uint8_t>(f + kHeaderSize, size - kHeaderSize - kTrailerSize),
                        host_time_ns};
      ++stats_.frames_ok;
      stats_.bytes_in_frames += size;
      on_frame(frame);
      off += size;
    } else if (c == Check::kNeedMore) {
      break;
    } else {
      count_bad(c);
      ++off;
    }
  }
  if (off > 0) {
    if (len_ > off) std::memmove(buf_.data(), buf_.data() + off, len_ - off);
    len_ -= off;
  }
}

template <typename OnFrame>
void Parser::feed(std::span<const std::uint8_t> bytes, Nanoseconds host_time_ns, OnFrame&& on_frame) {
  const std::uint8_t* p = bytes.data();
  const std::uint8_t* const end = p + bytes.size();
  stats_.bytes_total += bytes.size();

  // Slow path: a candidate is buffered (incomplete, at buf_[0]). Top it up with exactly the bytes it still needs
  // (header first, then the rest), so the buffer never holds input beyond the candidate; then judge what is there.
  while (len_ > 0) {
    if (p == end) return;
    if (len_ < kHeaderSize) {
      const std::size_t take = std::min(kHeaderSize - len_, static_cast<std::size_t>(end - p));
      std::memcpy(buf_.data() + len_, p, take);
      len_ += take;
      p += take;
    }
    if (len_ >= kHeaderSize) {
      const std::size_t n = detail::load_u16(buf_.data() + 5);
      if (n <= max_payload_) {
        const std::size_t take = std::min(kHeaderSize + n + kTrailerSize - len_, static_cast<std::size_t>(end - p));
        std::memcpy(buf_.data() + len_, p, take);
        len_ += take;
        p += take;
      }
    }
    drain_buffer(host_time_ns, on_frame);
  }

  // Fast path: nothing buffered. Judge candidates in place and hand out spans into the input.
  while (p < end) {
    if (*p != kStartByte) {
      const void* q = std::memchr(p, kStartByte, static_cast<std::size_t>(end - p));
      if (q == nullptr) {
        stats_.bytes_skipped += static_cast<std::uint64_t>(end - p);
        return;
      }
      stats_.bytes_skipped += static_cast<std::uint64_t>(static_cast<const std::uint8_t*>(q) - p);
      p = static_cast<const std::uint8_t*>(q);
    }
    const auto avail = static_cast<std::size_t>(end - p);
    std::size_t size = 0;
    const Check c = check(p, avail, &size);
    if (c == Check::kGood) {
      const Frame frame{detail::load_u16(p + 1), detail::load_u16(p + 3),
                        std::span<const std::uint8_t>(p + kHeaderSize, size - kHeaderSize - kTrailerSize),
                        host_time_ns};
      ++stats_.frames_ok;
      stats_.bytes_in_frames += size;
      on_frame(frame);
      p += size;
    } else if (c == Check::kNeedMore) {
      // avail < the candidate's size <= kMaxFrameSize: it fits.
      std::memcpy(buf_.data(), p, avail);
      len_ = avail;
      return;
    } else {
      count_bad(c);
      ++p;
    }
  }
}

}  // namespace imurt::lpbus
