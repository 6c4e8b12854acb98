// LPBUS parser throughput: a long in-memory stream of data frames, fed in serial-like chunks and whole, clean and
// with 1 % of the frames corrupted; MB/s, ns per frame, and the ratio to what a 921600-baud line can carry.
// Also: decode_data + to_sample cost per frame. Plain main; prints figures. Usage: bench_parser [MB] (default 64).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

#include "imurt/lpbus/lpbus.hpp"

namespace lp = imurt::lpbus;

namespace {

struct Config {
  const char* name;
  lp::DataFormat fmt;
};

std::vector<std::uint8_t> make_stream(const lp::DataFormat& fmt, std::size_t bytes, double corrupt,
                                      std::size_t* frames) {
  std::mt19937 rng(1);
  std::normal_distribution<float> noise(0.f, 0.01f);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<std::uint8_t> s;
  s.reserve(bytes + lp::kMaxFrameSize);
  std::array<std::uint8_t, lp::kMaxEncodedFrame> f{};
  lp::ImuData d{};
  std::uint32_t ticks = 0;
  *frames = 0;
  while (s.size() < bytes) {
    d.timestamp_ticks = ticks;
    ticks += 1;
    for (auto& v : d.value) {
      for (auto& c : v) c = noise(rng);
    }
    d.value[lp::kAccRaw][2] = -1.f + noise(rng);
    d.value[lp::kQuaternion] = {1.f, 0.f, 0.f, 0.f};
    d.value[lp::kTemperature][0] = 35.f;
    const std::size_t n = lp::encode_data_frame(1, d, fmt, f);
    std::size_t len = n;
    if (corrupt > 0 && u(rng) < corrupt) {
      if (u(rng) < 0.5) {
        f[std::uniform_int_distribution<std::size_t>(1, n - 1)(rng)] ^= 0x10;  // bit error
      } else {
        const std::size_t at = std::uniform_int_distribution<std::size_t>(1, n - 1)(rng);  // a dropped byte
        std::copy(f.begin() + static_cast<std::ptrdiff_t>(at) + 1, f.begin() + static_cast<std::ptrdiff_t>(n),
                  f.begin() + static_cast<std::ptrdiff_t>(at));
        len = n - 1;
      }
    }
    s.insert(s.end(), f.begin(), f.begin() + static_cast<std::ptrdiff_t>(len));
    ++*frames;
  }
  return s;
}

struct Result {
  double seconds;
  std::uint64_t frames;
  std::uint64_t checksum;
};

Result run_parser(const std::vector<std::uint8_t>& s, std::size_t chunk) {
  lp::Parser p;
  std::uint64_t sum = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (std::size_t pos = 0; pos < s.size(); pos += chunk) {
    const std::size_t n = std::min(chunk, s.size() - pos);
    p.feed(std::span<const std::uint8_t>(s.data() + pos, n), static_cast<imurt::Nanoseconds>(pos),
           [&](const lp::Frame& f) { sum += f.payload[4]; });
  }
  const auto t1 = std::chrono::steady_clock::now();
  return {std::chrono::duration<double>(t1 - t0).count(), p.stats().frames_ok, sum};
}

double best_of(int reps, const std::vector<std::uint8_t>& s, std::size_t chunk, Result* out) {
  double best = 1e30;
  for (int r = 0; r < reps; ++r) {
    const Result res = run_parser(s, chunk);
    if (res.seconds < best) {
      best = res.seconds;
      *out = res;
    }
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  const std::size_t mb = argc > 1 ? static_cast<std::size_t>(std::atoi(argv[1])) : 64;
  const std::size_t bytes = mb << 20;
  constexpr double kLineBytesPerSecond = 921600.0 / 10.0;  // 8N1: 10 bits per byte
  const Config configs[] = {
      {"CU3-like 0x11BAB float32", {.mask = 0x11BAB, .precision32 = true}},
      {"driver acc+gyrI int16", {.mask = 0x5, .precision32 = false}},
      {"all 17 outputs float32", {.mask = lp::kValidMask, .precision32 = true}},
  };
  std::printf("LPBUS parser benchmark: %zu MB per stream, best of 9; 921600 baud carries %.0f bytes/s\n", mb,
              kLineBytesPerSecond);
  std::printf("%-26s %-6s %-8s %10s %10s %12s %14s\n", "stream", "corr.", "chunk", "MB/s", "ns/frame", "frames",
              "x line rate");
  for (const Config& c : configs) {
    const std::size_t fsize = lp::frame_size(lp::data_payload_size(c.fmt));
    for (double corrupt : {0.0, 0.01}) {
      std::size_t frames = 0;
      const auto s = make_stream(c.fmt, bytes, corrupt, &frames);
      for (std::size_t chunk : {std::size_t{64}, std::size_t{4096}, s.size()}) {
        Result r{};
        const double t = best_of(9, s, chunk, &r);
        const double mbps = static_cast<double>(s.size()) / t / 1e6;
        char chunk_name[32];
        if (chunk == s.size()) {
          std::snprintf(chunk_name, sizeof chunk_name, "whole");
        } else {
          std::snprintf(chunk_name, sizeof chunk_name, "%zu", chunk);
        }
        std::printf("%-26s %-6s %-8s %10.0f %10.2f %12llu %14.0f\n", c.name, corrupt > 0 ? "1%" : "0%", chunk_name,
                    mbps, t * 1e9 / static_cast<double>(r.frames), static_cast<unsigned long long>(r.frames),
                    static_cast<double>(s.size()) / t / kLineBytesPerSecond);
        if (r.checksum == 42) std::printf(" ");  // keeps the callback's work observable
      }
    }
    std::printf("  frame %zu bytes: the line carries at most %.0f frames/s\n", fsize,
                kLineBytesPerSecond / static_cast<double>(fsize));
  }

  // Decoding cost: decode_data + to_sample on every frame of a clean stream.
  for (const Config& c : configs) {
    std::size_t frames = 0;
    const auto s = make_stream(c.fmt, 8u << 20, 0.0, &frames);
    lp::Parser p;
    const std::size_t psize = lp::data_payload_size(c.fmt);
    std::vector<std::uint8_t> payloads;  // contiguous, psize bytes each
    p.feed(s, 0, [&](const lp::Frame& f) { payloads.insert(payloads.end(), f.payload.begin(), f.payload.end()); });
    const std::size_t count = payloads.size() / psize;
    lp::ImuData d{};
    imurt::ImuSample smp{};
    double acc = 0;
    double best = 1e30;
    for (int rep = 0; rep < 9; ++rep) {
      const auto t0 = std::chrono::steady_clock::now();
      for (std::size_t i = 0; i < count; ++i) {
        if (!lp::decode_data(std::span<const std::uint8_t>(payloads.data() + i * psize, psize), c.fmt, d)) return 1;
        lp::to_sample(d, c.fmt, lp::GyroSource::kAuto, smp);
        acc += static_cast<double>(smp.acc[2]);
      }
      const auto t1 = std::chrono::steady_clock::now();
      best = std::min(best, std::chrono::duration<double, std::nano>(t1 - t0).count());
    }
    std::printf("decode_data + to_sample, %-26s: %.1f ns/frame (%zu frames, best of 9, check %.3f)\n", c.name,
                best / static_cast<double>(count), count, acc / static_cast<double>(9 * count));
  }
  return 0;
}
