// IG1-CAN decode throughput: frames/s through can::Decoder (cycle assembly, mapping, scaling, the index x period
// clock model), both modes and precisions, clean and with a foreign node and 1 % dropped frames; and candump -L
// line parsing (lines/s). Google Benchmark; the figure is the "frames_per_s" / "lines_per_s" counter.
// Run: build/release/tools/bench/bench_can [--benchmark_filter=Decode]
#include <benchmark/benchmark.h>

#include <random>
#include <string>
#include <vector>

#include "can_frames.hpp"
#include "imurt/can/can.hpp"
#include "imurt/can/candump.hpp"

using namespace imurt;

namespace {

std::vector<can::Frame> bus(const can::CanConfig& cfg, int cycles, bool faults) {
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0, 0.01);
  std::uniform_real_distribution<double> u(0, 1);
  can::CanConfig other = cfg;
  other.node_id = static_cast<std::uint8_t>(cfg.node_id + 10);
  std::vector<can::Frame> out;
  for (int k = 0; k < cycles; ++k) {
    can::ChannelValues v{};
    for (auto& x : v) x = noise(rng);
    v[2] = 1.0;
    const auto c = test::can_cycle(cfg, v, 1'000'000'000LL + k * 2'500'000LL);  // 400 Hz
    for (const can::Frame& f : c) {
      if (!faults || u(rng) >= 0.01) out.push_back(f);
    }
    if (faults) {
      const auto o = test::can_cycle(other, v, 1'000'000'000LL + k * 2'500'000LL + 1'000'000);
      out.insert(out.end(), o.begin(), o.end());
    }
  }
  return out;
}

void decode(benchmark::State& state, can::Mode mode, can::Precision precision, bool faults) {
  can::CanConfig cfg;
  cfg.mode = mode;
  cfg.precision = precision;
  cfg.rate_hz = 400;
  const std::vector<can::Frame> frames = bus(cfg, 4096, faults);
  can::Decoder d(cfg);
  ImuSample s;
  std::size_t i = 0;
  std::uint64_t samples = 0;
  for (auto _ : state) {
    samples += d.feed(frames[i], s) ? 1 : 0;
    benchmark::DoNotOptimize(s);
    if (++i == frames.size()) i = 0;
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["samples"] = static_cast<double>(samples);
}

void BM_Decode_CanOpen16(benchmark::State& s) {
  decode(s, can::Mode::kCanOpen, can::Precision::k16, false);
}
void BM_Decode_CanOpen32(benchmark::State& s) {
  decode(s, can::Mode::kCanOpen, can::Precision::k32, false);
}
void BM_Decode_Sequential16(benchmark::State& s) {
  decode(s, can::Mode::kSequential, can::Precision::k16, false);
}
void BM_Decode_CanOpen16_ForeignNodeAndDrops(benchmark::State& s) {
  decode(s, can::Mode::kCanOpen, can::Precision::k16, true);
}
BENCHMARK(BM_Decode_CanOpen16);
BENCHMARK(BM_Decode_CanOpen32);
BENCHMARK(BM_Decode_Sequential16);
BENCHMARK(BM_Decode_CanOpen16_ForeignNodeAndDrops);

void BM_CandumpParseLine(benchmark::State& state) {
  can::CanConfig cfg;
  std::vector<std::string> lines;
  char buf[can::kMaxLineSize];
  for (const can::Frame& f : bus(cfg, 256, false))
    lines.emplace_back(buf, can::format_line(f, 1'700'000'000'000'000'000LL + f.rx_time_ns, "can0", buf, sizeof buf));
  std::size_t i = 0;
  can::Frame f;
  std::string_view iface;
  for (auto _ : state) {
    benchmark::DoNotOptimize(can::parse_line(lines[i], f, iface));
    if (++i == lines.size()) i = 0;
  }
  state.counters["lines_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_CandumpParseLine);

}  // namespace

BENCHMARK_MAIN();
