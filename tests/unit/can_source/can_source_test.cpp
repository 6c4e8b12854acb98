// can_source::CanSource over a scripted link: every sample reaches the sink, a link that goes down is reopened
// (with the decoder restarted), a silent bus counts one stall, and streaming allocates nothing per frame.
#include <gtest/gtest.h>

#include <deque>
#include <vector>

#define IMURT_ALLOC_COUNTER_DEFINE_OPERATORS
#include "alloc_counter.hpp"
#include "can_frames.hpp"
#include "imurt/can_source/can_source.hpp"
#include "imurt/can_source/link.hpp"

using namespace imurt;

namespace {

// A link that plays a script: batches of frames, "down" events, and silences; opens fail while `absent`.
class ScriptLink final : public can_source::FrameLink {
 public:
  struct Step {
    std::vector<can::Frame> frames;  // empty with down == false: a silence of `silence_ns`
    bool down = false;
    Nanoseconds silence_ns = 0;
  };
  std::deque<Step> script;
  int opens = 0, fail_opens = 0;
  bool replay = false;

  Status open() override {
    ++opens;
    if (fail_opens > 0) {
      --fail_opens;
      return fail("script0: no such CAN interface: No such device", 19);
    }
    open_ = true;
    return {};
  }
  can_source::LinkResult read(std::span<can::Frame> out, Nanoseconds deadline_ns) noexcept override {
    if (script.empty()) {
      if (replay) return {can_source::LinkStatus::kDown, 0, 0};
      stop_target->request_stop();
      return {can_source::LinkStatus::kTimeout, 0, 0};
    }
    Step& s = script.front();
    if (s.down) {
      script.pop_front();
      return {can_source::LinkStatus::kDown, 0, 100};
    }
    if (s.frames.empty()) {
      const Nanoseconds from = monotonic_now();
      const Nanoseconds until = std::min(deadline_ns, from + s.silence_ns);
      while (monotonic_now() < until) {
      }
      s.silence_ns -= monotonic_now() - from;
      if (s.silence_ns <= 0) script.pop_front();
      return {can_source::LinkStatus::kTimeout, 0, 0};
    }
    std::size_t k = 0;
    while (k < out.size() && !s.frames.empty()) {
      out[k++] = s.frames.front();
      s.frames.erase(s.frames.begin());
    }
    if (s.frames.empty()) script.pop_front();
    return {can_source::LinkStatus::kOk, k, 0};
  }
  can_source::LinkResult write(const can::Frame&) noexcept override { return {}; }
  void close() noexcept override { open_ = false; }
  [[nodiscard]] bool is_open() const noexcept override { return open_; }
  [[nodiscard]] std::string_view name() const noexcept override { return "script0"; }
  [[nodiscard]] bool is_replay() const noexcept override { return replay; }
  SampleSource* stop_target = nullptr;

 private:
  bool open_ = false;
};

struct Collect final : SampleSink {
  std::vector<ImuSample> got;
  bool refuse = false;
  bool on_sample(const ImuSample& s) noexcept override {
    if (refuse) return false;
    got.push_back(s);
    return true;
  }
};

std::vector<can::Frame> cycles(const can::CanConfig& cfg, int first, int n, Nanoseconds t0) {
  std::vector<can::Frame> out;
  for (int k = first; k < first + n; ++k) {
    can::ChannelValues v{};
    v[0] = k;  // acc x carries the cycle number (g)
    v[3] = 1;
    v[4] = 2;
    v[5] = 3;
    const auto c = test::can_cycle(cfg, v, t0 + k * 10'000'000LL);
    out.insert(out.end(), c.begin(), c.end());
  }
  return out;
}

can_source::CanSourceConfig fast_config() {
  can_source::CanSourceConfig c;
  c.backoff_initial_ns = 1'000'000;
  c.backoff_max_ns = 2'000'000;
  c.poll_interval_ns = 20'000'000;
  c.stall_timeout_ns = 50'000'000;
  return c;
}

}  // namespace

TEST(CanSource, StreamsEverySampleAndSurvivesTheInterfaceGoingDown) {
  can_source::CanSourceConfig cfg = fast_config();
  ScriptLink link;
  const Nanoseconds t0 = monotonic_now();
  link.script.push_back({cycles(cfg.can, 0, 10, t0)});
  link.script.push_back({{}, true});  // ENETDOWN
  link.fail_opens = 2;                // the interface is gone for two reopen attempts
  link.script.push_back({cycles(cfg.can, 20, 10, t0)});
  can_source::CanSource src(link, cfg);
  link.stop_target = &src;
  link.fail_opens = 0;
  ASSERT_TRUE(src.connect());
  link.fail_opens = 2;
  Collect sink;
  ASSERT_TRUE(src.stream(sink, 0));
  ASSERT_EQ(sink.got.size(), 20u);
  for (std::size_t i = 0; i < sink.got.size(); ++i) {
    const double want = static_cast<double>(i < 10 ? i : i + 10);
    EXPECT_NEAR(sink.got[i].acc[0], want * kStandardGravity, 1e-3) << i;
  }
  EXPECT_EQ(sink.got[10].sequence, 20u);  // the receive times carry the index across the outage
  const can_source::CanSourceCounters st = src.stats();
  EXPECT_EQ(st.link_downs, 1u);
  EXPECT_EQ(st.reconnects, 1u);
  EXPECT_EQ(st.open_failures, 2u);
  EXPECT_EQ(st.decoder.samples, 20u);
  EXPECT_EQ(st.decoder.incomplete_cycles, 0u);
  EXPECT_EQ(link.opens, 4);
}

TEST(CanSource, SilenceCountsOneStallAndRefusedSamplesAreOverflows) {
  can_source::CanSourceConfig cfg = fast_config();
  ScriptLink link;
  const Nanoseconds t0 = monotonic_now();
  link.script.push_back({cycles(cfg.can, 0, 3, t0)});
  link.script.push_back({{}, false, 200'000'000});
  can_source::CanSource src(link, cfg);
  link.stop_target = &src;
  ASSERT_TRUE(src.connect());
  Collect sink;
  sink.refuse = true;
  ASSERT_TRUE(src.stream(sink, 0));
  const can_source::CanSourceCounters st = src.stats();
  EXPECT_EQ(st.stalls, 1u);
  EXPECT_EQ(st.ring_overflows, 3u);
}

TEST(CanSource, ReplayEndsAtTheEndOfTheLogAndNoReconnectMeansStop) {
  can_source::CanSourceConfig cfg = fast_config();
  ScriptLink log;
  log.replay = true;
  log.script.push_back({cycles(cfg.can, 0, 5, 0)});
  can_source::CanSource a(log, cfg);
  ASSERT_TRUE(a.connect());
  Collect s1;
  ASSERT_TRUE(a.stream(s1, 0));
  EXPECT_EQ(s1.got.size(), 5u);
  EXPECT_EQ(a.stats().link_downs, 0u);

  cfg.reconnect = false;
  ScriptLink live;
  live.script.push_back({{}, true});
  can_source::CanSource b(live, cfg);
  live.stop_target = &b;
  ASSERT_TRUE(b.connect());
  Collect s2;
  ASSERT_TRUE(b.stream(s2, 0));
  EXPECT_EQ(b.stats().link_downs, 1u);
  EXPECT_EQ(live.opens, 1);

  cfg.reconnect = true;
  cfg.give_up_after_ns = 5'000'000;
  ScriptLink gone;
  gone.script.push_back({{}, true});
  can_source::CanSource c(gone, cfg);
  gone.stop_target = &c;
  ASSERT_TRUE(c.connect());
  gone.fail_opens = 1000;
  Collect s3;
  const Status r = c.stream(s3, 0);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message, "gave up reconnecting to script0");
}

TEST(CanSource, StreamingAllocatesNothingPerFrame) {
  can_source::CanSourceConfig cfg = fast_config();
  ScriptLink link;
  link.replay = true;
  for (int b = 0; b < 20; ++b) link.script.push_back({cycles(cfg.can, b * 50, 50, 0)});
  can_source::CanSource src(link, cfg);
  ASSERT_TRUE(src.connect());
  struct Count final : SampleSink {
    std::uint64_t n = 0;
    bool on_sample(const ImuSample&) noexcept override {
      ++n;
      return true;
    }
  } sink;
  // The script's own bookkeeping (deque pops, vector erase) frees but never allocates while streaming.
  const test::alloc::Counts before = test::alloc::snapshot();
  {
    test::alloc::CountOnThisThread count;
    ASSERT_TRUE(src.stream(sink, 0));
  }
  EXPECT_EQ((test::alloc::snapshot() - before).allocs, 0u);
  EXPECT_EQ(sink.n, 1000u);
}

TEST(SocketCanLink, OpenFailureNamesTheInterfaceAndErrno) {
  can_source::SocketCanLink link("imurtnone0");
  const Status s = link.open();
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().message.rfind("imurtnone0: ", 0), 0u) << s.error().message;
  EXPECT_NE(s.error().code, 0);
  EXPECT_FALSE(link.is_open());
  can_source::SocketCanLink bad("");
  EXPECT_NE(bad.open().error().message.find("expected a CAN interface name"), std::string::npos);
  can::CanConfig c;
  EXPECT_EQ(can_source::node_ids(c), (std::vector<std::uint32_t>{0x181, 0x281, 0x381, 0x481, 0x701}));
}
