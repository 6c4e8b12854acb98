// The statistics report (report.hpp) reads the counter declarations: every declared SessionStats, PipelineStats and
// RtLoopStats counter is a line of summary(), with its label and value, in declaration order; the labels printed
// by `imurt stream/record/replay` are pinned here.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "imurt/core/counters.hpp"
#include "imurt/pipeline/online_allan.hpp"
#include "imurt/pipeline/pipeline.hpp"
#include "imurt/pipeline/report.hpp"

using namespace imurt;

namespace {

const std::string kPrefix = "imurt test:   ";

// Every counter of the set in s gets a distinct value: base + declaration index.
template <class S>
void fill(S& s, std::uint64_t base) {
  std::uint64_t i = 0;
  for (const auto& e : counters_of<S>()) e.ref(s) = base + i++;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

// Index in `lines` of the line reporting counter c with value v; -1 when absent.
long find_line(const std::vector<std::string>& lines, const CounterInfo& c, std::uint64_t v) {
  char b[160];
  std::snprintf(b, sizeof b, "%-26s %llu", counter_label(c).c_str(), static_cast<unsigned long long>(v));
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (lines[i] == kPrefix + b) return static_cast<long>(i);
  }
  return -1;
}

// Each counter of s is a line, after the previous one of the same kind.
template <class S>
void expect_every_counter(const std::vector<std::string>& lines, const S& s, const char* set) {
  long prev[2] = {-1, -1};
  for_each_counter(s, [&](const CounterInfo& c, std::uint64_t v) {
    const long at = find_line(lines, c, v);
    EXPECT_GE(at, 0) << set << "." << c.name << " is not in the summary";
    long& p = prev[c.kind == CounterKind::kGauge ? 1 : 0];
    EXPECT_GT(at, p) << set << "." << c.name << " is out of declaration order";
    p = at;
  });
}

session::SessionStats session_stats() {
  session::SessionStats s;
  fill(s, 1000);
  s.state = session::SessionState::kStreaming;
  return s;
}

pipeline::ImuPipelineStats pipeline_stats() {
  pipeline::ImuPipelineStats p;
  fill(p, 3000);
  p.session = session_stats();
  fill(p.rt, 2000);
  p.rt.service_histogram[5] = 10;  // p99 <= 32 ns
  return p;
}

TEST(Report, SummaryListsEverySessionCounter) {
  const session::SessionStats s = session_stats();
  const auto lines = lines_of(pipeline::summary(s, nullptr, kPrefix));
  expect_every_counter(lines, s, "session");
  EXPECT_EQ(lines.size(), session::kSessionCounters.size());
}

TEST(Report, SummaryWithAPipelineListsItsAndTheRtLoopsCountersToo) {
  const pipeline::ImuPipelineStats p = pipeline_stats();
  const auto lines = lines_of(pipeline::summary(p.session, &p, kPrefix));
  expect_every_counter(lines, p.session, "session");
  expect_every_counter(lines, static_cast<const pipeline::PipelineCounters&>(p), "pipeline");
  expect_every_counter(lines, p.rt, "rt");
  EXPECT_EQ(lines.size(), session::kSessionCounters.size() + pipeline::kPipelineCounters.size() +
                              rt::kRtLoopCounters.size() + 1);  // + the p99 from the histogram
  const std::string p99 = kPrefix + "rt service p99 (ns, <=)    32";
  const std::string max = kPrefix + "rt service max (ns)        2004";
  ASSERT_EQ(lines.end()[-2], p99);
  ASSERT_EQ(lines.end()[-1], max);
}

// The words the CLI prints, in order (what users and scripts read; a renamed counter changes them).
TEST(Report, LabelsAreTheOnesTheCliPrints) {
  const pipeline::ImuPipelineStats p = pipeline_stats();
  std::vector<std::string> labels;
  for (const std::string& l : lines_of(pipeline::summary(p.session, &p, kPrefix))) {
    const std::string text = l.substr(kPrefix.size(), 26);
    labels.push_back(text.substr(0, text.find_last_not_of(' ') + 1));
  }
  const std::vector<std::string> expected = {"samples",
                                             "frames ok",
                                             "bad checksum",
                                             "bad terminator",
                                             "oversize length",
                                             "bytes skipped",
                                             "bytes total",
                                             "bytes in frames",
                                             "bytes read",
                                             "decode errors",
                                             "non-finite frames",
                                             "implausible frames",
                                             "other frames",
                                             "gaps",
                                             "samples missing",
                                             "sensor resets",
                                             "stalls",
                                             "hang-ups",
                                             "reconnects",
                                             "open failures",
                                             "ack timeouts",
                                             "retries",
                                             "nacks",
                                             "io errors",
                                             "device restarts",
                                             "foreign devices",
                                             "raw ring overflows",
                                             "aux ring overflows",
                                             "output ring overflows",
                                             "rt loop processed",
                                             "rt wakeups",
                                             "rt idle timeouts",
                                             "rt stage swaps",
                                             "rt service p99 (ns, <=)",
                                             "rt service max (ns)"};
  EXPECT_EQ(labels, expected);
}

// The diagnostics keys: snake_case names, unique in each set (the compile-time check says so too; this is the list
// the daemon will publish).
TEST(Report, CounterNamesAreUniquePerSet) {
  auto unique = [](const auto& table) {
    std::set<std::string_view> names;
    for (const auto& e : table) {
      EXPECT_FALSE(e.info().name.empty());
      EXPECT_FALSE(e.info().unit.empty()) << e.info().name;
      EXPECT_TRUE(names.insert(e.info().name).second) << e.info().name;
    }
    return names.size() == table.size();
  };
  EXPECT_TRUE(unique(session::kSessionCounters));
  EXPECT_TRUE(unique(rt::kRtLoopCounters));
  EXPECT_TRUE(unique(pipeline::kPipelineCounters));
  EXPECT_TRUE(unique(lpbus::kParserCounters));
  EXPECT_TRUE(unique(pipeline::kOnlineAllanCounters));
}

}  // namespace
