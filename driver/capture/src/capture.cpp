// Capture files: see capture.hpp and docs/driver.md for the layout.
#include "imurt/capture/capture.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>

namespace imurt::capture {

namespace {

constexpr std::size_t kRawChunk = 4096;
constexpr std::size_t kStringField = 24;

void put_u16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
void put_u32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void put_u64(std::uint8_t* p, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
std::uint16_t get_u16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
std::uint32_t get_u32(const std::uint8_t* p) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(p[i]) << (8 * i);
  return v;
}
std::uint64_t get_u64(const std::uint8_t* p) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(p[i]) << (8 * i);
  return v;
}

void put_string(std::uint8_t* p, const std::string& s) {
  std::memset(p, 0, kStringField);
  // A fixed-width, zero-padded field: a value of exactly kStringField bytes has no terminator by design.
  // NOLINTNEXTLINE(bugprone-not-null-terminated-result)
  std::memcpy(p, s.data(), s.size() < kStringField ? s.size() : kStringField);
}
std::string get_string(const std::uint8_t* p) {
  std::size_t n = 0;
  while (n < kStringField && p[n] != 0) ++n;
  return std::string(reinterpret_cast<const char*>(p), n);
}

// A header stream rate above this means corruption (the simulator's highest rate is 10 kHz).
constexpr std::uint32_t kCaptureMaxRateHz = 100000;

// Header layout (offsets): 0 magic[8], 8 u16 version, 10 u16 header size, 12 u32 flags (bit 0: format known),
// 16 u32 transmit mask, 20 u8 precision bits (16/32), 21 u8 radians, 22 u16 reserved, 24 f32 gyro-I 16-bit
// radians scale, 28 u32 stream rate Hz, 32 char[24] model, 56 char[24] firmware, 80 char[24] serial; 104 bytes.
void encode_header(const CaptureInfo& info, std::uint8_t (&h)[kCaptureHeaderSize]) {
  std::memset(h, 0, sizeof h);
  std::memcpy(h, kCaptureMagic, 8);
  put_u16(h + 8, kCaptureVersion);
  put_u16(h + 10, static_cast<std::uint16_t>(kCaptureHeaderSize));
  if (info.format) {
    put_u32(h + 12, 1);
    put_u32(h + 16, info.format->mask);
    h[20] = info.format->precision32 ? 32 : 16;
    h[21] = info.format->radians ? 1 : 0;
    std::uint32_t scale_bits = 0;
    std::memcpy(&scale_bits, &info.format->gyr_i_rad_scale16, 4);
    put_u32(h + 24, scale_bits);
  }
  put_u32(h + 28, info.stream_rate_hz);
  put_string(h + 32, info.device.model);
  put_string(h + 56, info.device.firmware);
  put_string(h + 80, info.device.serial);
}

}  // namespace

// ---- reader -----------------------------------------------------------------------------------------------------

CaptureReader::~CaptureReader() {
  if (file_) std::fclose(static_cast<FILE*>(file_));
}

Status CaptureReader::open(const std::string& path) {
  if (file_) {
    std::fclose(static_cast<FILE*>(file_));
    file_ = nullptr;
  }
  path_ = path;
  error_.clear();
  info_ = CaptureInfo{};
  raw_ = true;
  offset_ = 0;
  FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) {
    const int e = errno;
    error_ = "cannot open capture " + path + ": " + std::strerror(e);
    return fail(error_, e);
  }
  file_ = f;
  std::uint8_t h[kCaptureHeaderSize];
  const std::size_t got = std::fread(h, 1, sizeof h, f);
  if (got >= 8 && std::memcmp(h, kCaptureMagic, 8) == 0) {
    raw_ = false;
    if (got < 12) {
      error_ = path + ": truncated capture header at byte " + std::to_string(got) + " (expected " +
               std::to_string(kCaptureHeaderSize) + " header bytes)";
      return fail(error_);
    }
    const std::uint16_t version = get_u16(h + 8);
    const std::uint16_t hsize = get_u16(h + 10);
    if (version != kCaptureVersion) {
      error_ = path + ": capture version " + std::to_string(version) + " at byte 8, expected " +
               std::to_string(kCaptureVersion);
      return fail(error_);
    }
    if (hsize != kCaptureHeaderSize) {
      error_ = path + ": capture header size " + std::to_string(hsize) + " at byte 10, expected " +
               std::to_string(kCaptureHeaderSize);
      return fail(error_);
    }
    if (got < kCaptureHeaderSize) {
      error_ = path + ": truncated capture header: file ends at byte " + std::to_string(got) + ", expected " +
               std::to_string(kCaptureHeaderSize) + " header bytes";
      return fail(error_);
    }
    const std::uint32_t flags = get_u32(h + 12);
    if (flags & 1u) {
      lpbus::DataFormat fmt;
      fmt.mask = get_u32(h + 16);
      if (h[20] != 16 && h[20] != 32) {
        error_ = path + ": capture header byte 20 (precision) is " + std::to_string(h[20]) + ", expected 16 or 32";
        return fail(error_);
      }
      if (h[21] > 1) {
        error_ = path + ": capture header byte 21 (radians) is " + std::to_string(h[21]) + ", expected 0 or 1";
        return fail(error_);
      }
      if (fmt.mask == 0 || fmt.mask >= (1u << lpbus::kOutputCount)) {
        error_ = path + ": capture header transmit mask 0x" + [&] {
          char b[16];
          std::snprintf(b, sizeof b, "%X", fmt.mask);
          return std::string(b);
        }() + " at byte 16 is not a valid IG1 mask (expected bits 0-16, not empty)";
        return fail(error_);
      }
      fmt.precision32 = h[20] == 32;
      fmt.radians = h[21] == 1;
      const std::uint32_t scale_bits = get_u32(h + 24);
      std::memcpy(&fmt.gyr_i_rad_scale16, &scale_bits, 4);
      // NaN and inf included; the bound is that of every --gyro-scale16 flag (the IG1 uses 100 or 1000).
      if (!(fmt.gyr_i_rad_scale16 > 0.f && fmt.gyr_i_rad_scale16 <= 1e5f)) {
        error_ = path + ": capture header gyro-I 16-bit scale at byte 24 is " + std::to_string(fmt.gyr_i_rad_scale16) +
                 ", expected a 16-bit scale in (0, 100000]";
        return fail(error_);
      }
      info_.format = fmt;
    }
    info_.stream_rate_hz = get_u32(h + 28);
    if (info_.stream_rate_hz > kCaptureMaxRateHz) {
      error_ = path + ": capture header stream rate at byte 28 is " + std::to_string(info_.stream_rate_hz) +
               " Hz, expected 0 (not known) or a rate in [1, " + std::to_string(kCaptureMaxRateHz) + "] Hz";
      return fail(error_);
    }
    info_.device.model = get_string(h + 32);
    info_.device.firmware = get_string(h + 56);
    info_.device.serial = get_string(h + 80);
    offset_ = kCaptureHeaderSize;
  } else {
    std::rewind(f);  // a raw dump: every byte is data
  }
  return {};
}

bool CaptureReader::next(Nanoseconds& host_time_ns, std::span<const std::uint8_t>& bytes) {
  if (!file_ || !error_.empty()) return false;
  FILE* f = static_cast<FILE*>(file_);
  if (raw_) {
    chunk_.resize(kRawChunk);
    const std::size_t n = std::fread(chunk_.data(), 1, kRawChunk, f);
    if (n == 0) {
      if (std::ferror(f)) error_ = path_ + ": read error at byte " + std::to_string(offset_);
      return false;
    }
    offset_ += n;
    host_time_ns = 0;
    bytes = std::span<const std::uint8_t>(chunk_.data(), n);
    return true;
  }
  std::uint8_t rh[12];
  const std::size_t got = std::fread(rh, 1, sizeof rh, f);
  if (got == 0) {
    if (std::ferror(f)) error_ = path_ + ": read error at byte " + std::to_string(offset_);
    return false;  // clean end of file: exactly at a record boundary
  }
  if (got < sizeof rh) {
    error_ = path_ + ": truncated record header at byte " + std::to_string(offset_) + " (" + std::to_string(got) +
             " of 12 bytes: i64 host ns + u32 length)";
    return false;
  }
  const auto t = static_cast<Nanoseconds>(get_u64(rh));
  const std::uint32_t len = get_u32(rh + 8);
  if (len == 0 || len > kCaptureMaxRecord) {
    error_ = path_ + ": corrupt record at byte " + std::to_string(offset_) + ": length " + std::to_string(len) +
             " (expected 1.." + std::to_string(kCaptureMaxRecord) + ")";
    return false;
  }
  if (t < 0) {
    error_ =
        path_ + ": corrupt record at byte " + std::to_string(offset_) + ": negative host time " + std::to_string(t);
    return false;
  }
  chunk_.resize(len);
  const std::size_t n = std::fread(chunk_.data(), 1, len, f);
  if (n < len) {
    error_ = path_ + ": truncated record at byte " + std::to_string(offset_) + ": " + std::to_string(n) + " of " +
             std::to_string(len) + " data bytes";
    return false;
  }
  offset_ += sizeof rh + len;
  host_time_ns = t;
  bytes = std::span<const std::uint8_t>(chunk_.data(), len);
  return true;
}

// ---- writer -----------------------------------------------------------------------------------------------------

CaptureWriter::~CaptureWriter() {
  (void)close();  // a caller that cares about the result closes first
}

Status CaptureWriter::open(const std::string& path, const CaptureInfo& info, output::Mode mode) {
  (void)close();  // the previous capture's result belonged to its own close()
  path_ = path;
  auto o = output::OutputFile::open(path, mode);
  if (!o) return fail("cannot create capture " + o.error().message, o.error().code);
  out_ = std::move(*o);
  return update_info(info);
}

Status CaptureWriter::update_info(const CaptureInfo& info) {
  if (!out_.is_open()) return fail("cannot write the header of " + path_ + ": " + std::strerror(EBADF), EBADF);
  FILE* f = out_.file();
  std::uint8_t h[kCaptureHeaderSize];
  encode_header(info, h);
  const long pos = std::ftell(f);
  if (std::fseek(f, 0, SEEK_SET) != 0 || std::fwrite(h, 1, sizeof h, f) != sizeof h) {
    const int e = errno;
    return fail("cannot write the header of " + path_ + ": " + std::strerror(e), e);
  }
  if (pos > static_cast<long>(kCaptureHeaderSize) && std::fseek(f, pos, SEEK_SET) != 0) {
    const int e = errno;
    return fail("cannot seek in " + path_ + ": " + std::strerror(e), e);
  }
  return {};
}

Status CaptureWriter::write(Nanoseconds host_time_ns, std::span<const std::uint8_t> bytes) {
  if (!out_.is_open()) return fail("cannot write to " + path_ + ": " + std::strerror(EBADF), EBADF);
  if (bytes.empty()) return {};  // a record is never empty (the reader treats length 0 as corruption)
  FILE* f = out_.file();
  std::size_t done = 0;
  while (done < bytes.size()) {  // split oversize chunks so every record stays within kCaptureMaxRecord
    const std::size_t n = std::min<std::size_t>(bytes.size() - done, kCaptureMaxRecord);
    std::uint8_t rh[12];
    put_u64(rh, static_cast<std::uint64_t>(host_time_ns));
    put_u32(rh + 8, static_cast<std::uint32_t>(n));
    if (std::fwrite(rh, 1, sizeof rh, f) != sizeof rh || std::fwrite(bytes.data() + done, 1, n, f) != n) {
      const int e = errno;
      return fail("cannot write to " + path_ + ": " + std::strerror(e), e);
    }
    done += n;
  }
  return {};
}

Status CaptureWriter::close() {
  if (!out_.is_open()) return {};
  if (Status s = out_.commit(); !s) return fail("cannot finish capture " + s.error().message, s.error().code);
  return {};
}

}  // namespace imurt::capture
