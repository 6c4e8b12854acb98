// hil: `imurt stream --calib FILE --csv OUT` as a separate process (the daemon as a user runs it) on `imurt sim --pty`.
// SIGHUP with a broken file: the stream goes on, stderr names the field, the rows keep the last good calibration.
// SIGHUP with a second good file: later rows are exactly that calibration applied to the simulator's frames
// (--truth). SIGTERM: exit 0 and the counters report 1 reload ok, 1 rejected. No timing is asserted: every wait
// polls with a generous deadline.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "sim_process.hpp"
#include "temp_files.hpp"
#include "wire_truth.hpp"

using namespace imurt;

namespace {

std::string tmp_dir(const std::string& name) {
  const std::string d = std::string(IMURT_BINARY_DIR) + "/hil_daemon_" + name + "_" + std::to_string(::getpid());
  std::filesystem::create_directories(d);
  return d;
}

using imurt::test::write_text;

// a = T K (raw - b) for one triad, in doubles (the file's numbers).
struct Triad {
  std::array<std::array<double, 3>, 3> T{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
  std::array<double, 3> K{1, 1, 1}, b{0, 0, 0};
};
struct Calib {
  Triad acc, gyr;
};

// Shortest round-trip text of each number; NaN as YAML writes it (.nan).
std::string vec(const std::array<double, 3>& v) {
  std::string out = "[";
  for (std::size_t i = 0; i < 3; ++i) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.17g", v[i]);
    out += (i ? ", " : "") + std::string(std::isnan(v[i]) ? ".nan" : buf);
  }
  return out + "]";
}

std::string triad_yaml(const char* name, const char* unit, const Triad& t) {
  return std::string(name) + ":\n  raw_unit: " + unit + "\n  output_unit: " + unit + "\n  T: [" + vec(t.T[0]) + ", " +
         vec(t.T[1]) + ", " + vec(t.T[2]) + "]\n  K: " + vec(t.K) + "\n  b: " + vec(t.b) + "\n";
}

std::string calib_yaml(const Calib& c, const std::string& date) {
  return "imurt_calibration: 1\nconvention: \"a = T K (raw - b)\"\ndate: " + date + "\nmethod: six-face\n" +
         triad_yaml("accelerometer", "m/s^2", c.acc) + triad_yaml("gyroscope", "rad/s", c.gyr);
}

// What the float corrector computes: M = float(T K), b = float(b), float arithmetic.
std::array<double, 3> apply(const Triad& t, const float (&raw)[3]) {
  std::array<double, 3> out{};
  float x[3];
  for (int j = 0; j < 3; ++j) x[j] = raw[j] - static_cast<float>(t.b[static_cast<std::size_t>(j)]);
  for (std::size_t i = 0; i < 3; ++i) {
    float acc = 0;
    for (std::size_t j = 0; j < 3; ++j) acc += static_cast<float>(t.T[i][j] * t.K[j]) * x[j];
    out[i] = acc;
  }
  return out;
}

using TruthRow = test::WireTruthRow;

// The frames the simulator sent unchanged.
std::vector<TruthRow> read_truth(const std::string& path) {
  std::vector<TruthRow> rows;
  for (const auto& r : test::read_wire_truth(path))
    if (r.sent && r.intact) rows.push_back(r);
  return rows;
}

struct CsvRow {
  std::size_t begin = 0, end = 0;  // byte offsets in the file
  double gyr[3]{}, acc[3]{};
};

std::vector<CsvRow> read_csv(const std::string& path) {
  std::vector<CsvRow> rows;
  std::ifstream f(path);
  std::string line;
  std::size_t pos = 0;
  while (std::getline(f, line)) {
    CsvRow r;
    r.begin = pos;
    pos += line.size() + 1;
    r.end = pos;
    long long t = 0;
    if (line.empty() || line[0] == '#') continue;
    if (std::sscanf(line.c_str(), "%lld,%lf,%lf,%lf,%lf,%lf,%lf", &t, &r.gyr[0], &r.gyr[1], &r.gyr[2], &r.acc[0],
                    &r.acc[1], &r.acc[2]) == 7)
      rows.push_back(r);
  }
  return rows;
}

std::size_t file_size(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 ? static_cast<std::size_t>(st.st_size) : 0;
}

// Polls until the file is larger than `bytes` (the daemon writes its CSV in stdio buffer chunks).
bool wait_for_size(const std::string& path, std::size_t bytes, test::Process& daemon, int timeout_ms) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (std::chrono::steady_clock::now() < end) {
    if (file_size(path) > bytes) return true;
    if (!daemon.running()) return false;
    daemon.pump(50);
  }
  return false;
}

bool near(double got, double want) {
  return std::fabs(got - want) <= 1e-5 * (1.0 + std::fabs(want));
}

bool matches(const CsvRow& row, const Calib& c, const TruthRow& t) {
  const auto a = apply(c.acc, t.acc), g = apply(c.gyr, t.gyr);
  for (std::size_t i = 0; i < 3; ++i)
    if (!near(row.acc[i], a[i]) || !near(row.gyr[i], g[i])) return false;
  return true;
}

// For each CSV row: 1 or 2 when it is c1 or c2 applied to a simulator frame (frames matched in order), 0 when neither.
std::vector<int> classify(const std::vector<CsvRow>& rows, const std::vector<TruthRow>& frames, const Calib& c1,
                          const Calib& c2) {
  std::vector<int> which(rows.size(), 0);
  std::size_t j = 0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    for (std::size_t k = j; k < frames.size(); ++k) {
      if (matches(rows[i], c1, frames[k])) which[i] = 1;
      if (which[i] == 0 && matches(rows[i], c2, frames[k])) which[i] = 2;
      if (which[i] != 0) {
        j = k + 1;
        break;
      }
    }
  }
  return which;
}

// Writes a temporary file and renames it over path, as save_calibration() and most editors do.
void replace_file(const std::string& path, const std::string& text) {
  write_text(path + ".tmp", text);
  std::filesystem::rename(path + ".tmp", path);
}

std::uint64_t counter(const std::string& err, const std::string& name) {
  const auto at = err.find(name + " ");
  if (at == std::string::npos) return ~0ull;
  return std::stoull(err.substr(at + name.size()));
}

}  // namespace

TEST(HilDaemon, SighupReloadsAGoodCalibrationAndKeepsTheLastGoodOneOnABadFile) {
  const std::string dir = tmp_dir("reload");
  const std::string link = dir + "/ig1", truth = dir + "/truth.csv", cal = dir + "/cal.yaml", csv = dir + "/out.csv";
  test::SimProcess sim;
  ASSERT_TRUE(sim.start(
      {"--link", link, "--profile", "static", "--seed", "21", "--rate", "100", "--duration", "0", "--truth", truth}))
      << sim.first_line();

  Calib c1;
  c1.acc.K = {1.01, 0.99, 1.02};
  c1.acc.b = {0.1, -0.2, 0.3};
  c1.gyr.b = {0.001, -0.002, 0.003};
  Calib c2;  // clearly different: misalignment, scales of +-20 %, biases of 0.5-1 m/s^2 and 0.01-0.03 rad/s
  c2.acc.T = {{{1, 0.01, 0}, {0, 1, -0.02}, {0, 0, 1}}};
  c2.acc.K = {1.2, 0.8, 1.1};
  c2.acc.b = {0.5, -0.5, 1.0};
  c2.gyr.K = {1.1, 1.0, 0.9};
  c2.gyr.b = {0.01, 0.02, -0.03};
  write_text(cal, calib_yaml(c1, "2026-12-13T19:20:00Z"));

  test::Process daemon;
  ASSERT_TRUE(daemon.start(
      {IMURT_CLI, "stream", "--port", link, "--rate", "100", "--rt-priority", "0", "--calib", cal, "--csv", csv},
      test::Stderr::kPipe));
  ASSERT_NE(daemon.wait_for_text("firmware", true, 60000), std::string::npos) << daemon.err();
  ASSERT_TRUE(wait_for_size(csv, 8192, daemon, 60000)) << "no samples flowing\n" << daemon.err();

  // (a) A broken file (NaN in accelerometer.K[1]): rejected, named, the daemon goes on with c1.
  Calib broken = c2;
  broken.acc.K[1] = std::nan("");
  write_text(cal, calib_yaml(broken, "2027-01-01T00:00:00Z"));
  ASSERT_TRUE(daemon.signal(SIGHUP));
  const std::size_t rej = daemon.wait_for_text("rejected", true, 60000);
  ASSERT_NE(rej, std::string::npos) << daemon.err();
  const std::size_t after_reject = file_size(csv);  // the daemon flushed its CSV before it printed the line
  const std::string rej_line = daemon.err().substr(daemon.err().rfind('\n', rej) + 1);
  EXPECT_EQ(rej_line.rfind("imurt stream: error: reload rejected: " + cal + ":", 0), 0u) << rej_line;
  EXPECT_NE(rej_line.find("accelerometer.K[1]"), std::string::npos) << rej_line;
  EXPECT_NE(rej_line.find("keeping the calibration loaded at "), std::string::npos) << rej_line;
  EXPECT_NE(rej_line.find(" from " + cal), std::string::npos) << rej_line;
  ASSERT_TRUE(wait_for_size(csv, after_reject + 8192, daemon, 60000)) << "stream stopped after the rejected reload\n"
                                                                      << daemon.err();
  EXPECT_TRUE(daemon.running());

  // (b) A second good file: in effect for the later rows.
  write_text(cal, calib_yaml(c2, "2027-01-02T00:00:00Z"));
  const std::size_t before_good = file_size(csv);  // every row up to here was written before the SIGHUP
  ASSERT_TRUE(daemon.signal(SIGHUP));
  const std::size_t ok = daemon.wait_for_text("calibration reloaded from " + cal, true, 60000);
  ASSERT_NE(ok, std::string::npos) << daemon.err();
  EXPECT_NE(daemon.err().find("date 2027-01-02T00:00:00Z", ok), std::string::npos) << daemon.err();
  const std::size_t after_good = file_size(csv);
  ASSERT_TRUE(wait_for_size(csv, after_good + 8192, daemon, 60000)) << daemon.err();

  // (c) SIGTERM: a clean end with the counters.
  EXPECT_EQ(daemon.stop(SIGTERM, 60000), 0) << daemon.err();
  EXPECT_EQ(counter(daemon.err(), "calib reloads ok"), 1u) << daemon.err();
  EXPECT_EQ(counter(daemon.err(), "calib reloads rejected"), 1u) << daemon.err();
  EXPECT_EQ(sim.stop(SIGTERM), 0);

  // Every row is c1 or c2 applied to a simulator frame, in order; c1 up to the good reload, c2 after it.
  const auto frames = read_truth(truth);
  const auto rows = read_csv(csv);
  ASSERT_GT(frames.size(), 300u);
  ASSERT_GT(rows.size(), 300u);
  const std::vector<int> cls = classify(rows, frames, c1, c2);
  std::size_t unknown = 0, c1_after_reject = 0, c2_rows = 0, c2_before_sighup = 0, back_to_c1 = 0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const CsvRow& r = rows[i];
    const int which = cls[i];
    if (which == 0) {
      ++unknown;
      continue;
    }
    if (which == 1) {
      if (r.begin >= after_reject && r.end <= before_good) ++c1_after_reject;
    } else {
      ++c2_rows;
      if (r.end <= before_good) ++c2_before_sighup;
    }
    if (which == 1 && c2_rows > 0) ++back_to_c1;
  }
  EXPECT_EQ(unknown, 0u) << "rows that are neither calibration applied to a frame (NaN, or the broken file applied)";
  EXPECT_GT(c1_after_reject, 50u) << "rows between the rejected and the good reload must keep c1";
  EXPECT_EQ(c2_before_sighup, 0u);
  EXPECT_GT(c2_rows, 50u);
  EXPECT_EQ(back_to_c1, 0u);
  std::filesystem::remove_all(dir);
}

TEST(HilDaemon, SighupWithoutACalibrationFileSaysSoAndKeepsStreaming) {
  const std::string dir = tmp_dir("nocal");
  const std::string link = dir + "/ig1", csv = dir + "/out.csv";
  test::SimProcess sim;
  ASSERT_TRUE(sim.start({"--link", link, "--seed", "22", "--rate", "100", "--duration", "0"})) << sim.first_line();
  test::Process daemon;
  ASSERT_TRUE(daemon.start({IMURT_CLI, "stream", "--port", link, "--rate", "100", "--rt-priority", "0", "--csv", csv},
                           test::Stderr::kPipe));
  ASSERT_NE(daemon.wait_for_text("firmware", true, 60000), std::string::npos) << daemon.err();
  ASSERT_TRUE(daemon.signal(SIGHUP));
  ASSERT_NE(daemon.wait_for_text("nothing to reload", true, 60000), std::string::npos) << daemon.err();
  const std::size_t size = file_size(csv);
  EXPECT_TRUE(wait_for_size(csv, size + 8192, daemon, 60000)) << daemon.err();
  EXPECT_EQ(daemon.stop(SIGTERM, 60000), 0) << daemon.err();
  EXPECT_EQ(counter(daemon.err(), "calib reloads ok"), 0u) << daemon.err();
  EXPECT_EQ(counter(daemon.err(), "calib reloads rejected"), 0u) << daemon.err();
  EXPECT_EQ(sim.stop(SIGTERM), 0);
  std::filesystem::remove_all(dir);
}

TEST(HilDaemon, CalibWatchReloadsWhenTheFileIsReplaced) {
  const std::string dir = tmp_dir("watch");
  const std::string link = dir + "/ig1", truth = dir + "/truth.csv", cal = dir + "/cal.yaml", csv = dir + "/out.csv";
  test::SimProcess sim;
  ASSERT_TRUE(sim.start(
      {"--link", link, "--profile", "static", "--seed", "23", "--rate", "100", "--duration", "0", "--truth", truth}))
      << sim.first_line();
  Calib c1, c2;
  c1.acc.b = {0.1, -0.2, 0.3};
  c2.acc.K = {0.9, 1.1, 1.05};
  c2.acc.b = {-0.4, 0.6, 0.8};
  c2.gyr.b = {-0.02, 0.01, 0.02};
  write_text(cal, calib_yaml(c1, "2026-12-13T19:20:00Z"));
  test::Process daemon;
  ASSERT_TRUE(daemon.start({IMURT_CLI, "stream", "--port", link, "--rate", "100", "--rt-priority", "0", "--calib", cal,
                            "--calib-watch", "--csv", csv},
                           test::Stderr::kPipe));
  ASSERT_NE(daemon.wait_for_text("firmware", true, 60000), std::string::npos) << daemon.err();
  ASSERT_TRUE(wait_for_size(csv, 8192, daemon, 60000)) << daemon.err();

  // Replaced by a good file: reloaded without a signal.
  replace_file(cal, calib_yaml(c2, "2027-01-02T00:00:00Z"));
  const std::size_t ok = daemon.wait_for_text("calibration reloaded from " + cal, true, 60000);
  ASSERT_NE(ok, std::string::npos) << daemon.err();
  EXPECT_NE(daemon.err().find("(file changed)", ok), std::string::npos) << daemon.err();
  ASSERT_TRUE(wait_for_size(csv, file_size(csv) + 8192, daemon, 60000)) << daemon.err();

  // Replaced by a singular one: rejected, c2 stays.
  Calib singular = c2;
  singular.acc.T = {{{1, 1, 0}, {1, 1, 0}, {0, 0, 1}}};
  replace_file(cal, calib_yaml(singular, "2027-01-03T00:00:00Z"));
  const std::size_t rej = daemon.wait_for_text("rejected", true, 60000);
  ASSERT_NE(rej, std::string::npos) << daemon.err();
  EXPECT_NE(daemon.err().find("accelerometer.T", rej), std::string::npos) << daemon.err();
  EXPECT_NE(daemon.err().find("singular", rej), std::string::npos) << daemon.err();
  const std::size_t after_reject = file_size(csv);
  ASSERT_TRUE(wait_for_size(csv, after_reject + 8192, daemon, 60000)) << daemon.err();

  EXPECT_EQ(daemon.stop(SIGTERM, 60000), 0) << daemon.err();
  EXPECT_EQ(counter(daemon.err(), "calib reloads ok"), 1u) << daemon.err();
  EXPECT_EQ(counter(daemon.err(), "calib reloads rejected"), 1u) << daemon.err();
  EXPECT_EQ(sim.stop(SIGTERM), 0);

  const auto rows = read_csv(csv);
  const std::vector<int> cls = classify(rows, read_truth(truth), c1, c2);
  std::size_t unknown = 0, c2_after_reject = 0, not_c2_after_reject = 0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (cls[i] == 0) ++unknown;
    if (rows[i].begin >= after_reject) ++(cls[i] == 2 ? c2_after_reject : not_c2_after_reject);
  }
  EXPECT_EQ(unknown, 0u);
  EXPECT_GT(c2_after_reject, 50u);
  EXPECT_EQ(not_c2_after_reject, 0u);
  std::filesystem::remove_all(dir);
}
