// Counter sets (imurt/core/counters.hpp): publish/snapshot round trip on every field (nested set included),
// iteration in declaration order, names, labels, the compile-time table checks, and a writer/reader pair whose
// snapshots never see a counter go backwards. Threaded: also runs under TSan.
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <set>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "imurt/core/counters.hpp"

namespace test_link {

struct FrameCounters {
  std::uint64_t good = 0;
  std::uint64_t bad = 0;
};
inline constexpr auto kFrameCounters = std::to_array<imurt::Counter<FrameCounters>>({
    {&FrameCounters::good, "frames_good", "frames", "frames that passed every check"},
    {&FrameCounters::bad, "frames_bad", "frames", "frames that failed a check", "broken frames"},
});
constexpr const auto& counter_table(const FrameCounters*) noexcept {
  return kFrameCounters;
}

// The declaration order (first, nested, ..., gauge) differs from the field order on purpose.
struct LinkCounters {
  FrameCounters frames{};
  std::uint64_t bytes = 0;
  std::uint64_t max_wait_ns = 0;
  std::uint64_t events = 0;
};
inline constexpr auto kLinkCounters = imurt::join(
    std::to_array<imurt::Counter<LinkCounters>>({
        {&LinkCounters::events, "events", "events", "things that happened"},
    }),
    imurt::nested<&LinkCounters::frames>(),
    std::to_array<imurt::Counter<LinkCounters>>({
        {&LinkCounters::bytes, "bytes", "bytes", "bytes read"},
        {&LinkCounters::max_wait_ns, "max_wait_ns", "ns", "longest wait", "max wait (ns)", imurt::CounterKind::kGauge},
    }));
constexpr const auto& counter_table(const LinkCounters*) noexcept {
  return kLinkCounters;
}

// A snapshot type carrying a non-counter value finds its base's table.
struct LinkStats : LinkCounters {
  int state = 7;
};

}  // namespace test_link

namespace {

using imurt::CounterInfo;
using imurt::CounterKind;
using imurt::PublishedCounters;
using test_link::LinkCounters;
using test_link::LinkStats;

// ---- compile-time checks of a table against its struct --------------------------------------------------------

struct Pair {
  std::uint64_t a = 0;
  std::uint64_t b = 0;
};
constexpr auto kMissingField = std::to_array<imurt::Counter<Pair>>({{&Pair::a, "a", "events", "a"}});
constexpr auto kDuplicateField =
    std::to_array<imurt::Counter<Pair>>({{&Pair::a, "a", "events", "a"}, {&Pair::a, "b", "events", "b"}});
constexpr auto kComplete =
    std::to_array<imurt::Counter<Pair>>({{&Pair::a, "a", "events", "a"}, {&Pair::b, "b", "events", "b"}});
constexpr auto kDuplicateName =
    std::to_array<imurt::Counter<Pair>>({{&Pair::a, "a", "events", "a"}, {&Pair::b, "a", "events", "b"}});
constexpr auto kNotSnakeCase =
    std::to_array<imurt::Counter<Pair>>({{&Pair::a, "a", "events", "a"}, {&Pair::b, "Bytes Read", "events", "b"}});
constexpr auto kNoUnit =
    std::to_array<imurt::Counter<Pair>>({{&Pair::a, "a", "events", "a"}, {&Pair::b, "b", "", "b"}});
static_assert(!imurt::declares_every_field(kMissingField));
static_assert(!imurt::declares_every_field(kDuplicateField));
static_assert(imurt::declares_every_field(kComplete));
static_assert(imurt::names_are_valid(kComplete));
static_assert(!imurt::names_are_valid(kDuplicateName));
static_assert(!imurt::names_are_valid(kNotSnakeCase));
static_assert(!imurt::names_are_valid(kNoUnit));
static_assert(imurt::declares_every_field(test_link::kLinkCounters));
static_assert(std::is_same_v<imurt::CounterStruct<LinkStats>, LinkCounters>);
static_assert(alignof(PublishedCounters<LinkCounters>) >= imurt::kCounterLine);
static_assert(sizeof(PublishedCounters<LinkCounters>) % imurt::kCounterLine == 0, "no neighbour on its lines");

// Every value distinct and non-zero: 1000 + 7 * (declaration index).
LinkCounters distinct_values() {
  LinkCounters c;
  std::uint64_t i = 0;
  for (const auto& e : imurt::counters_of<LinkCounters>()) e.ref(c) = 1000 + 7 * i++;
  return c;
}

std::vector<std::string> names_of(const LinkCounters& c) {
  std::vector<std::string> names;
  imurt::for_each_counter(c, [&](const CounterInfo& info, std::uint64_t) { names.emplace_back(info.name); });
  return names;
}

TEST(Counters, PublishSnapshotRoundTripsEveryField) {
  PublishedCounters<LinkCounters> pub;
  const LinkCounters zero = pub.snapshot();
  imurt::for_each_counter(zero, [](const CounterInfo& info, std::uint64_t v) { EXPECT_EQ(v, 0u) << info.name; });

  const LinkCounters in = distinct_values();
  pub.publish(in);
  const LinkCounters out = pub.snapshot();
  EXPECT_EQ(out.events, in.events);
  EXPECT_EQ(out.frames.good, in.frames.good);
  EXPECT_EQ(out.frames.bad, in.frames.bad);
  EXPECT_EQ(out.bytes, in.bytes);
  EXPECT_EQ(out.max_wait_ns, in.max_wait_ns);
  for (const auto& e : imurt::counters_of<LinkCounters>()) EXPECT_EQ(e.value(out), e.value(in)) << e.info().name;
}

TEST(Counters, AddSetGetReachOneField) {
  PublishedCounters<LinkCounters> pub;
  pub.add<&LinkCounters::bytes>(40);
  pub.add<&LinkCounters::bytes>();
  pub.set<&LinkCounters::max_wait_ns>(1234);
  pub.add<&LinkCounters::events>(3);
  EXPECT_EQ(pub.get<&LinkCounters::bytes>(), 41u);
  const LinkCounters s = pub.snapshot();
  EXPECT_EQ(s.bytes, 41u);
  EXPECT_EQ(s.max_wait_ns, 1234u);
  EXPECT_EQ(s.events, 3u);
  EXPECT_EQ(s.frames.good + s.frames.bad, 0u);
}

TEST(Counters, ForEachFollowsTheDeclarationOrder) {
  const LinkCounters c = distinct_values();
  EXPECT_EQ(names_of(c), (std::vector<std::string>{"events", "frames_good", "frames_bad", "bytes", "max_wait_ns"}));
  std::uint64_t expected = 1000;
  std::vector<CounterKind> kinds;
  imurt::for_each_counter(c, [&](const CounterInfo& info, std::uint64_t v) {
    EXPECT_EQ(v, expected) << info.name;
    expected += 7;
    kinds.push_back(info.kind);
  });
  EXPECT_EQ(kinds.back(), CounterKind::kGauge);
  EXPECT_EQ(kinds.front(), CounterKind::kCounter);
}

TEST(Counters, DerivedSnapshotTypesIterateTheirCounters) {
  LinkStats st;
  static_cast<LinkCounters&>(st) = distinct_values();
  std::vector<std::string> names;
  imurt::for_each_counter(st, [&](const CounterInfo& info, std::uint64_t) { names.emplace_back(info.name); });
  EXPECT_EQ(names, names_of(st));
  EXPECT_EQ(st.state, 7);
}

TEST(Counters, NamesAreUniqueAndEveryEntryIsDescribed) {
  std::set<std::string_view> seen;
  for (const auto& e : imurt::counters_of<LinkCounters>()) {
    const CounterInfo& c = e.info();
    EXPECT_FALSE(c.name.empty());
    EXPECT_FALSE(c.unit.empty()) << c.name;
    EXPECT_FALSE(c.meaning.empty()) << c.name;
    EXPECT_TRUE(seen.insert(c.name).second) << "duplicate name " << c.name;
  }
  EXPECT_EQ(seen.size(), test_link::kLinkCounters.size());
}

TEST(Counters, LabelIsTheGivenOneOrTheNameInWords) {
  const auto& t = imurt::counters_of<LinkCounters>();
  EXPECT_EQ(imurt::counter_label(t[1].info()), "frames good");
  EXPECT_EQ(imurt::counter_label(t[2].info()), "broken frames");
  EXPECT_EQ(imurt::counter_label(t[4].info()), "max wait (ns)");
}

// One writer publishing ever larger values (publish() of its own copy and add() in place, as the session and the RT
// loop do), one reader taking snapshots meanwhile: each field of a snapshot is at least what the previous one saw.
TEST(Counters, SnapshotsNeverSeeACounterGoBackwards) {
#if defined(__SANITIZE_THREAD__)
  constexpr std::uint64_t kRounds = 20'000;
#else
  constexpr std::uint64_t kRounds = 200'000;
#endif
  constexpr std::uint64_t kMinReads = 1'000;
  PublishedCounters<LinkCounters> pub;
  std::atomic<std::uint64_t> reads{0};
  std::atomic<bool> done{false};
  std::uint64_t published = 0;
  std::thread writer([&] {
    while (reads.load(std::memory_order_relaxed) == 0) std::this_thread::yield();
    LinkCounters local;
    std::uint64_t i = 0;
    // At least kRounds, and for as long as the reader needs to take kMinReads snapshots meanwhile.
    while (++i <= kRounds || reads.load(std::memory_order_relaxed) < kMinReads) {
      local.frames.good = i;
      local.frames.bad = 2 * i;
      local.bytes += 1 + i % 3;
      local.max_wait_ns = i / 2;
      local.events = i;
      pub.publish(local);
    }
    published = i - 1;
    for (std::uint64_t k = 0; k < kRounds; ++k) pub.add<&LinkCounters::events>();
    done.store(true, std::memory_order_release);
  });
  LinkCounters prev;
  std::uint64_t regressions = 0;
  for (bool last = false; !last;) {
    last = done.load(std::memory_order_acquire);
    const LinkCounters now = pub.snapshot();
    for (const auto& e : imurt::counters_of<LinkCounters>()) {
      if (e.value(now) < e.value(prev)) ++regressions;
    }
    prev = now;
    reads.fetch_add(1, std::memory_order_relaxed);
  }
  writer.join();
  EXPECT_EQ(regressions, 0u);
  EXPECT_GE(reads.load(), kMinReads);
  const LinkCounters fin = pub.snapshot();
  EXPECT_EQ(fin.frames.good, published);
  EXPECT_EQ(fin.frames.bad, 2 * published);
  EXPECT_EQ(fin.events, published + kRounds);
  EXPECT_EQ(prev.events, fin.events) << "the last snapshot was taken after the writer ended";
}

}  // namespace
