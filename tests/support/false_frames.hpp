// False frames (docs/reliability.md, "False frames"): seeded byte sources of garbage and of real frames with bit
// flips, run through the session's own path (session::Session over an in-memory transport: parser, decode_data's
// size check, the finite check, the plausibility checks, the clock mapper), counting what becomes a sample and
// whether it is one the device sent. Shared by bench_false_frames and the false-frame tests.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <span>
#include <string_view>
#include <vector>

#include "imurt/core/source.hpp"
#include "imurt/core/types.hpp"
#include "imurt/lpbus/lpbus.hpp"
#include "imurt/session/session.hpp"
#include "imurt/transport/transport.hpp"

namespace imurt::testing::false_frames {

/// splitmix64: fast, seeded, the same sequence on every platform (1e9 bytes in well under a second).
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : s_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (s_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  /// Uniform in [0, n).
  std::uint64_t below(std::uint64_t n) { return next() % n; }
  /// Gaussian-ish in [-a, a] (sum of 4 uniforms), enough for plausible sensor values.
  float around(float a) {
    double s = 0;
    for (int i = 0; i < 4; ++i) s += static_cast<double>(next() >> 11) * 0x1.0p-53;
    return static_cast<float>((s / 2 - 1) * a);
  }

 private:
  std::uint64_t s_;
};

/// Produces the next bytes of a stream into out; returns how many (0: the end).
using Generator = std::function<std::size_t(std::span<std::uint8_t> out)>;

/// An in-memory transport over a generator. Host time advances with the bytes at 921600 baud (10 bits a byte), so
/// the clock mapper sees a plausible line.
class GeneratorTransport final : public transport::Transport {
 public:
  explicit GeneratorTransport(Generator gen) : gen_(std::move(gen)) {}
  Status open() override {
    open_ = true;
    return {};
  }
  transport::IoResult read(std::span<std::uint8_t> buf, Nanoseconds) noexcept override {
    transport::IoResult r;
    const std::size_t n = gen_(buf);
    if (n == 0) {
      r.status = transport::IoStatus::kEof;
      return r;
    }
    bytes_ += n;
    r.bytes = n;
    r.host_time_ns = 1'000'000'000 + static_cast<Nanoseconds>(static_cast<double>(bytes_) * 1e10 / 921600.0);
    return r;
  }
  transport::IoResult write(std::span<const std::uint8_t> b, Nanoseconds) noexcept override {
    transport::IoResult r;
    r.bytes = b.size();
    return r;
  }
  void close() noexcept override { open_ = false; }
  [[nodiscard]] bool is_open() const noexcept override { return open_; }
  [[nodiscard]] std::string_view name() const noexcept override { return "memory"; }

 private:
  Generator gen_;
  std::uint64_t bytes_ = 0;
  bool open_ = false;
};

/// Uniform random bytes, `total` of them.
inline Generator uniform_bytes(std::uint64_t total, std::uint64_t seed) {
  return [rng = Rng(seed), left = total](std::span<std::uint8_t> out) mutable -> std::size_t {
    const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(left, out.size()));
    for (std::size_t i = 0; i < n; i += 8) {
      const std::uint64_t v = rng.next();
      std::memcpy(out.data() + i, &v, std::min<std::size_t>(8, n - i));
    }
    left -= n;
    return n;
  };
}

/// Emits whole frames from make(k, buf) (its size; 0: no more), several per call, until `total` bytes were produced.
inline Generator frames_until(std::uint64_t total,
                              std::function<std::size_t(std::uint64_t, std::span<std::uint8_t>)> make) {
  struct State {
    std::array<std::uint8_t, lpbus::kMaxFrameSize> frame{};
    std::size_t len = 0, pos = 0;
    std::uint64_t k = 0, produced = 0;
    bool done = false;
  };
  return [st = State{}, total, make = std::move(make)](std::span<std::uint8_t> out) mutable -> std::size_t {
    std::size_t n = 0;
    while (n < out.size()) {
      if (st.pos == st.len) {
        if (st.done || st.produced >= total) break;
        st.len = make(st.k++, st.frame);
        st.pos = 0;
        st.produced += st.len;
        if (st.len == 0) {
          st.done = true;
          break;
        }
      }
      const std::size_t take = std::min(st.len - st.pos, out.size() - n);
      std::memcpy(out.data() + n, st.frame.data() + st.pos, take);
      st.pos += take;
      n += take;
    }
    return n;
  };
}

/// Data frames whose framing is right (start byte, command 9, the configured payload length, CR LF) and whose sensor
/// id and payload are random: the garbage the parser's framing cannot reject. valid_checksum: the LRC is made right
/// too (garbage the checksum let through: what the plausibility checks face alone); else it is random (1 in 65536
/// passes).
inline Generator framed_garbage(std::uint64_t total, const lpbus::DataFormat& fmt, bool valid_checksum,
                                std::uint64_t seed) {
  const std::size_t payload = lpbus::data_payload_size(fmt);
  return frames_until(
      total, [rng = Rng(seed), payload, valid_checksum](std::uint64_t, std::span<std::uint8_t> f) mutable {
        f[0] = lpbus::kStartByte;
        const std::uint64_t h = rng.next();
        f[1] = static_cast<std::uint8_t>(h);
        f[2] = static_cast<std::uint8_t>(h >> 8);
        f[3] = static_cast<std::uint8_t>(lpbus::Command::kGetImuData);
        f[4] = 0;
        f[5] = static_cast<std::uint8_t>(payload);
        f[6] = static_cast<std::uint8_t>(payload >> 8);
        for (std::size_t i = 0; i < payload; ++i) f[lpbus::kHeaderSize + i] = static_cast<std::uint8_t>(rng.next());
        const std::uint16_t sum =
            valid_checksum ? lpbus::lrc(f.subspan(1, 6 + payload)) : static_cast<std::uint16_t>(h >> 16);
        std::uint8_t* t = f.data() + lpbus::kHeaderSize + payload;
        t[0] = static_cast<std::uint8_t>(sum);
        t[1] = static_cast<std::uint8_t>(sum >> 8);
        t[2] = 0x0D;
        t[3] = 0x0A;
        return lpbus::frame_size(payload);
      });
}

/// A device's stream: frame k at sample time k / rate (the count is that time rounded down to 2 ms, as the IG1's),
/// plausible values (|acc| ~ 1 g, gyro ~ 1 rad/s) from the seed, sensor id 1.
struct CleanStream {
  lpbus::DataFormat fmt;
  std::uint32_t rate_hz = 100;
  std::uint64_t seed = 1;
  std::uint32_t t0 = 12'345;

  [[nodiscard]] lpbus::ImuData frame_data(std::uint64_t k) const {
    Rng rng(seed ^ (k * 0xD1B54A32D192ED03ull));
    lpbus::ImuData d{};
    d.timestamp_ticks =
        t0 + static_cast<std::uint32_t>((k * 500) / rate_hz);  // floor(k / rate / 2 ms), exact in integers
    const float deg = fmt.radians ? 1.f : 57.29578f;
    for (std::size_t bit = 0; bit < lpbus::kOutputCount; ++bit) {
      for (std::size_t c = 0; c < 4; ++c) d.value[bit][c] = rng.around(1.f);
      if (bit >= lpbus::kGyrIRaw && bit <= lpbus::kGyrIIAlignCalibrated)
        for (std::size_t c = 0; c < 3; ++c) d.value[bit][c] *= deg;
    }
    d.value[lpbus::kAccRaw][2] -= 1.f;
    d.value[lpbus::kTemperature][0] = 30.f;
    return d;
  }
  std::size_t encode(std::uint64_t k, std::span<std::uint8_t> out) const {
    return lpbus::encode_data_frame(1, frame_data(k), fmt, out);
  }
};

/// What the session made of the clean stream's frame k (decode + to_sample), to compare a delivered sample with.
struct Truth {
  std::uint32_t ticks = 0;
  std::array<float, 3> acc{}, gyr{};
  std::array<std::int16_t, 3> acc_counts{}, gyr_counts{};
  bool corrupted = false;  // its bytes were changed on the way
  bool matched = false;    // a delivered sample equals it
};

inline bool same(const Truth& t, const ImuSample& s) {
  return t.ticks == s.sensor_ticks && std::memcmp(t.acc.data(), s.acc.data(), sizeof t.acc) == 0 &&
         std::memcmp(t.gyr.data(), s.gyr.data(), sizeof t.gyr) == 0 && t.acc_counts == s.acc_counts &&
         t.gyr_counts == s.gyr_counts;
}

/// Frames with bit flips: one frame in `corrupt_every` (at random) gets 1..max_flips flips at random bit positions
/// of the whole frame (start byte to LF).
struct FlipOptions {
  std::uint64_t frames = 1'000'000;
  std::uint32_t corrupt_every = 8;
  int max_flips = 4;
  std::uint64_t seed = 7;
};

/// Per corrupted frame, judged on its own: does it still pass the parser (length, CR LF, LRC) and the size check,
/// and which of its fields changed.
struct FlipCounts {
  std::uint64_t frames = 0;
  std::uint64_t corrupted = 0;
  std::uint64_t corrupted_by_flips[9] = {};  // index: number of flips (1..8)
  std::uint64_t pass_checksum = 0;           // corrupted frames a parser still takes as a data frame of the right size
  std::uint64_t pass_by_flips[9] = {};
  std::uint64_t pass_id_or_time = 0;   // ... whose sensor id or timestamp changed
  std::uint64_t pass_values_only = 0;  // ... where only value bytes (and the LRC) changed
};

inline Generator flipped_frames(const CleanStream& clean, const FlipOptions& o, std::vector<Truth>& truth,
                                FlipCounts& counts) {
  truth.assign(static_cast<std::size_t>(o.frames), Truth{});
  for (std::uint64_t k = 0; k < o.frames; ++k) {
    // What the session makes of the frame as sent (after the wire's 16-bit rounding, where it is 16-bit).
    std::array<std::uint8_t, lpbus::kMaxFrameSize> buf{};
    const std::size_t n = clean.encode(k, buf);
    lpbus::ImuData back{};
    lpbus::decode_data(
        std::span<const std::uint8_t>(buf.data() + lpbus::kHeaderSize, n - lpbus::kHeaderSize - lpbus::kTrailerSize),
        clean.fmt, back);
    ImuSample s{};
    lpbus::to_sample(back, clean.fmt, lpbus::GyroSource::kAuto, s);
    Truth& t = truth[static_cast<std::size_t>(k)];
    t.ticks = s.sensor_ticks;
    t.acc = s.acc;
    t.gyr = s.gyr;
    t.acc_counts = s.acc_counts;
    t.gyr_counts = s.gyr_counts;
  }
  counts = FlipCounts{};
  const std::size_t payload = lpbus::data_payload_size(clean.fmt);
  std::vector<Truth>* tv = &truth;
  FlipCounts* c = &counts;
  return frames_until(
      ~0ull, [clean, o, rng = Rng(o.seed), payload, tv, c](std::uint64_t k, std::span<std::uint8_t> f) mutable {
        if (k >= o.frames) return std::size_t{0};
        const std::size_t n = clean.encode(k, f);
        ++c->frames;
        if (o.corrupt_every == 0 || rng.below(o.corrupt_every) != 0) return n;
        std::array<std::uint8_t, lpbus::kMaxFrameSize> orig{};
        std::memcpy(orig.data(), f.data(), n);
        const int flips = 1 + static_cast<int>(rng.below(static_cast<std::uint64_t>(std::clamp(o.max_flips, 1, 8))));
        for (int i = 0; i < flips; ++i) {
          const std::uint64_t bit = rng.below(n * 8);
          f[static_cast<std::size_t>(bit / 8)] ^= static_cast<std::uint8_t>(1u << (bit % 8));
        }
        if (std::memcmp(orig.data(), f.data(), n) == 0) return n;  // two flips of the same bit: unchanged
        (*tv)[static_cast<std::size_t>(k)].corrupted = true;
        ++c->corrupted;
        ++c->corrupted_by_flips[flips];
        lpbus::Parser p;
        bool passes = false;
        p.feed(f.first(n), 0, [&](const lpbus::Frame& fr) {
          lpbus::ImuData d{};
          passes = passes || (fr.command == static_cast<std::uint16_t>(lpbus::Command::kGetImuData) &&
                              fr.payload.size() == payload && lpbus::decode_data(fr.payload, clean.fmt, d));
        });
        if (passes) {
          ++c->pass_checksum;
          ++c->pass_by_flips[flips];
          const bool id = orig[1] != f[1] || orig[2] != f[2];
          const bool time = std::memcmp(orig.data() + lpbus::kHeaderSize, f.data() + lpbus::kHeaderSize, 4) != 0;
          if (id || time)
            ++c->pass_id_or_time;
          else
            ++c->pass_values_only;
        }
        return n;
      });
}

/// What one run through the session gave.
struct Result {
  session::SessionStats stats;
  std::uint64_t samples = 0;
  std::uint64_t false_samples = 0;       ///< samples that are not bit for bit a frame the device sent
  std::uint64_t false_wrong_time = 0;    ///< ... whose timestamp is none of the clean stream's near there
  std::uint64_t good_lost = 0;           ///< frames sent intact that did not become a sample
  std::uint64_t corrupted_harmless = 0;  ///< corrupted frames delivered with their sample intact (e.g. only the id)
};

/// Counts samples; with a truth, matches each against the clean frames in stream order (a window ahead of the
/// last match: samples come in order, some frames are missing).
class MatchingSink final : public SampleSink {
 public:
  explicit MatchingSink(std::vector<Truth>* truth) : truth_(truth) {}
  bool on_sample(const ImuSample& s) noexcept override {
    ++r.samples;
    if (truth_ == nullptr) {
      ++r.false_samples;  // garbage: nothing in it was sent by a device
      return true;
    }
    const std::size_t end = std::min(truth_->size(), next_ + 64);
    bool near_time = false;
    for (std::size_t k = next_; k < end; ++k) {
      Truth& t = (*truth_)[k];
      if (same(t, s)) {
        t.matched = true;
        if (t.corrupted) ++r.corrupted_harmless;
        next_ = k + 1;
        return true;
      }
      near_time = near_time || t.ticks == s.sensor_ticks;
    }
    ++r.false_samples;
    if (!near_time) ++r.false_wrong_time;
    return true;
  }
  Result r;

 private:
  std::vector<Truth>* truth_;
  std::size_t next_ = 0;
};

/// The session's path over gen: configure == false (the stream is already in `fmt` at `rate_hz`), no reconnect.
inline Result run_session(Generator gen, const lpbus::DataFormat& fmt, std::uint32_t rate_hz, bool checks,
                          std::vector<Truth>* truth = nullptr) {
  GeneratorTransport tr(std::move(gen));
  session::SessionConfig cfg;
  cfg.configure = false;
  cfg.reconnect = false;
  cfg.format = fmt;
  cfg.stream_rate_hz = rate_hz;
  cfg.plausibility_checks = checks;
  MatchingSink sink(truth);
  session::Session s(tr, cfg, sink);
  (void)s.run();
  Result r = sink.r;
  r.stats = s.stats();
  if (truth != nullptr)
    for (const Truth& t : *truth) r.good_lost += (!t.corrupted && !t.matched) ? 1 : 0;
  return r;
}

}  // namespace imurt::testing::false_frames
