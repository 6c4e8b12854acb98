// Streaming readers of recordings. Text is read in 1 MiB blocks and parsed in place with std::from_chars (no
// per-line allocation), so memory stays bounded and throughput is disk-bound (see docs/formats.md for figures).
#include "imurt/readers/readers.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string_view>
#include <utility>

#include "imurt/capture/capture.hpp"
#include "imurt/lpbus/plausibility.hpp"
#include "imurt/readers/rate.hpp"

namespace imurt::readers {
namespace {

// ---- buffered line reader ---------------------------------------------------------------------------------------

class LineReader {
 public:
  ~LineReader() {
    if (fd_ >= 0) ::close(fd_);
  }
  Status open(const std::string& path) {
    path_ = path;
    fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd_ < 0) {
      const int e = errno;
      return fail(path + ": cannot open file (" + std::strerror(e) + ")", e);
    }
#ifdef POSIX_FADV_SEQUENTIAL
    ::posix_fadvise(fd_, 0, 0, POSIX_FADV_SEQUENTIAL);
#endif
    buf_.resize(kBlock);
    return {};
  }
  /// Next line without its terminator ("\n" or "\r\n"). False at end of file or on error (then error() is set). A
  /// bool per line, not a Status: the text readers call it for every sample.
  bool next(std::string_view& line) {
    for (;;) {
      if (const void* nl = std::memchr(buf_.data() + begin_, '\n', end_ - begin_)) {
        const std::size_t pos = static_cast<std::size_t>(static_cast<const char*>(nl) - buf_.data());
        line = std::string_view(buf_.data() + begin_, pos - begin_);
        begin_ = pos + 1;
        ++line_no_;
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        return true;
      }
      if (eof_) {
        if (begin_ == end_) return false;
        line = std::string_view(buf_.data() + begin_, end_ - begin_);  // last line without newline
        begin_ = end_;
        ++line_no_;
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        return true;
      }
      // Keep the partial line, refill behind it.
      if (begin_ > 0) {
        std::memmove(buf_.data(), buf_.data() + begin_, end_ - begin_);
        end_ -= begin_;
        begin_ = 0;
      }
      if (end_ == buf_.size()) {
        if (buf_.size() >= kMaxLine) {
          error_.message = path_ + ": line " + std::to_string(line_no_ + 1) + ": longer than " +
                           std::to_string(kMaxLine) + " bytes (not a text recording?)";
          return false;
        }
        buf_.resize(buf_.size() * 2);
      }
      const ssize_t n = ::read(fd_, buf_.data() + end_, buf_.size() - end_);
      if (n < 0) {
        if (errno == EINTR) continue;
        const int e = errno;
        error_ = Error{path_ + ": read error (" + std::strerror(e) + ")", e};
        return false;
      }
      if (n == 0) eof_ = true;
      end_ += static_cast<std::size_t>(n);
    }
  }
  [[nodiscard]] std::uint64_t line_no() const noexcept {
    return line_no_;
  }
  [[nodiscard]] const std::string& path() const noexcept {
    return path_;
  }
  /// Why next() returned false before the end of the file; empty message at a clean end.
  [[nodiscard]] const Error& error() const noexcept {
    return error_;
  }
  [[nodiscard]] bool failed() const noexcept {
    return !error_.message.empty();
  }

 private:
  static constexpr std::size_t kBlock = 1u << 20;
  static constexpr std::size_t kMaxLine = 16u << 20;
  std::string path_;
  Error error_;
  int fd_ = -1;
  std::vector<char> buf_;
  std::size_t begin_ = 0, end_ = 0;
  bool eof_ = false;
  std::uint64_t line_no_ = 0;
};

inline bool is_blank(char c) noexcept {
  return c == ' ' || c == '\t';
}

std::string_view trim(std::string_view s) noexcept {
  while (!s.empty() && (is_blank(s.front()) || s.front() == '\r')) s.remove_prefix(1);
  while (!s.empty() && (is_blank(s.back()) || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

/// Parses a double at p (after optional blanks). Returns the end pointer or nullptr.
inline const char* parse_double(const char* p, const char* end, double& out) noexcept {
  while (p < end && is_blank(*p)) ++p;
  if (p < end && *p == '+') ++p;  // from_chars rejects '+'
  const auto r = std::from_chars(p, end, out);
  if (r.ec != std::errc{} || r.ptr == p) return nullptr;
  return r.ptr;
}

std::string token_at(const char* p, const char* end) {
  while (p < end && is_blank(*p)) ++p;
  const char* q = p;
  while (q < end && !is_blank(*q) && *q != ',') ++q;
  if (q == p) return p == end ? "end of line" : std::string(1, *p);
  return std::string(p, q);
}

// ---- imu_tk ASCII -----------------------------------------------------------------------------------------------

struct ImuTkRow {
  double t, x, y, z;
};

/// Reads the next data row of an imu_tk file; skips blank lines and comments (# or %).
/// true on a row, false at end of file.
Expected<bool> next_imu_tk_row(LineReader& r, ImuTkRow& row, ReadStats& st) {
  std::string_view line;
  while (r.next(line)) {
    const std::string_view t = trim(line);
    if (t.empty() || t.front() == '#' || t.front() == '%') {
      ++st.lines_skipped;
      continue;
    }
    const char* p = line.data();
    const char* end = line.data() + line.size();
    double v[4];
    for (int i = 0; i < 4; ++i) {
      const char* q = parse_double(p, end, v[i]);
      if (!q || (q < end && !is_blank(*q))) {
        static const char* kCol[4] = {"t", "x", "y", "z"};
        return fail(r.path() + ": line " + std::to_string(r.line_no()) + ", column " + std::to_string(i + 1) + " (" +
                    kCol[i] + "): expected a number, got '" + token_at(p, end) +
                    "' (imu_tk format: 't x y z' per line)");
      }
      if (!std::isfinite(v[i]))
        return fail(r.path() + ": line " + std::to_string(r.line_no()) + ", column " + std::to_string(i + 1) +
                    ": expected a finite number");
      p = q;
    }
    while (p < end && is_blank(*p)) ++p;
    if (p != end)
      return fail(r.path() + ": line " + std::to_string(r.line_no()) + ": unexpected 5th column '" + token_at(p, end) +
                  "' (imu_tk format: exactly 't x y z' per line)");
    row = {v[0], v[1], v[2], v[3]};
    return true;
  }
  if (r.failed()) return fail(r.error());
  return false;
}

Nanoseconds seconds_to_ns(double s) noexcept {
  return static_cast<Nanoseconds>(std::llround(s * 1e9));
}

Status read_imu_tk(const ReadOptions& opt, const std::function<bool(const TimedSample&)>& on_sample, ReadStats& st) {
  LineReader ra, rg;
  if (Status opened = ra.open(opt.acc_path); !opened) return opened;
  const bool with_gyr = !opt.gyr_path.empty();
  if (with_gyr) {
    if (Status opened = rg.open(opt.gyr_path); !opened) return opened;
  }
  TimedSample s;
  ImuTkRow a{}, g{};
  double prev_t = -std::numeric_limits<double>::infinity();
  for (;;) {
    const Expected<bool> ka = next_imu_tk_row(ra, a, st);
    if (!ka) return fail(ka.error());
    if (with_gyr) {
      const Expected<bool> kg = next_imu_tk_row(rg, g, st);
      if (!kg) return fail(kg.error());
      if (*ka != *kg) {
        const LineReader& ended = *ka ? rg : ra;
        const LineReader& more = *ka ? ra : rg;
        return fail(ended.path() + ": ends after line " + std::to_string(ended.line_no()) + " while " + more.path() +
                    " continues at line " + std::to_string(more.line_no()) +
                    " (the accelerometer and gyroscope files must have the same rows)");
      }
    }
    if (!*ka) return {};
    if (with_gyr && std::abs(a.t - g.t) > 1e-6) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "timestamps differ: %.9g s (line %llu) vs %.9g s in ", a.t,
                    static_cast<unsigned long long>(ra.line_no()), g.t);
      return fail(opt.acc_path + ": " + buf + opt.gyr_path + " line " + std::to_string(rg.line_no()) +
                  " (the accelerometer and gyroscope files must have identical timestamps)");
    }
    if (a.t < prev_t)
      return fail(opt.acc_path + ": line " + std::to_string(ra.line_no()) + ": time goes backwards (" +
                  std::to_string(a.t) + " s after " + std::to_string(prev_t) + " s)");
    if (a.t == prev_t && st.time_repeats++ == 0) st.first_repeat_line = ra.line_no();
    prev_t = a.t;
    s.t_ns = seconds_to_ns(a.t);
    s.acc = {a.x, a.y, a.z};
    s.has_acc = true;
    if (with_gyr) {
      s.gyr = {g.x, g.y, g.z};
      s.has_gyr = true;
    }
    ++st.samples;
    if (!on_sample(s)) return {};
  }
}

// ---- EuRoC CSV --------------------------------------------------------------------------------------------------

// Column roles; the standard order is timestamp, w x y z, a x y z.
enum Col { kT = 0, kWx, kWy, kWz, kAx, kAy, kAz, kNumCols };

Status map_euroc_header(std::string_view header, const std::string& path, std::array<int, kNumCols>& idx, int& ncols) {
  static const char* kNames[kNumCols] = {"timestamp", "w_RS_S_x", "w_RS_S_y", "w_RS_S_z",
                                         "a_RS_S_x",  "a_RS_S_y", "a_RS_S_z"};
  idx.fill(-1);
  header.remove_prefix(1);  // '#'
  int col = 0;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = header.find(',', start);
    const std::string_view name =
        trim(header.substr(start, comma == std::string_view::npos ? header.npos : comma - start));
    for (int k = 0; k < kNumCols; ++k)
      if (name.substr(0, std::strlen(kNames[k])) == kNames[k]) idx[static_cast<std::size_t>(k)] = col;
    ++col;
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  ncols = col;
  for (int k = 0; k < kNumCols; ++k)
    if (idx[static_cast<std::size_t>(k)] < 0)
      return fail(path + ": line 1: header lacks column '" + kNames[k] +
                  "' (expected the EuRoC header: #timestamp [ns],w_RS_S_x [rad s^-1],...,a_RS_S_z [m s^-2])");
  return {};
}

Status read_euroc(const ReadOptions& opt, const std::function<bool(const TimedSample&)>& on_sample, ReadStats& st) {
  LineReader r;
  if (Status opened = r.open(opt.acc_path); !opened) return opened;
  std::array<int, kNumCols> idx{0, 1, 2, 3, 4, 5, 6};
  int ncols = kNumCols;
  bool first = true;
  Nanoseconds prev_t = std::numeric_limits<Nanoseconds>::min();
  std::string_view line;
  TimedSample s;
  s.has_acc = s.has_gyr = true;
  std::array<double, 16> v{};
  while (r.next(line)) {
    const std::string_view t = trim(line);
    if (first && t.size() >= 3 && static_cast<unsigned char>(t[0]) == 0xEF)
      return fail(opt.acc_path + ": starts with a UTF-8 byte order mark; expected plain ASCII CSV");
    if (t.empty()) {
      ++st.lines_skipped;
      continue;
    }
    if (t.front() == '#') {
      ++st.lines_skipped;
      if (first) {
        if (Status mapped = map_euroc_header(t, opt.acc_path, idx, ncols); !mapped) return mapped;
      }
      first = false;
      continue;
    }
    first = false;
    if (ncols > static_cast<int>(v.size()))
      return fail(opt.acc_path + ": header has " + std::to_string(ncols) + " columns, at most 16 supported");
    const char* p = line.data();
    const char* end = p + line.size();
    Nanoseconds ts = 0;
    for (int c = 0; c < ncols; ++c) {
      while (p < end && is_blank(*p)) ++p;
      const char* q = nullptr;
      if (c == idx[kT]) {
        const auto res = std::from_chars(p, end, ts);
        q = (res.ec == std::errc{} && res.ptr != p) ? res.ptr : nullptr;
        if (q && q < end && (*q == '.' || *q == 'e' || *q == 'E')) q = nullptr;  // "1.5e9": not integer ns
      } else {
        q = parse_double(p, end, v[static_cast<std::size_t>(c)]);
        if (q && !std::isfinite(v[static_cast<std::size_t>(c)])) q = nullptr;
      }
      const std::string where = opt.acc_path + ": line " + std::to_string(r.line_no()) + ", column ";
      if (!q)
        return fail(
            where + std::to_string(c + 1) + ": " +
            (p >= end ? "missing value (expected " + std::to_string(ncols) + " comma-separated columns)"
                      : std::string(c == idx[kT] ? "expected an integer timestamp in ns" : "expected a finite number") +
                            ", got '" + token_at(p, end) + "'"));
      while (q < end && is_blank(*q)) ++q;
      if (c == ncols - 1 && q != end)
        return fail(where + std::to_string(c + 1) + ": unexpected text after the last value: '" + token_at(q, end) +
                    "' (expected " + std::to_string(ncols) + " columns)");
      if (c < ncols - 1 && (q == end || *q != ','))
        return fail(where + std::to_string(c + 2) + ": " +
                    (q == end
                         ? "missing value (expected " + std::to_string(ncols) + " comma-separated columns)"
                         : "expected ',' after column " + std::to_string(c + 1) + ", got '" + token_at(q, end) + "'"));
      p = q + (c == ncols - 1 ? 0 : 1);
    }
    if (ts < prev_t)
      return fail(opt.acc_path + ": line " + std::to_string(r.line_no()) + ": time goes backwards (" +
                  std::to_string(ts) + " ns after " + std::to_string(prev_t) + " ns)");
    if (ts == prev_t && st.time_repeats++ == 0) st.first_repeat_line = r.line_no();
    prev_t = ts;
    s.t_ns = ts;
    const auto at = [&](Col k) { return v[static_cast<std::size_t>(idx[k])]; };
    s.gyr = {at(kWx), at(kWy), at(kWz)};
    s.acc = {at(kAx), at(kAy), at(kAz)};
    ++st.samples;
    if (!on_sample(s)) return {};
  }
  if (r.failed()) return fail(r.error());
  return {};
}

// ---- LPBUS captures ---------------------------------------------------------------------------------------------

Status read_capture(const ReadOptions& opt, const std::function<bool(const TimedSample&)>& on_sample, ReadStats& st) {
  capture::CaptureReader cr;
  if (Status opened = cr.open(opt.acc_path); !opened) return opened;
  std::optional<lpbus::DataFormat> fmt = cr.info().format;
  if (!fmt) fmt = opt.data_format;
  if (!fmt)
    return fail(opt.acc_path +
                ": raw LPBUS dump without a capture header: the device's data format (transmit mask, precision, "
                "angle unit) must be given: --mask HEX --precision 16|32 [--angles deg|rad]");
  const std::size_t want = lpbus::data_payload_size(*fmt);
  lpbus::Parser parser;
  lpbus::ImuData data;
  ImuSample smp;
  TimedSample s;
  // Sensor ticks (2 ms) unwrapped into 64 bits (wrap after ~99 days). A sensor reset (a jump back of 1 s or more, or
  // forward of more than 1 h) advances time by the last sample step, so time stays monotonic and dt the sample period;
  // a smaller step back repeats the previous time (out of order).
  lpbus::TickUnwrapper unwrap(500, 1'800'000, lpbus::TickUnwrapper::ResetStep::kLastStep);
  // The session's checks (plausibility.hpp), so that a replay and a read of the same capture give the same samples.
  lpbus::StreamCheck check(cr.info().stream_rate_hz);
  ImuSample held{};
  Nanoseconds held_host = 0;
  std::uint64_t size_mismatch = 0, other_frames = 0;
  std::size_t last_bad_size = 0;
  bool stop = false;
  Nanoseconds host_t = 0;
  std::span<const std::uint8_t> bytes;
  const auto emit = [&](const ImuSample& x, Nanoseconds host_ns) {
    if (stop) return;
    const lpbus::TickUnwrapper::Result u = unwrap.update(x.sensor_ticks);
    if (u.reset) ++st.sensor_resets;
    if (u.out_of_order) ++st.ticks_out_of_order;
    s.t_ns = u.ticks * lpbus::kTickNs;
    s.host_ns = host_ns;
    s.has_acc = (x.flags & kFlagAcc) != 0;
    s.has_gyr = (x.flags & kFlagGyr) != 0;
    s.acc = {x.acc[0], x.acc[1], x.acc[2]};
    s.gyr = {x.gyr[0], x.gyr[1], x.gyr[2]};
    ++st.samples;
    if (!on_sample(s)) stop = true;
  };
  while (!stop && cr.next(host_t, bytes)) {
    parser.feed(bytes, host_t, [&](const lpbus::Frame& f) {
      if (stop) return;
      if (f.command != static_cast<std::uint16_t>(lpbus::Command::kGetImuData)) {
        ++other_frames;
        return;
      }
      if (f.payload.size() != want || !lpbus::decode_data(f.payload, *fmt, data)) {
        ++size_mismatch;
        last_bad_size = f.payload.size();
        return;
      }
      smp = ImuSample{};
      lpbus::to_sample(data, *fmt, opt.gyro_source, smp);
      bool finite = true;
      for (int a = 0; a < 3; ++a) {
        if ((smp.flags & kFlagAcc) != 0 && !std::isfinite(smp.acc[a])) finite = false;
        if ((smp.flags & kFlagGyr) != 0 && !std::isfinite(smp.gyr[a])) finite = false;
      }
      if (!finite) {
        ++st.non_finite;  // float32 bits that are NaN/inf: a corrupt frame the checksum let through, not a value
        return;
      }
      if (!opt.plausibility_checks) {
        emit(smp, f.host_time_ns);
        return;
      }
      if (!lpbus::values_in_range(smp, *fmt)) {
        ++st.implausible;
        return;
      }
      const lpbus::StreamCheck::Decision v = check.update(f.sensor_id, data.timestamp_ticks);
      if (v.release_held) emit(held, held_host);
      if (v.drop_held || v.drop) ++st.implausible;
      if (v.deliver) emit(smp, f.host_time_ns);
      if (v.hold) {
        held = smp;
        held_host = f.host_time_ns;
      }
    });
  }
  if (check.holding() && !stop) {
    if (check.finish()) {
      emit(held, held_host);
    } else {
      ++st.implausible;
    }
  }
  const auto& ps = parser.stats();
  st.frames_bad +=
      ps.bad_checksum + ps.bad_terminator + ps.oversize_length + size_mismatch + st.non_finite + st.implausible;
  if (!cr.error().empty()) return fail(cr.error());
  if (st.samples == 0 && size_mismatch > 0) {
    return fail(opt.acc_path + ": " + std::to_string(size_mismatch) + " IMU data frames of " +
                std::to_string(last_bad_size) + " payload bytes, none of the " + std::to_string(want) +
                " bytes the data format (mask 0x" +
                [&] {
                  char b[16];
                  std::snprintf(b, sizeof b, "%X", fmt->mask);
                  return std::string(b);
                }() +
                (fmt->precision32 ? ", 32-bit" : ", 16-bit") + ") implies");
  }
  (void)other_frames;
  return {};
}

}  // namespace

std::optional<InputFormat> parse_input_format(const std::string& name) {
  if (name == "imu_tk") return InputFormat::kImuTk;
  if (name == "euroc") return InputFormat::kEuroc;
  if (name == "capture") return InputFormat::kCapture;
  return std::nullopt;
}

std::optional<InputFormat> guess_input_format(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return std::nullopt;
  char buf[4096];
  const ssize_t n = ::read(fd, buf, sizeof buf);
  ::close(fd);
  if (n <= 0) return std::nullopt;
  const std::string_view head(buf, static_cast<std::size_t>(n));
  // Binary bytes: an LPBUS stream or a capture.
  for (unsigned char c : head)
    if (c == 0 || (c < 0x20 && c != '\n' && c != '\r' && c != '\t') || c >= 0x80) return InputFormat::kCapture;
  // First non-comment line decides: commas -> EuRoC, whitespace-separated numbers -> imu_tk.
  std::size_t pos = 0;
  while (pos < head.size()) {
    std::size_t e = head.find('\n', pos);
    if (e == std::string_view::npos) e = head.size();
    const std::string_view line = trim(head.substr(pos, e - pos));
    pos = e + 1;
    if (line.empty()) continue;
    if (line.front() == '#') {
      if (line.find("timestamp") != std::string_view::npos && line.find(',') != std::string_view::npos)
        return InputFormat::kEuroc;
      continue;
    }
    if (line.front() == '%') continue;
    if (line.find(',') != std::string_view::npos) return InputFormat::kEuroc;
    double v;
    const char* p = line.data();
    const char* end = p + line.size();
    int cols = 0;
    while (p && p < end) {
      p = parse_double(p, end, v);
      if (p) ++cols;
      while (p && p < end && is_blank(*p)) ++p;
    }
    if (cols == 4) return InputFormat::kImuTk;
    return std::nullopt;
  }
  return std::nullopt;
}

Status for_each_sample(const ReadOptions& opt, const std::function<bool(const TimedSample&)>& on_sample,
                       ReadStats* stats) {
  ReadStats local;
  ReadStats& st = stats ? *stats : local;
  st = ReadStats{};
  if (opt.acc_path.empty()) return fail("no input file given");
  switch (opt.format) {
    case InputFormat::kImuTk:
      return read_imu_tk(opt, on_sample, st);
    case InputFormat::kEuroc:
      return read_euroc(opt, on_sample, st);
    case InputFormat::kCapture:
      return read_capture(opt, on_sample, st);
  }
  return fail("unknown input format");
}

Expected<SampleRate> sample_rate(const ReadOptions& opt) {
  const bool lpbus_times = opt.format == InputFormat::kCapture;
  if (lpbus_times) {
    capture::CaptureReader cr;
    if (Status opened = cr.open(opt.acc_path); !opened) return fail(std::move(opened).error());
    if (cr.info().stream_rate_hz > 0) return SampleRate{static_cast<double>(cr.info().stream_rate_hz), true, 0};
  }
  RateEstimator est(lpbus_times ? lpbus::kTickNs : 0);
  Status read = for_each_sample(opt, [&](const TimedSample& s) { return est.add(s.t_ns, s.host_ns); });
  if (!read) return fail(std::move(read).error());
  const auto r = est.estimate();
  if (!r) return fail(opt.acc_path + ": cannot infer the sample rate: " + r.error().message + "; give --rate HZ");
  if (lpbus_times && r->whole_hz == 0) {
    char b[32];
    std::snprintf(b, sizeof b, "%.4g", r->rate_hz);
    return fail(opt.acc_path + ": cannot infer the sample rate: the sensor times give " + b +
                " Hz, not a whole number of Hz; give --rate HZ");
  }
  return SampleRate{r->rate_hz, false, r->gaps};
}

Expected<Recording> read_recording(const ReadOptions& opt, ReadStats* stats,
                                   const std::function<void(std::uint64_t)>& progress) {
  Recording rec;
  bool any_acc = false, any_gyr = false;
  Status read = for_each_sample(
      opt,
      [&](const TimedSample& s) {
        rec.t_ns.push_back(s.t_ns);
        if (progress && (rec.t_ns.size() & 0xFFFFu) == 0) progress(rec.t_ns.size());
        rec.acc.push_back(s.has_acc ? s.acc : Eigen::Vector3d::Zero());
        rec.gyr.push_back(s.has_gyr ? s.gyr : Eigen::Vector3d::Zero());
        any_acc |= s.has_acc;
        any_gyr |= s.has_gyr;
        return true;
      },
      stats);
  if (!read) return fail(std::move(read).error());
  if (!any_acc) rec.acc.clear();
  if (!any_gyr) rec.gyr.clear();
  return rec;
}

}  // namespace imurt::readers
