// False frames through the session's path (tests/support/false_frames.hpp; docs/reliability.md, "False frames"):
// seeded garbage and bit-flipped real frames. With the plausibility checks no garbage becomes a sample and no frame
// sent intact is lost; without them, garbage that the checksum let through does become samples (so these tests
// would fail if the checks broke). The figures for 1e9 bytes: bench_false_frames.
#include <gtest/gtest.h>

#include <cstdio>
#include <vector>

#include "false_frames.hpp"

namespace ff = imurt::testing::false_frames;
namespace lp = imurt::lpbus;

namespace {

constexpr std::uint32_t kAccGyr = (1u << lp::kAccRaw) | (1u << lp::kGyrIRaw);
const lp::DataFormat kF32{kAccGyr, true, true, 100.f};
const lp::DataFormat kF16{kAccGyr, false, true, 100.f};

void log(const char* what, const ff::Result& r) {
  std::printf("%s: checksum_ok %llu, non_finite %llu, implausible %llu, samples %llu, false %llu, good_lost %llu\n",
              what, static_cast<unsigned long long>(r.stats.parser.frames_ok),
              static_cast<unsigned long long>(r.stats.non_finite), static_cast<unsigned long long>(r.stats.implausible),
              static_cast<unsigned long long>(r.samples), static_cast<unsigned long long>(r.false_samples),
              static_cast<unsigned long long>(r.good_lost));
}

}  // namespace

TEST(FalseFrames, TenMillionUniformRandomBytesGiveNoSample) {
  // Uniform bytes hardly ever frame: a 0x3A, a length <= 256, CR LF at its end and a matching LRC come together
  // about once in 3e14 bytes, so nothing passes the checksum here with or without the checks (the garbage below is
  // what tells the checks' worth); the parser must still see every byte and deliver nothing.
  for (const bool checks : {true, false}) {
    const ff::Result r = ff::run_session(ff::uniform_bytes(10'000'000, 42), kF32, 100, checks);
    log(checks ? "uniform, checks" : "uniform, no checks", r);
    EXPECT_EQ(r.stats.parser.bytes_total, 10'000'000u);
    EXPECT_EQ(r.samples, 0u);
    EXPECT_EQ(r.stats.samples, 0u);
  }
}

TEST(FalseFrames, GarbageTheChecksumLetThroughBecomesSamplesOnlyWithoutTheChecks) {
  // 1e7 bytes of data frames with the right framing and LRC but random sensor id and payload: every one passes
  // the parser and the size check (what a 16-bit sum cannot tell from a real frame).
  for (const lp::DataFormat& fmt : {kF32, kF16}) {
    const char* name = fmt.precision32 ? "32-bit" : "16-bit";
    const ff::Result off = ff::run_session(ff::framed_garbage(10'000'000, fmt, true, 5), fmt, 100, false);
    log(name, off);
    const std::uint64_t frames = 10'000'000 / lp::frame_size(lp::data_payload_size(fmt)) + 1;
    EXPECT_EQ(off.stats.parser.frames_ok, frames) << name;
    EXPECT_GT(off.samples, frames * 9 / 10) << name;  // all but the NaN/inf ones
    EXPECT_EQ(off.stats.implausible, 0u) << name;

    const ff::Result on = ff::run_session(ff::framed_garbage(10'000'000, fmt, true, 5), fmt, 100, true);
    log(name, on);
    EXPECT_EQ(on.stats.parser.frames_ok, frames) << name;
    EXPECT_EQ(on.samples, 0u) << name;
    EXPECT_EQ(on.stats.samples, 0u) << name;
    // Every frame is accounted for: non-finite, or dropped by the checks.
    EXPECT_EQ(on.stats.non_finite + on.stats.implausible, frames) << name;
  }
}

TEST(FalseFrames, GarbageWithARandomChecksumRarelyPassesAndNeverBecomesASampleWithTheChecks) {
  // Right framing, random LRC: about one frame in 65536 passes the checksum (1e7 bytes: ~4 of 256k).
  const ff::Result off = ff::run_session(ff::framed_garbage(10'000'000, kF32, false, 3), kF32, 100, false);
  const ff::Result on = ff::run_session(ff::framed_garbage(10'000'000, kF32, false, 3), kF32, 100, true);
  log("random LRC, no checks", off);
  log("random LRC, checks", on);
  EXPECT_GT(off.stats.parser.frames_ok, 0u);
  EXPECT_EQ(on.stats.parser.frames_ok, off.stats.parser.frames_ok);
  EXPECT_EQ(on.samples, 0u);
}

TEST(FalseFrames, BitFlipsInARealStreamLoseNoIntactFrameAndNeverGiveAWrongTimestamp) {
  // 200k frames at 100 Hz, one in 8 with 1..4 flips. The checks cannot see flips confined to value bytes (the sum
  // is the only witness there), but every false sample with a wrong timestamp or id is theirs to stop, an
  // exponent flip beyond 4x full scale too, and no frame that arrived intact may be lost for it.
  const ff::CleanStream clean{kF32, 100, 11};
  const ff::FlipOptions o{.frames = 200'000, .corrupt_every = 8, .max_flips = 4, .seed = 13};
  std::vector<ff::Truth> truth;
  ff::FlipCounts counts;
  const ff::Result off = ff::run_session(ff::flipped_frames(clean, o, truth, counts), kF32, 100, false, &truth);
  log("flips, no checks", off);
  const ff::Result on = ff::run_session(ff::flipped_frames(clean, o, truth, counts), kF32, 100, true, &truth);
  log("flips, checks", on);
  std::printf("corrupted %llu, pass checksum %llu (id/time %llu, values only %llu)\n",
              static_cast<unsigned long long>(counts.corrupted), static_cast<unsigned long long>(counts.pass_checksum),
              static_cast<unsigned long long>(counts.pass_id_or_time),
              static_cast<unsigned long long>(counts.pass_values_only));
  ASSERT_GT(counts.corrupted, 20'000u);
  ASSERT_GT(counts.pass_id_or_time, 0u);  // the stream does exercise the checks
  // Without the checks, frames with a corrupted timestamp become samples.
  EXPECT_GT(off.false_wrong_time, 0u);
  EXPECT_EQ(off.good_lost, 0u);
  // With them: none, fewer false samples in all, and not one intact frame lost.
  EXPECT_EQ(on.false_wrong_time, 0u);
  EXPECT_LT(on.false_samples, off.false_samples);
  EXPECT_LE(on.false_samples, counts.pass_values_only);
  EXPECT_EQ(on.good_lost, 0u);
  EXPECT_GT(on.stats.implausible, 0u);
}
