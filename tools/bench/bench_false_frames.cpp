// False frames (docs/reliability.md, "False frames"): how many frames that the device did not send become samples,
// with and without the plausibility checks (lpbus/plausibility.hpp), through the session's own path (Session over an
// in-memory transport: parser, decode_data's size check, the finite check, the checks, the clock mapper).
//   1. uniform random bytes (--bytes, default 1e9);
//   2. garbage data frames: right framing (start byte, command 9, the configured length, CR LF), random sensor id,
//      payload and LRC (--bytes), and the same with the LRC made right (min(--bytes, 1e8) bytes): garbage the
//      checksum let through, what the checks face alone;
//   3. a device's stream with bit flips: one frame in --flip-every gets 1..--max-flips flips at random bits
//      (--flip-frames frames), each delivered sample compared bit for bit with the frames sent;
//   4. the hot-path cost: ns per frame of the session's path over a clean stream, with and without the checks, and
//      of the checks alone.
// Seeded (--seed), reproducible. Plain main; prints figures.
// Usage: bench_false_frames [--bytes N] [--seed S] [--rate HZ] [--mask HEX] [--precision 16|32] [--flip-frames M]
//                           [--flip-every K] [--max-flips F] [--no-checks | --checks-only] [--skip-uniform]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "false_frames.hpp"
#include "imurt/lpbus/plausibility.hpp"

namespace ff = imurt::testing::false_frames;
namespace lp = imurt::lpbus;

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

struct Args {
  std::uint64_t bytes = 1'000'000'000;
  std::uint64_t seed = 1;
  std::uint32_t rate = 100;
  lp::DataFormat fmt{(1u << lp::kAccRaw) | (1u << lp::kGyrIRaw), true, true, 100.f};
  ff::FlipOptions flips{.frames = 2'000'000, .corrupt_every = 8, .max_flips = 4, .seed = 7};
  bool with = true, without = true, uniform = true;
};

[[noreturn]] void usage(const char* what) {
  std::fprintf(stderr,
               "bench_false_frames: error: %s\nusage: bench_false_frames [--bytes N] [--seed S] [--rate HZ] "
               "[--mask HEX] [--precision 16|32] [--flip-frames M] [--flip-every K] [--max-flips F] "
               "[--no-checks | --checks-only] [--skip-uniform]\n",
               what);
  std::exit(2);
}

std::uint64_t number(const char* flag, const char* v, int base = 10) {
  char* end = nullptr;
  const double d = base == 10 ? std::strtod(v, &end) : static_cast<double>(std::strtoull(v, &end, base));
  if (end == v || *end != '\0' || !(d >= 0) || d > 1e15)
    usage((std::string(flag) + " '" + v + "': expected a number").c_str());
  return static_cast<std::uint64_t>(d);
}

Args parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string f = argv[i];
    const auto val = [&]() -> const char* {
      if (i + 1 >= argc) usage((f + ": missing value").c_str());
      return argv[++i];
    };
    if (f == "--bytes") {
      a.bytes = number("--bytes", val());
    } else if (f == "--seed") {
      a.seed = number("--seed", val());
    } else if (f == "--rate") {
      a.rate = static_cast<std::uint32_t>(number("--rate", val()));
      if (a.rate == 0 || a.rate > 500) usage("--rate: expected 1..500 Hz (a count of 2 ms per sample at most)");
    } else if (f == "--mask") {
      a.fmt.mask = static_cast<std::uint32_t>(number("--mask", val(), 16)) & lp::kValidMask;
      if ((a.fmt.mask & ((1u << lp::kAccRaw) | (1u << lp::kGyrIRaw) | (1u << lp::kGyrIIRaw))) == 0)
        usage("--mask: expected acc raw (bit 0) or a raw gyro (bit 2 or 3)");
    } else if (f == "--precision") {
      const std::uint64_t p = number("--precision", val());
      if (p != 16 && p != 32) usage("--precision: expected 16 or 32");
      a.fmt.precision32 = p == 32;
    } else if (f == "--flip-frames") {
      a.flips.frames = number("--flip-frames", val());
    } else if (f == "--flip-every") {
      a.flips.corrupt_every = static_cast<std::uint32_t>(number("--flip-every", val()));
    } else if (f == "--max-flips") {
      a.flips.max_flips = static_cast<int>(std::clamp<std::uint64_t>(number("--max-flips", val()), 1, 8));
    } else if (f == "--no-checks") {
      a.with = false;
    } else if (f == "--checks-only") {
      a.without = false;
    } else if (f == "--skip-uniform") {
      a.uniform = false;
    } else {
      usage(("unknown option '" + f + "'").c_str());
    }
  }
  if (!a.with && !a.without) usage("--no-checks and --checks-only exclude each other");
  return a;
}

std::vector<bool> modes(const Args& a) {
  std::vector<bool> m;
  if (a.without) m.push_back(false);
  if (a.with) m.push_back(true);
  return m;
}

// One line of the garbage table.
void garbage_row(const char* source, std::uint64_t bytes, bool checks, const ff::Result& r, double s) {
  const auto& st = r.stats;
  const std::uint64_t data_ok = st.parser.frames_ok - st.other_frames - st.decode_errors;
  std::printf("  %-26s %13llu  %-6s %12llu %12llu %10llu %12llu %10llu %7.1f\n", source,
              static_cast<unsigned long long>(bytes), checks ? "on" : "off",
              static_cast<unsigned long long>(st.parser.frames_ok), static_cast<unsigned long long>(data_ok),
              static_cast<unsigned long long>(st.non_finite), static_cast<unsigned long long>(st.implausible),
              static_cast<unsigned long long>(r.false_samples), s);
}

void garbage(const Args& a) {
  std::printf("Garbage through the session's path (rate %u Hz, mask 0x%X, %d-bit, seed %llu)\n", a.rate, a.fmt.mask,
              a.fmt.precision32 ? 32 : 16, static_cast<unsigned long long>(a.seed));
  std::printf("  %-26s %13s  %-6s %12s %12s %10s %12s %10s %7s\n", "source", "bytes", "checks", "checksum_ok",
              "size_ok", "non_finite", "implausible", "samples", "s");
  if (a.uniform) {
    for (const bool c : modes(a)) {
      const auto t0 = std::chrono::steady_clock::now();
      const ff::Result r = ff::run_session(ff::uniform_bytes(a.bytes, a.seed), a.fmt, a.rate, c);
      garbage_row("uniform random bytes", a.bytes, c, r, seconds_since(t0));
    }
  }
  for (const bool c : modes(a)) {
    const auto t0 = std::chrono::steady_clock::now();
    const ff::Result r = ff::run_session(ff::framed_garbage(a.bytes, a.fmt, false, a.seed), a.fmt, a.rate, c);
    garbage_row("framed, random LRC", a.bytes, c, r, seconds_since(t0));
  }
  const std::uint64_t valid_bytes = std::min<std::uint64_t>(a.bytes, 100'000'000);
  for (const bool c : modes(a)) {
    const auto t0 = std::chrono::steady_clock::now();
    const ff::Result r = ff::run_session(ff::framed_garbage(valid_bytes, a.fmt, true, a.seed), a.fmt, a.rate, c);
    garbage_row("framed, LRC made right", valid_bytes, c, r, seconds_since(t0));
  }
  // A uniform byte is a candidate when it is 0x3A, with a length <= 256, CR LF where that length puts them, and a
  // matching LRC: 1/256 * 257/65536 * 1/65536 * 1/65536 per byte (and a data frame needs command 9 and the exact
  // length besides).
  const double p = 1.0 / 256 * 257.0 / 65536 / 65536 / 65536;
  std::printf(
      "  (uniform bytes: expected checksum_ok %.2g per %.3g bytes; a false sample needs command 9 and the "
      "configured length on top)\n\n",
      p * static_cast<double>(a.bytes), static_cast<double>(a.bytes));
}

void flips(const Args& a) {
  ff::CleanStream clean{a.fmt, a.rate, a.seed};
  std::printf(
      "Bit flips in a device's stream (%llu frames at %u Hz, mask 0x%X, %d-bit; one frame in %u gets 1..%d "
      "flips at random bits; seed %llu)\n",
      static_cast<unsigned long long>(a.flips.frames), a.rate, a.fmt.mask, a.fmt.precision32 ? 32 : 16,
      a.flips.corrupt_every, a.flips.max_flips, static_cast<unsigned long long>(a.flips.seed));
  bool printed_counts = false;
  std::printf("  %-6s %10s %12s %12s %14s %10s %10s %7s\n", "checks", "samples", "false", "wrong_time", "implausible",
              "good_lost", "harmless", "s");
  ff::FlipCounts counts;
  for (const bool c : modes(a)) {
    std::vector<ff::Truth> truth;
    const auto t0 = std::chrono::steady_clock::now();
    const ff::Result r = ff::run_session(ff::flipped_frames(clean, a.flips, truth, counts), a.fmt, a.rate, c, &truth);
    std::printf("  %-6s %10llu %12llu %12llu %14llu %10llu %10llu %7.1f\n", c ? "on" : "off",
                static_cast<unsigned long long>(r.samples), static_cast<unsigned long long>(r.false_samples),
                static_cast<unsigned long long>(r.false_wrong_time),
                static_cast<unsigned long long>(r.stats.implausible), static_cast<unsigned long long>(r.good_lost),
                static_cast<unsigned long long>(r.corrupted_harmless), seconds_since(t0));
    printed_counts = true;
  }
  if (printed_counts) {
    std::printf(
        "  corrupted frames %llu; still a data frame of the right size for the parser (checksum passed): %llu "
        "(id or timestamp changed: %llu, values only: %llu)\n",
        static_cast<unsigned long long>(counts.corrupted), static_cast<unsigned long long>(counts.pass_checksum),
        static_cast<unsigned long long>(counts.pass_id_or_time),
        static_cast<unsigned long long>(counts.pass_values_only));
    std::printf("  by flips:");
    for (int f = 1; f <= a.flips.max_flips; ++f)
      std::printf("  %d: %llu of %llu", f, static_cast<unsigned long long>(counts.pass_by_flips[f]),
                  static_cast<unsigned long long>(counts.corrupted_by_flips[f]));
    std::printf(
        "\n  (false: samples not bit for bit a frame sent; wrong_time: of those, with a timestamp none of "
        "the frames near it had; harmless: corrupted frames whose sample came out intact, e.g. only the id "
        "and LRC flipped)\n\n");
  }
}

void hot_path(const Args& a) {
  const ff::CleanStream clean{a.fmt, a.rate, a.seed};
  constexpr std::uint64_t kFrames = 1'000'000;
  std::vector<std::uint8_t> bytes;
  std::array<std::uint8_t, lp::kMaxFrameSize> f{};
  for (std::uint64_t k = 0; k < kFrames; ++k) {
    const std::size_t n = clean.encode(k, f);
    bytes.insert(bytes.end(), f.begin(), f.begin() + static_cast<std::ptrdiff_t>(n));
  }
  const auto replay = [&bytes]() {
    return ff::Generator([&bytes, pos = std::size_t{0}](std::span<std::uint8_t> out) mutable {
      const std::size_t n = std::min(out.size(), bytes.size() - pos);
      std::memcpy(out.data(), bytes.data() + pos, n);
      pos += n;
      return n;
    });
  };
  std::printf("Hot path: the session's path over %llu clean frames (best of 5, ns per frame)\n",
              static_cast<unsigned long long>(kFrames));
  double best[2] = {1e30, 1e30};
  for (int rep = 0; rep < 5; ++rep) {
    for (const bool c : {false, true}) {
      const auto t0 = std::chrono::steady_clock::now();
      const ff::Result r = ff::run_session(replay(), a.fmt, a.rate, c);
      const double ns = seconds_since(t0) * 1e9 / static_cast<double>(kFrames);
      if (r.samples != kFrames)
        std::printf("  (run %s checks delivered %llu samples)\n", c ? "with" : "without",
                    static_cast<unsigned long long>(r.samples));
      best[c ? 1 : 0] = std::min(best[c ? 1 : 0], ns);
    }
  }
  std::printf("  session path without checks %.1f ns/frame, with checks %.1f ns/frame (difference %+.1f)\n", best[0],
              best[1], best[1] - best[0]);
  // The checks alone: values_in_range + StreamCheck::update per frame.
  std::vector<imurt::ImuSample> samples(4096);
  for (std::size_t k = 0; k < samples.size(); ++k) {
    lp::to_sample(clean.frame_data(k), a.fmt, lp::GyroSource::kAuto, samples[k]);
  }
  // The count steps of one second of frames (a whole number of counts: 500), so the loop does no division.
  std::vector<std::uint32_t> steps(a.rate);
  for (std::uint32_t j = 0; j < a.rate; ++j) steps[j] = ((j + 1) * 500) / a.rate - (j * 500) / a.rate;
  double best_check = 1e30, best_loop = 1e30;
  std::uint64_t delivered = 0;
  for (int rep = 0; rep < 5; ++rep) {
    for (const bool run_checks : {false, true}) {
      lp::StreamCheck check(a.rate);
      const std::uint64_t n = 20'000'000;
      std::uint32_t t = clean.t0, j = 0;
      const auto t0 = std::chrono::steady_clock::now();
      for (std::uint64_t k = 0; k < n; ++k) {
        const imurt::ImuSample& s = samples[k & 4095];
        if (run_checks) {
          if (!lp::values_in_range(s, a.fmt)) continue;
          const lp::StreamCheck::Decision d = check.update(1, t);
          delivered += (d.deliver ? 1u : 0u) + (d.release_held ? 1u : 0u);
        } else {
          delivered += s.sensor_ticks & 1u;  // the loop's own cost: the same loads
        }
        t += steps[j];
        j = j + 1 == a.rate ? 0 : j + 1;
      }
      double& b = run_checks ? best_check : best_loop;
      b = std::min(b, seconds_since(t0) * 1e9 / static_cast<double>(n));
    }
  }
  best_check -= best_loop;
  std::printf(
      "  the checks alone (values_in_range + StreamCheck::update, on-time frames, minus the loop's %.2f "
      "ns): %.2f ns/frame (checksum of the run %llu)\n",
      best_loop, best_check, static_cast<unsigned long long>(delivered));
}

}  // namespace

int main(int argc, char** argv) {
  const Args a = parse(argc, argv);
  const auto t0 = std::chrono::steady_clock::now();
  garbage(a);
  flips(a);
  hot_path(a);
  std::printf("\ntotal %.1f s\n", seconds_since(t0));
  return 0;
}
