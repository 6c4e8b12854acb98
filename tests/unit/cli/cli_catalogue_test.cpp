// The bad-input catalogue (docs/reliability.md, "Bad-input catalogue"): the real executables on bad files, bad flag
// values and bad output targets. Every case asserts the exit status, that the message names what it must (the file,
// the line, the key or the flag, and what was expected), and that nothing was destroyed (an existing output is left
// byte for byte as it was, the input too, and no temporary is left beside them).
//
// The flag table is read from the executables' --help: every option whose type is a number (FLOAT, INT, UINT) or
// whose check is a range ("in [lo, hi]", "one of ...") gets the invalid classes of rule 2 (NaN, inf, a negative, zero,
// below and above the range, a fraction for an integer, 1e309, not a number), so a numeric flag added without a
// range check fails here.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

struct RunResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

// Arguments are test-made paths and values (no single quotes), each quoted for the shell. as_nobody: run the command
// as user nobody (when this test runs as root, which reads any file), so that a mode-000 file is unreadable.
RunResult run_exe(const std::string& exe, const std::vector<std::string>& args, bool as_nobody = false) {
  std::string cmd;
  if (as_nobody && ::geteuid() == 0) cmd = "setpriv --reuid=nobody --regid=nogroup --clear-groups ";
  cmd += exe;
  for (const auto& a : args) cmd += " '" + a + "'";
  cmd += " 2>&1 </dev/null";
  RunResult r;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (p == nullptr) return r;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
  const int status = ::pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  return r;
}

RunResult imurt(const std::vector<std::string>& args, bool as_nobody = false) {
  return run_exe(IMURT_CLI, args, as_nobody);
}

std::string content(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

void write(const std::string& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary | std::ios::trunc) << bytes;
}

std::string first_line(const std::string& s) {
  return s.substr(0, s.find('\n'));
}

// Deterministic bytes that are no format at all.
std::string garbage(std::size_t n) {
  std::mt19937 gen(20261225);
  std::string s(n, '\0');
  for (char& c : s) c = static_cast<char>(gen() & 0xFF);
  return s;
}

// The scratch folder, shared by the suite: the valid inputs every case starts from are made once (the simulator's
// capture, raw dump and candump log, the EuRoC CSV replay writes of it, imu_tk text, a calibration).
class Catalogue : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::path(::testing::TempDir()) / ("imurt_catalogue_" + std::to_string(::getpid()));
    fs::create_directories(dir_ / "a_directory");
    // World-writable, so that the runs as nobody (the unreadable cases) can reach their files.
    fs::permissions(dir_, fs::perms::all);
    ASSERT_EQ(imurt({"sim", "--out", p("good.cap"), "--duration", "2"}).exit_code, 0);
    ASSERT_EQ(imurt({"sim", "--out", p("good.bin"), "--raw", "--duration", "2"}).exit_code, 0);
    ASSERT_EQ(imurt({"sim", "--candump", p("good.log"), "--duration", "2"}).exit_code, 0);
    ASSERT_EQ(imurt({"replay", p("good.cap"), "--csv", p("good.csv")}).exit_code, 0);
    // imu_tk text from the same samples: `t x y z`, t in s.
    std::ifstream csv(p("good.csv"));
    std::ofstream acc(p("good_acc.txt")), gyr(p("good_gyr.txt"));
    std::string line;
    std::getline(csv, line);  // header
    while (std::getline(csv, line)) {
      std::vector<std::string> f;
      std::size_t a = 0;
      for (std::size_t b = line.find(',');; b = line.find(',', a)) {
        f.push_back(line.substr(a, b == std::string::npos ? std::string::npos : b - a));
        if (b == std::string::npos) break;
        a = b + 1;
      }
      char t[32];
      std::snprintf(t, sizeof t, "%.9f", std::stod(f[0]) * 1e-9);
      acc << t << ' ' << f[4] << ' ' << f[5] << ' ' << f[6] << '\n';
      gyr << t << ' ' << f[1] << ' ' << f[2] << ' ' << f[3] << '\n';
    }
    write(p("good_cal.yaml"),
          "imurt_calibration: 1\nconvention: a = T K (raw - b)\ndate: 2026-12-13T19:20:00Z\nmethod: multi-pose\n"
          "accelerometer:\n  raw_unit: m/s^2\n  output_unit: m/s^2\n  T: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n"
          "  K: [1, 1, 1]\n  b: [0, 0, 0]\n");
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  static std::string p(const std::string& name) { return (dir_ / name).string(); }

  // No temporary of an output file (".NAME.imurt-PID-N") is left in the folder.
  static void expect_no_temporaries() {
    for (const auto& e : fs::directory_iterator(dir_))
      EXPECT_EQ(e.path().filename().string().find(".imurt-"), std::string::npos) << e.path();
  }

  static fs::path dir_;
};

fs::path Catalogue::dir_;

// ---------------------------------------------------------------------------------------------------------------
// Readers

// One bad input of a reader: its bytes (or a directory, no file, an unreadable file), the exit status and what the
// message must contain besides the file's path.
struct FileCase {
  std::string kind;  // truncated, empty, garbage, nan, huge, wrong type, wrong unit, missing field, ...
  std::function<void(const std::string& path)> make;
  int exit_code;
  std::vector<std::string> says;
  bool as_nobody = false;
  std::vector<std::string> args = {};  // non-empty: replaces the reader's arguments (IN and OUT substituted)
};

// A reader: the command that reads IN and would write OUT (an existing OUT must survive every failed case).
struct Reader {
  std::string name;
  std::function<std::vector<std::string>(const std::string& in, const std::string& out)> args;
  std::vector<FileCase> cases;
  bool has_output = true;
};

std::function<void(const std::string&)> bytes(std::string b) {
  return [b = std::move(b)](const std::string& path) { write(path, b); };
}

// The good file `from` with `edit` applied to its bytes.
std::function<void(const std::string&)> edited(std::string from, std::function<std::string(const std::string&)> edit) {
  return
      [from = std::move(from), edit = std::move(edit)](const std::string& path) { write(path, edit(content(from))); };
}

// The first occurrence of `what` in s replaced by `with` (the test fails if there is none).
std::string replace(std::string s, const std::string& what, const std::string& with) {
  const std::size_t at = s.find(what);
  EXPECT_NE(at, std::string::npos) << "no '" << what << "' to replace";
  if (at != std::string::npos) s.replace(at, what.size(), with);
  return s;
}

// Line n (1-based) of a text replaced by `with`.
std::string replace_line(const std::string& s, int n, const std::string& with) {
  std::size_t a = 0;
  for (int i = 1; i < n; ++i) a = s.find('\n', a) + 1;
  const std::size_t b = s.find('\n', a);
  return s.substr(0, a) + with + s.substr(b);
}

// A raw LPBUS dump with the float32 payload word `word` (after the 4-byte timestamp) of the data frame `index` set to
// `bits`, its checksum fixed: a frame that passes the parser carrying a non-finite value.
std::string patch_data_frame(std::string b, int index, int word, std::uint32_t bits) {
  int seen = 0;
  for (std::size_t o = 0; o + 11 <= b.size();) {
    if (static_cast<unsigned char>(b[o]) != 0x3A) {
      ++o;
      continue;
    }
    auto u8 = [&](std::size_t i) { return static_cast<unsigned>(static_cast<unsigned char>(b[i])); };
    const unsigned cmd = u8(o + 3) | (u8(o + 4) << 8);
    const std::size_t len = u8(o + 5) | (u8(o + 6) << 8);
    if (cmd == 9 && seen++ == index) {
      const std::size_t at = o + 7 + 4 + 4 * static_cast<std::size_t>(word);
      for (int k = 0; k < 4; ++k) b[at + static_cast<std::size_t>(k)] = static_cast<char>((bits >> (8 * k)) & 0xFF);
      unsigned sum = 0;
      for (std::size_t i = o + 1; i < o + 7 + len; ++i) sum += u8(i);
      b[o + 7 + len] = static_cast<char>(sum & 0xFF);
      b[o + 8 + len] = static_cast<char>((sum >> 8) & 0xFF);
    }
    o += 7 + len + 4;
  }
  return b;
}

// The cases every reader shares: a directory, no file, a file it may not read.
void add_common_cases(std::vector<FileCase>& cases) {
  cases.push_back({"directory", [](const std::string& path) { fs::create_directory(path); }, 1, {"Is a directory"}});
  cases.push_back({"missing", [](const std::string&) {}, 1, {"No such file or directory"}});
  cases.push_back({"unreadable",
                   [](const std::string& path) {
                     write(path, "x\n");
                     ::chmod(path.c_str(), 0);
                   },
                   1,
                   {"Permission denied"},
                   true});
}

std::vector<Reader> readers(const std::function<std::string(const std::string&)>& p) {
  std::vector<Reader> r;
  const std::string cap = p("good.cap"), raw = p("good.bin"), log = p("good.log"), csv = p("good.csv");
  const std::string acc = p("good_acc.txt"), gyr = p("good_gyr.txt"), cal = p("good_cal.yaml");
  // The capture header's gyro-I scale (100.0f at byte 24) and stream rate (100 at byte 28).
  const std::string hdr_scale_rate = std::string("\x00\x00\xc8\x42\x64\x00\x00\x00", 8);

  r.push_back({"capture",
               [](const std::string& in, const std::string& out) {
                 return std::vector<std::string>{"replay", in, "--csv", out};
               },
               {
                   {"truncated",
                    edited(cap, [](const std::string& s) { return s.substr(0, 100); }),
                    1,
                    {"truncated capture header: file ends at byte 100, expected 104 header bytes"}},
                   {"empty", bytes(""), 1, {"empty file (0 bytes)"}},
                   {"garbage",
                    bytes(garbage(4096)),
                    1,
                    {"is a raw byte dump (no capture header): --mask and --precision are required"}},
                   {"nan",
                    edited(cap,
                           [hdr_scale_rate](const std::string& s) {
                             return replace(s, hdr_scale_rate, std::string("\x00\x00\xc0\x7f\x64\x00\x00\x00", 8));
                           }),
                    1,
                    {"capture header gyro-I 16-bit scale at byte 24 is nan, expected a 16-bit scale in (0, 100000]"}},
                   {"huge",
                    edited(cap,
                           [hdr_scale_rate](const std::string& s) {
                             return replace(s, hdr_scale_rate, std::string("\x00\x00\xc8\x42\xff\xff\xff\xff", 8));
                           }),
                    1,
                    {"capture header stream rate at byte 28 is 4294967295 Hz, expected 0 (not known) or a rate in [1, "
                     "100000] Hz"}},
                   {"wrong type",
                    [csv](const std::string& path) { fs::copy_file(csv, path); },
                    1,
                    {"is a raw byte dump (no capture header)"}},
                   {"missing field",
                    edited(cap, [](const std::string& s) { return s.substr(0, 8); }),
                    1,
                    {"truncated capture header"}},
               }});
  // A raw dump: the format comes from the flags (without them: the "missing field" case).
  r.push_back({"raw dump",
               [](const std::string& in, const std::string& out) {
                 return std::vector<std::string>{"replay", in, "--mask", "1080D", "--precision", "32", "--csv", out};
               },
               {
                   {"truncated",
                    edited(raw, [](const std::string& s) { return s.substr(0, 1000); }),
                    1,
                    {"cannot infer the sample rate: 14 samples, too few", "give --rate HZ"}},
                   {"empty", bytes(""), 1, {"empty file (0 bytes)"}},
                   {"garbage", bytes(garbage(4096)), 1, {"cannot infer the sample rate: 0 samples"}},
                   // A NaN that passes the checksum: the frame is dropped and counted, the rest replayed (exit 0).
                   {"nan",
                    edited(raw, [](const std::string& s) { return patch_data_frame(s, 5, 0, 0x7FC00000u); }),
                    0,
                    {"non-finite frames          1", "samples missing            1"},
                    false,
                    {"replay", "IN", "--mask", "1080D", "--precision", "32", "--csv", "OUT", "--stats"}},
                   {"huge",
                    edited(raw, [](const std::string& s) { return patch_data_frame(s, 5, 1, 0x7F800000u); }),
                    0,
                    {"non-finite frames          1", "samples missing            1"},
                    false,
                    {"replay", "IN", "--mask", "1080D", "--precision", "32", "--csv", "OUT", "--stats"}},
                   {"wrong type",
                    [log](const std::string& path) { fs::copy_file(log, path); },
                    1,
                    {"cannot infer the sample rate: 0 samples"}},
               }});
  r.back().cases.push_back({"missing field",
                            [raw](const std::string& path) { fs::copy_file(raw, path); },
                            1,
                            {"is a raw byte dump (no capture header): --mask and --precision are required"},
                            false,
                            {"replay", "IN", "--precision", "32", "--csv", "OUT"}});
  r.push_back(
      {"candump",
       [](const std::string& in, const std::string& out) {
         return std::vector<std::string>{"replay", in, "--format", "candump", "--csv", out};
       },
       {
           {"truncated",
            edited(log, [](const std::string& s) { return s.substr(0, 1000); }),
            1,
            {":23: expected a timestamp \"(SECONDS.FRACTION)\""}},
           {"empty", bytes(""), 1, {"empty file (0 bytes)"}},
           {"garbage", bytes(garbage(4096)), 1, {":1: expected a timestamp"}},
           {"nan",
            edited(log, [](const std::string& s) { return replace(s, "(1700000000.000000)", "(nan)"); }),
            1,
            {":1: expected a timestamp"}},
           {"huge",
            edited(log,
                   [](const std::string& s) { return replace(s, "181#F9FFEAFFF3030300", "181#F9FFEAFFF30303000000"); }),
            1,
            {":1: expected up to 8 data bytes as hex pairs"}},
           {"wrong type",
            [cap](const std::string& path) { fs::copy_file(cap, path); },
            1,
            {":1: expected a timestamp"}},
           {"missing field",
            edited(log, [](const std::string& s) { return replace(s, "can0 181#", "181#"); }),
            1,
            {":1: expected an interface name (1-15 printable characters) after the timestamp"}},
       }});
  r.push_back({"EuRoC CSV",
               [](const std::string& in, const std::string& out) {
                 return std::vector<std::string>{"allan", in, "--format", "euroc", "--result", out};
               },
               {
                   {"truncated",
                    edited(csv, [](const std::string& s) { return s.substr(0, 2000); }),
                    1,
                    {"missing value (expected 7 comma-separated columns)"}},
                   {"empty", bytes(""), 1, {"0 samples"}},
                   {"garbage", bytes(garbage(4096)), 1, {"line 1, column "}},
                   {"nan",
                    edited(csv, [](const std::string& s) { return replace_line(s, 3, "10000000,nan,0,0,0,0,9.8"); }),
                    1,
                    {"line 3, column 2: expected a finite number, got 'nan'"}},
                   {"huge",
                    edited(csv, [](const std::string& s) { return replace_line(s, 3, "10000000,1e999,0,0,0,0,9.8"); }),
                    1,
                    {"line 3, column 2: expected a finite number, got '1e999'"}},
                   {"wrong type",
                    edited(csv, [](const std::string& s) { return replace_line(s, 3, "10000000,x,0,0,0,0,9.8"); }),
                    1,
                    {"line 3, column 2: expected a finite number, got 'x'"}},
                   // Seconds where nanoseconds belong.
                   {"wrong unit",
                    edited(csv, [](const std::string& s) { return replace_line(s, 2, "0.0,0,0,0,0,0,9.8"); }),
                    1,
                    {"line 2, column 1: expected an integer timestamp in ns, got '0.0'"}},
                   {"missing field",
                    edited(csv, [](const std::string& s) { return replace(s, ",a_RS_S_z [m s^-2]", ""); }),
                    1,
                    {"line 1: header lacks column 'a_RS_S_z'"}},
               }});
  r.push_back({"imu_tk text",
               [gyr](const std::string& in, const std::string& out) {
                 return std::vector<std::string>{"allan", in, "--format", "imu_tk", "--gyr", gyr, "--result", out};
               },
               {
                   {"truncated",
                    edited(acc, [](const std::string& s) { return s.substr(0, 777); }),
                    1,
                    {"line 16, column 4 (z): expected a number, got 'end of line'"}},
                   {"empty", bytes(""), 1, {"ends after line 0 while", "continues at line 1"}},
                   {"garbage", bytes(garbage(4096)), 1, {"line 1, column 1 (t): expected a number"}},
                   {"nan",
                    edited(acc, [](const std::string& s) { return replace_line(s, 3, "0.02 nan 0 9.8"); }),
                    1,
                    {"line 3, column 2: expected a finite number"}},
                   {"huge",
                    edited(acc, [](const std::string& s) { return replace_line(s, 3, "0.02 1e999 0 9.8"); }),
                    1,
                    {"line 3, column 2 (x): expected a number, got '1e999'"}},
                   {"wrong type",
                    edited(acc, [](const std::string& s) { return replace_line(s, 3, "0.02 x 0 9.8"); }),
                    1,
                    {"line 3, column 2 (x): expected a number, got 'x'"}},
                   // Milliseconds where seconds belong: the gyroscope file's rows no longer match.
                   {"wrong unit",
                    edited(acc, [](const std::string& s) { return replace_line(s, 3, "20 0 0 9.8"); }),
                    1,
                    {"timestamps differ"}},
                   {"missing field",
                    edited(acc, [](const std::string& s) { return replace_line(s, 3, "0.02 0 9.8"); }),
                    1,
                    {"line 3, column 4 (z): expected a number, got 'end of line'"}},
               }});
  r.push_back({"calibration YAML",
               [cap](const std::string& in, const std::string& out) {
                 return std::vector<std::string>{"replay", cap, "--calib", in, "--csv", out};
               },
               {
                   {"truncated",
                    edited(cal, [](const std::string& s) { return s.substr(0, 120); }),
                    1,
                    {":6:3: accelerometer: expected a map with raw_unit, output_unit, T, K, b"}},
                   {"empty", bytes(""), 1, {"expected a YAML map at the top level (an imurt calibration file)"}},
                   {"garbage", bytes(garbage(4096)), 1, {"not valid YAML"}},
                   {"nan",
                    edited(cal, [](const std::string& s) { return replace(s, "K: [1, 1, 1]", "K: [1, .nan, 1]"); }),
                    1,
                    {":9:10: accelerometer.K[1]: expected a finite number, got '.nan'"}},
                   {"huge",
                    edited(cal, [](const std::string& s) { return replace(s, "K: [1, 1, 1]", "K: [1, 1e300, 1]"); }),
                    1,
                    {"accelerometer.K: scale K[1] = 1e+300", "expected 0.8..1.25"}},
                   {"wrong type",
                    edited(cal, [](const std::string& s) { return replace(s, "K: [1, 1, 1]", "K: [1, one, 1]"); }),
                    1,
                    {":9:10: accelerometer.K[1]: expected a number, got 'one'"}},
                   {"wrong unit",
                    edited(cal, [](const std::string& s) { return replace(s, "raw_unit: m/s^2", "raw_unit: rad/s"); }),
                    1,
                    {":6:3: accelerometer.raw_unit: 'rad/s' is not a"}},
                   {"missing field",
                    edited(cal, [](const std::string& s) { return replace(s, "  b: [0, 0, 0]\n", ""); }),
                    1,
                    {":6:3: accelerometer.b: missing, expected a sequence of 3 numbers"}},
               }});
  r.push_back(
      {"simulator config",
       [](const std::string& in, const std::string& out) {
         return std::vector<std::string>{"sim", "--config", in, "--out", out, "--duration", "0.1"};
       },
       {
           {"truncated", bytes("rate_hz: 200\nprofile: {type: sta"), 1, {"not valid YAML"}},
           {"empty", bytes(""), 1, {"empty file (expected a YAML map of settings"}},
           {"garbage", bytes(garbage(4096)), 1, {"not valid YAML"}},
           {"nan", bytes("rate_hz: .nan\n"), 1, {":1:10: rate_hz: '.nan': expected a rate in Hz in [0.1, 10000]"}},
           {"huge", bytes("rate_hz: 1e300\n"), 1, {":1:10: rate_hz: '1e300': expected a rate in Hz in [0.1, 10000]"}},
           {"wrong type", bytes("rate_hz: [100]\n"), 1, {":1:10: rate_hz: expected a rate in Hz in [0.1, 10000]"}},
           {"wrong unit", bytes("rate_hz: 100 Hz\n"), 1, {":1:10: rate_hz: '100 Hz': expected a rate in Hz"}},
           {"missing field",
            bytes("acc: {bias_instability: [{B: 1e-4}]}\n"),
            1,
            {"acc.bias_instability[0].tau: missing, expected a correlation time in s"}},
       }});
  r.push_back(
      {"daemon config",
       [](const std::string& in, const std::string&) {
         return std::vector<std::string>{"--check-config", in};
       },
       {
           {"truncated", bytes("imus:\n  - port: /dev/imu0\n    rate: ["), 1, {"not valid YAML"}},
           {"empty", bytes(""), 1, {"expected a map with imus, publication, socket"}},
           {"garbage", bytes(garbage(4096)), 1, {"not valid YAML"}},
           {"nan",
            bytes("imus:\n  - port: /dev/imu0\n    rate: .nan\n"),
            1,
            {":3:11: imus[0].rate: '.nan': expected a stream rate in Hz in [1, 1000]"}},
           {"huge",
            bytes("imus:\n  - port: /dev/imu0\n    rate: 1e300\n"),
            1,
            {":3:11: imus[0].rate: '1e300': expected a stream rate in Hz in [1, 1000]"}},
           {"wrong type",
            bytes("imus:\n  - port: /dev/imu0\n    rate: fast\n"),
            1,
            {":3:11: imus[0].rate: 'fast': expected a stream rate in Hz in [1, 1000]"}},
           {"wrong unit",
            bytes("imus:\n  - port: /dev/imu0\n    read_period_ms: 0.5s\n"),
            1,
            {":3:21: imus[0].read_period_ms: '0.5s': expected a read period in ms"}},
           {"missing field", bytes("imus:\n  - rate: 100\n"), 1, {":2:5: imus[0].port: expected the serial port"}},
       },
       false});
  for (Reader& rd : r) add_common_cases(rd.cases);
  return r;
}

TEST_F(Catalogue, ReadersRefuseBadFilesNamingThemAndDestroyNothing) {
  std::map<std::string, int> counts;
  int n = 0;
  for (const Reader& rd : readers(&Catalogue::p)) {
    for (const FileCase& c : rd.cases) {
      const std::string in = p("in_" + std::to_string(n) + (rd.name == "candump" ? ".log" : ".dat"));
      const std::string out = p("out_" + std::to_string(n++) + ".csv");
      c.make(in);
      write(out, "old\n");
      const std::string before = fs::is_regular_file(in) && c.kind != "unreadable" ? content(in) : "";
      const bool daemon = rd.name == "daemon config";
      std::vector<std::string> args = rd.args(in, out);
      if (!c.args.empty()) {
        args = c.args;
        for (std::string& a : args) a = a == "IN" ? in : a == "OUT" ? out : a;
      }
      const RunResult r = daemon ? run_exe(IMURTD, args, c.as_nobody) : imurt(args, c.as_nobody);
      SCOPED_TRACE(rd.name + " / " + c.kind + ": " + r.output);
      EXPECT_EQ(r.exit_code, c.exit_code);
      if (c.exit_code != 0) {
        // One line `imurt <command>: error: ...` naming the file, then what is wrong.
        const std::string prefix = daemon ? "imurtd: error: " : "imurt " + args[0] + ": error: ";
        EXPECT_NE(r.output.find(prefix + in), std::string::npos);
        EXPECT_TRUE(content(out) == "old\n") << "a failed run replaced its output";
      }
      for (const std::string& s : c.says) EXPECT_NE(r.output.find(s), std::string::npos) << "no '" << s << "'";
      // A binary file's bytes never reach the terminal raw (control characters, escapes). The text readers of
      // calib/readers still quote the token as read: not asserted for them (docs/reliability.md).
      if (rd.name != "EuRoC CSV" && rd.name != "imu_tk text") {
        const bool printable = std::all_of(r.output.begin(), r.output.end(), [](char ch) {
          const auto u = static_cast<unsigned char>(ch);
          return ch == '\n' || (u >= 0x20 && u < 0x7F);
        });
        EXPECT_TRUE(printable) << "a byte that is no printable ASCII in the message";
      }
      if (!before.empty()) {
        EXPECT_TRUE(content(in) == before) << "the input changed";
      }
      ++counts[rd.name];
    }
  }
  expect_no_temporaries();
  for (const auto& [name, count] : counts) std::printf("[ catalogue ] reader %s: %d cases\n", name.c_str(), count);
}

// Rule 2 through a reader: a value that is not a measurement is never printed as one. The NaN frame of the raw dump
// is dropped, its neighbours replayed, and the CSV holds no "nan".
TEST_F(Catalogue, ANonFiniteFrameIsDroppedNotReplayed) {
  const std::string in = p("nan_frame.bin"), out = p("nan_frame.csv");
  write(in, patch_data_frame(content(p("good.bin")), 5, 0, 0x7FC00000u));
  const RunResult r = imurt({"replay", in, "--mask", "1080D", "--precision", "32", "--csv", out});
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string csv = content(out);
  EXPECT_EQ(csv.find("nan"), std::string::npos);
  const std::string good = content(p("good.csv"));
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), std::count(good.begin(), good.end(), '\n') - 1);
}

// ---------------------------------------------------------------------------------------------------------------
// Flags

struct FlagSpec {
  std::string name;   // --rate
  std::string type;   // FLOAT, INT, UINT, TEXT
  std::string check;  // "in [1, 1000]", "one of 16 or 32", "auto or in [0, 1000000]", "hex in [0x1, 0x1FFFF]"
};

// The check at the start of text (CLI11 may run the description on after a single space): "in [lo, hi]" (also
// after "auto or " or "hex "), or "one of a, b or c"; else up to the first space.
std::string check_of(const std::string& text) {
  const std::size_t in = text.find("in [");
  if (in != std::string::npos && in <= 8 && text.find(']', in) != std::string::npos)
    return text.substr(0, text.find(']', in) + 1);
  if (text.rfind("one of ", 0) == 0) {
    std::size_t i = 7;
    std::size_t end = i;
    while (i < text.size()) {
      const std::size_t d = text.find_first_not_of("-0123456789", i);
      if (d == i) break;
      end = d == std::string::npos ? text.size() : d;
      if (text.compare(end, 2, ", ") == 0) {
        i = end + 2;
      } else if (text.compare(end, 4, " or ") == 0) {
        i = end + 4;
      } else {
        break;
      }
    }
    return text.substr(0, end);
  }
  return text.substr(0, text.find_first_of(" ="));
}

// The options of one --help text (CLI11's layout: "  -o,--out NAMES TYPE:CHECK=DEFAULT  description").
std::vector<FlagSpec> flags_of(const std::string& help) {
  std::vector<FlagSpec> v;
  std::size_t a = 0;
  while (a < help.size()) {
    std::size_t b = help.find('\n', a);
    if (b == std::string::npos) b = help.size();
    const std::string line = help.substr(a, b - a);
    a = b + 1;
    if (line.rfind("  -", 0) != 0) continue;
    const std::size_t sp = line.find(' ', 2);
    if (sp == std::string::npos) continue;
    std::string names = line.substr(2, sp - 2);
    const std::size_t comma = names.rfind(',');
    if (comma != std::string::npos) names = names.substr(comma + 1);
    const std::size_t end = line.find("  ", sp + 1);
    const std::string spec = line.substr(sp + 1, end == std::string::npos ? std::string::npos : end - sp - 1);
    const std::size_t t = spec.find_first_of(":= ");
    FlagSpec f{names, spec.substr(0, t), ""};
    if (f.type.empty() || f.type.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZ") != std::string::npos) continue;
    if (t != std::string::npos && spec[t] == ':') f.check = check_of(line.substr(sp + 1 + t + 1));
    v.push_back(f);
  }
  return v;
}

bool is_range(const std::string& check) {
  return check.find("in [") != std::string::npos || check.rfind("one of ", 0) == 0;
}

// "[lo, hi]" of a check.
bool bounds(const std::string& check, double& lo, double& hi) {
  const std::size_t a = check.find('['), c = check.find(", ", a), b = check.find(']', a);
  if (a == std::string::npos || c == std::string::npos || b == std::string::npos) return false;
  lo = std::strtod(check.substr(a + 1, c - a - 1).c_str(), nullptr);
  hi = std::strtod(check.substr(c + 2, b - c - 2).c_str(), nullptr);
  return true;
}

std::string text_of(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

// The invalid values of rule 2 for a flag with this check: NaN, inf, not a number, 1e309, below and above the
// range (a negative, zero where zero is out), a fraction where an integer is expected, a value outside a set.
std::vector<std::string> invalid_values(const FlagSpec& f, bool integer) {
  std::vector<std::string> v = {"nan", "inf", "-inf", "abc", "1e309"};
  if (f.check.rfind("hex in", 0) == 0) {                                  // a transmit mask
    v = {"nan", "inf", "-1", "0", "0x20000", "1FFFFFFFF", "xyz", "0xG"};  // abc and 1e309 are masks
    return v;
  }
  if (f.check.rfind("one of ", 0) == 0) {
    std::vector<double> set;
    for (std::size_t i = 7; i < f.check.size();) {
      char* e = nullptr;
      const double x = std::strtod(f.check.c_str() + i, &e);
      if (e == f.check.c_str() + i) {
        ++i;
        continue;
      }
      set.push_back(x);
      i = static_cast<std::size_t>(e - f.check.c_str());
    }
    EXPECT_FALSE(set.empty()) << f.name << " " << f.check;
    v.emplace_back("-1");
    if (std::find(set.begin(), set.end(), 0.0) == set.end()) v.emplace_back("0");
    if (!set.empty()) v.push_back(text_of(*std::max_element(set.begin(), set.end()) + 1));
    v.emplace_back("1.5");
    return v;
  }
  double lo = 0, hi = 0;
  EXPECT_TRUE(bounds(f.check, lo, hi)) << f.name << " " << f.check;
  if (lo > 0) v.emplace_back("0");
  v.push_back(lo >= 0 ? "-1" : text_of(lo - 1));
  if (lo > 0 && lo != 1 && !integer) v.push_back(text_of(lo / 2));
  v.push_back(text_of(hi * 10 + 1));
  v.emplace_back("-1e309");
  if (integer) v.push_back(text_of(std::max(lo, 0.0) + 1.5));
  return v;
}

// The commands and what each needs to reach its flags' checks (an existing output that must survive).
struct Command {
  std::vector<std::string> words;  // {"calib", "multi-pose"}
  std::vector<std::string> context;
  bool daemon = false;
};

TEST_F(Catalogue, EveryNumericFlagRefusesTheInvalidClassesNamingTheFlagAndTheRange) {
  const std::string out = p("flag_out.csv"), cap = p("good.cap"), csv = p("good.csv");
  const std::vector<Command> commands = {
      {{"sim"}, {"--out", out}},
      {{"stream"}, {"--port", "/dev/null", "--csv", out}},
      {{"record"}, {"--port", "/dev/null", "-o", out}},
      {{"replay"}, {cap, "--csv", out}},
      {{"ports"}, {}},
      {{"allan"}, {csv, "--result", out}},
      {{"echo"}, {"--socket", p("no.sock")}},
      {{"monitor"}, {"--socket", p("no.sock")}},
      {{"calib", "six-face"}, {"--acc", csv, "-o", out}},
      {{"calib", "multi-pose"}, {"--acc", csv, "-o", out}},
      {{"calib", "capture"}, {"--port", "/dev/null", "--method", "six-face", "-o", p("flag_prefix")}},
      {{}, {"--port", "/dev/null"}, true},
  };
  // The table covers every command of `imurt --help` and `imurt calib --help`.
  std::set<std::string> listed;
  for (const Command& c : commands)
    if (!c.daemon) listed.insert(c.words.size() == 1 ? c.words[0] : c.words[0] + " " + c.words[1]);
  for (const auto& [help, prefix] : {std::pair{imurt({"--help"}).output, std::string()},
                                     std::pair{imurt({"calib", "--help"}).output, std::string("calib ")}}) {
    const std::size_t sub = help.find("Subcommands:");
    ASSERT_NE(sub, std::string::npos) << help;
    std::size_t a = help.find('\n', sub) + 1;
    while (a < help.size() && help.compare(a, 2, "  ") == 0) {
      const std::size_t e = help.find_first_of(" \n", a + 2);
      const std::string word = help.substr(a + 2, e - a - 2);
      if (prefix.empty() && word == "calib") {
        a = help.find('\n', a) + 1;
        continue;
      }
      EXPECT_TRUE(listed.count(prefix + word) == 1) << "command " << prefix << word << " is not in the table";
      a = help.find('\n', a) + 1;
    }
  }
  // Integer-valued options whose type CLI11 shows as TEXT (they take 0x-hex).
  const std::set<std::string> text_integers = {"--can-node-id", "--can-start-id", "--can-precision"};
  int total = 0;
  for (const Command& c : commands) {
    std::vector<std::string> help_args = c.words;
    help_args.emplace_back("--help");
    const RunResult help = c.daemon ? run_exe(IMURTD, help_args) : imurt(help_args);
    ASSERT_EQ(help.exit_code, 0) << help.output;
    std::string name = c.daemon ? "imurtd" : "imurt";
    for (const auto& w : c.words) name += " " + w;
    int flags = 0, cases = 0;
    for (const FlagSpec& f : flags_of(help.output)) {
      const bool numeric_type = f.type == "FLOAT" || f.type == "INT" || f.type == "UINT";
      if (!numeric_type && !is_range(f.check)) continue;  // text, paths, words
      EXPECT_TRUE(is_range(f.check)) << name << " " << f.name << ": a numeric flag without a range check";
      if (!is_range(f.check)) continue;
      ++flags;
      const bool integer = f.type == "INT" || f.type == "UINT" || text_integers.count(f.name) == 1;
      for (const std::string& v : invalid_values(f, integer)) {
        write(out, "old\n");
        std::vector<std::string> args = c.words;
        args.insert(args.end(), c.context.begin(), c.context.end());
        args.push_back(f.name + "=" + v);
        const RunResult r = c.daemon ? run_exe(IMURTD, args) : imurt(args);
        std::string trace = name;
        trace.append(" ").append(f.name).append("=").append(v).append(": ").append(r.output);
        SCOPED_TRACE(trace);
        EXPECT_EQ(r.exit_code, 2);
        // "imurt sim: error: --rate 'nan': expected a rate in Hz in [0.1, 10000] (imurt sim --help)"
        const std::string line = first_line(r.output);
        std::string want = name;
        want.append(": error: ").append(f.name).append(" '").append(v).append("': expected ");
        EXPECT_EQ(line.rfind(want, 0), 0u);
        const std::string range = f.check.substr(f.check.find(f.check.find('[') != std::string::npos ? "[" : "one of"));
        EXPECT_NE(line.find(range), std::string::npos) << "no '" << range << "'";
        EXPECT_NE(line.find("(" + name + " --help)"), std::string::npos);
        EXPECT_TRUE(content(out) == "old\n") << "the output was replaced";
        ++cases;
      }
    }
    total += cases;
    std::printf("[ catalogue ] %s: %d numeric flags, %d cases\n", name.c_str(), flags, cases);
  }
  EXPECT_GT(total, 400);
  expect_no_temporaries();
}

// ---------------------------------------------------------------------------------------------------------------
// Outputs (rules 3-4): a full device, a directory, a FIFO without a reader is not waited for forever... each command
// that writes a result reports the target and the reason, exits 1, and leaves what was there.

TEST_F(Catalogue, OutputsThatCannotBeWrittenAreNamedAndNothingIsDestroyed) {
  const std::string cap = p("good.cap"), csv = p("good.csv"), dir = p("a_directory");
  struct Case {
    std::vector<std::string> args;
    std::string target, says;
  };
  const std::string missing_dir = p("no_such_dir/out.csv");
  const std::vector<Case> cases = {
      {{"replay", cap, "--csv", "/dev/full"}, "/dev/full", "write failed: No space left on device"},
      {{"replay", cap, "--csv", dir}, dir, "Is a directory"},
      {{"replay", cap, "--csv", missing_dir}, missing_dir, "No such file or directory"},
      {{"allan", csv, "--format", "euroc", "--result", "/dev/full"}, "/dev/full", "No space left on device"},
      {{"allan", csv, "--format", "euroc", "--result", dir}, dir, "Is a directory"},
      {{"allan", csv, "--format", "euroc", "-o", p("good.cap")}, p("good.cap"), "Not a directory"},
      {{"sim", "--out", "/dev/full", "--duration", "0.1"}, "/dev/full", "No space left on device"},
      {{"sim", "--out", dir, "--duration", "0.1"}, dir, "Is a directory"},
      {{"sim", "--candump", "/dev/full", "--duration", "0.1"}, "/dev/full", "No space left on device"},
      {{"record", "--port", "/dev/null", "-o", dir}, dir, "Is a directory"},
  };
  const std::string cap_before = content(cap);
  for (const Case& c : cases) {
    const RunResult r = imurt(c.args);
    SCOPED_TRACE(c.args[0] + " -> " + c.target + ": " + r.output);
    EXPECT_EQ(r.exit_code, 1);
    const std::string want = "imurt " + c.args[0] + ": error: ";
    EXPECT_NE(r.output.find(want), std::string::npos);
    EXPECT_NE(r.output.find(c.target), std::string::npos);
    EXPECT_NE(r.output.find(c.says), std::string::npos) << "no '" << c.says << "'";
    EXPECT_TRUE(fs::is_directory(dir));
    EXPECT_TRUE(fs::is_empty(dir));
  }
  EXPECT_EQ(content(cap), cap_before);
  expect_no_temporaries();
}

}  // namespace
