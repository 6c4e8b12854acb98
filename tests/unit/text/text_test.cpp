// driver/text: shortest round-trip number text and its YAML flavour, printf into std::string, and the YAML reader:
// typed values, "file:line:column: key: what" messages, map keys, and the emitter helpers.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>

#include "imurt/text/format.hpp"
#include "imurt/text/yaml.hpp"

using namespace imurt;
using namespace imurt::text;

namespace {

YamlReader parse(const std::string& yaml) {
  auto y = YamlReader::load_string(yaml, "t.yaml");
  EXPECT_TRUE(y.has_value()) << y.error().message;
  return std::move(y).value();
}

template <class T>
std::string message(const Expected<T>& e) {
  return e ? std::string("(no error)") : e.error().message;
}

}  // namespace

TEST(TextFormat, ShortestReadsBackTheSameDouble) {
  EXPECT_EQ(shortest(0.0021), "0.0021");
  EXPECT_EQ(shortest(1e-5), "1e-05");
  EXPECT_EQ(shortest(1.5707963267948966), "1.5707963267948966");
  EXPECT_EQ(shortest(100.0), "100");
  EXPECT_EQ(shortest(-0.0), "-0");
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> exponent(-300, 300);
  for (int i = 0; i < 2000; ++i) {
    const double v = (i % 2 ? -1 : 1) * std::pow(10.0, exponent(rng));
    EXPECT_EQ(std::stod(shortest(v)), v) << shortest(v);
  }
}

TEST(TextFormat, YamlNumberHasAMantissaDotInExponentForms) {
  EXPECT_EQ(yaml_number(1e-5), "1.0e-05");
  EXPECT_EQ(yaml_number(-2e-7), "-2.0e-07");
  EXPECT_EQ(yaml_number(1e20), "1.0e+20");
  EXPECT_EQ(yaml_number(9.5e-6), "9.5e-06");  // a dot already
  EXPECT_EQ(yaml_number(0.0021), "0.0021");
  EXPECT_EQ(yaml_number(50), "50");
  EXPECT_EQ(yaml_number(std::numeric_limits<double>::infinity()), ".inf");
  EXPECT_EQ(yaml_number(-std::numeric_limits<double>::infinity()), "-.inf");
  EXPECT_EQ(yaml_number(std::numeric_limits<double>::quiet_NaN()), ".nan");
}

TEST(TextFormat, FormatIsPrintfOfAnyLength) {
  EXPECT_EQ(format("%s = %.3g (%d)", "x", 0.0012345, 7), "x = 0.00123 (7)");
  const std::string long_text(1000, 'a');
  EXPECT_EQ(format("[%s]", long_text.c_str()), "[" + long_text + "]");
  EXPECT_EQ(format("%s", ""), "");
}

// The ranges of flags and keys as messages and --help show them: short, exact (never a 309-digit bound).
TEST(TextFormat, RangesAreShortAndExact) {
  using imurt::text::range_text;
  EXPECT_EQ(range_text(1, 1000), "[1, 1000]");
  EXPECT_EQ(range_text(0, 1e8), "[0, 1e8]");
  EXPECT_EQ(range_text(0.001, 35), "[0.001, 35]");
  EXPECT_EQ(range_text(1e-9, 1), "[1e-9, 1]");
  EXPECT_EQ(range_text(-1e5, 1e5), "[-100000, 100000]");
  EXPECT_EQ(range_text(0, 4294967295.0), "[0, 4294967295]");
  const imurt::text::NumberRange r{0.1, 10000, "a rate in Hz"};
  EXPECT_EQ(imurt::text::out_of_range("nan", r), "'nan': expected a rate in Hz in [0.1, 10000]");
  EXPECT_FALSE(r.contains(std::nan("")));
  EXPECT_FALSE(r.contains(std::numeric_limits<double>::infinity()));
  EXPECT_TRUE(r.contains(0.1) && r.contains(10000));
}

// number_in / integer_in: NaN, inf, words, outside the range and (integers) fractions refused, the key named.
TEST(YamlReader, RangedNumbersNameTheKeyTheValueAndTheRange) {
  const auto y = imurt::text::YamlReader::load_string("a: .nan\nb: 1e300\nc: 2.5\nd: -3\ne: 7\nf: [1]\n", "t.yaml");
  ASSERT_TRUE(y);
  const imurt::text::NumberRange r{0, 10, "a count"};
  const YAML::Node& n = y->root();
  EXPECT_EQ(y->number_in(n["a"], "a", r).error().message, "t.yaml:1:4: a: '.nan': expected a count in [0, 10]");
  EXPECT_EQ(y->number_in(n["b"], "b", r).error().message, "t.yaml:2:4: b: '1e300': expected a count in [0, 10]");
  EXPECT_EQ(y->integer_in(n["c"], "c", r).error().message, "t.yaml:3:4: c: '2.5': expected a count in [0, 10]");
  EXPECT_EQ(y->integer_in(n["d"], "d", r).error().message, "t.yaml:4:4: d: '-3': expected a count in [0, 10]");
  EXPECT_EQ(*y->integer_in(n["e"], "e", r), 7);
  EXPECT_EQ(*y->number_in(n["c"], "c", r), 2.5);
  EXPECT_EQ(y->number_in(n["f"], "f", r).error().message, "t.yaml:6:4: f: expected a count in [0, 10]");
}

TEST(YamlReader, NumbersReadBackBitExactFromTheEmitter) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> exponent(-300, 300);
  for (int i = 0; i < 500; ++i) {
    const double v = (i % 2 ? -1 : 1) * std::pow(10.0, exponent(rng));
    YAML::Emitter e;
    e << YAML::BeginMap << YAML::Key << "v" << YAML::Value << YamlNumber{v} << YAML::EndMap;
    const YamlReader y = parse(e.c_str());
    const auto back = y.number(y.root()["v"], "v");
    ASSERT_TRUE(back) << back.error().message;
    EXPECT_EQ(*back, v) << e.c_str();
  }
}

TEST(YamlReader, TypedValues) {
  const YamlReader y = parse("a: +1.5\nb: .5\nc: -2e3\nmask: 0x1F\nn: 42\nyes: yes\nno: False\ns: 'x y'\n");
  const YAML::Node& r = y.root();
  EXPECT_EQ(y.number(r["a"], "a").value_or(0), 1.5);
  EXPECT_EQ(y.number(r["b"], "b").value_or(0), 0.5);
  EXPECT_EQ(y.number(r["c"], "c").value_or(0), -2000.0);
  EXPECT_EQ(y.unsigned_integer(r["mask"], "mask", 0xFF).value_or(0), 31u);
  EXPECT_EQ(y.unsigned_integer(r["n"], "n", 42).value_or(0), 42u);
  EXPECT_TRUE(y.boolean(r["yes"], "yes").value_or(false));
  EXPECT_FALSE(y.boolean(r["no"], "no").value_or(true));
  EXPECT_EQ(y.string(r["s"], "s").value_or(""), "x y");
}

TEST(YamlReader, BadValuesNameLineColumnAndKey) {
  const YamlReader y = parse("acc:\n  x: abc\n  nan: .nan\n  inf: -.inf\n  k: [1, 2]\n  m: 3\n  n: -1\n  b: maybe\n");
  const YAML::Node acc = y.root()["acc"];
  EXPECT_EQ(message(y.number(acc["x"], "acc.x")), "t.yaml:2:6: acc.x: expected a number, got 'abc'");
  EXPECT_EQ(message(y.number(acc["nan"], "acc.nan")), "t.yaml:3:8: acc.nan: expected a finite number, got '.nan'");
  EXPECT_EQ(message(y.number(acc["inf"], "acc.inf")), "t.yaml:4:8: acc.inf: expected a finite number, got '-.inf'");
  EXPECT_EQ(message(y.number(acc["k"], "acc.k")), "t.yaml:5:6: acc.k: expected a number");
  EXPECT_EQ(message(y.unsigned_integer(acc["m"], "acc.m", 2)),
            "t.yaml:6:6: acc.m: expected an unsigned integer <= 2, got '3'");
  EXPECT_EQ(message(y.unsigned_integer(acc["n"], "acc.n", 9)),
            "t.yaml:7:6: acc.n: expected an unsigned integer <= 9, got '-1'");
  EXPECT_EQ(message(y.boolean(acc["b"], "acc.b")), "t.yaml:8:6: acc.b: expected true or false, got 'maybe'");
  double three[3];
  const Status s = y.numbers(acc["k"], "acc.k", three);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().message, "t.yaml:5:6: acc.k: expected a sequence of 3 numbers, got 2 elements");
}

TEST(YamlReader, MatrixIsWrittenByRowsAndStoredColumnMajor) {
  const YamlReader y = parse("T: [[1, 0, 0], [0, x, 0], [0, 0, 1]]\nU: [[1, 0, 0]]\n");
  double m[9];
  const Status bad = y.matrix(y.root()["T"], "T", 3, 3, m);
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().message, "t.yaml:1:20: T[1][1]: expected a number, got 'x'");
  const Status short_rows = y.matrix(y.root()["U"], "U", 3, 3, m);
  ASSERT_FALSE(short_rows);
  EXPECT_EQ(short_rows.error().message, "t.yaml:2:4: U: expected 3 rows of 3 numbers (row-major), got 1 rows");
  const YamlReader ok = parse("T: [[1, 2, 3], [4, 5, 6]]\n");
  double r[6];  // 2 x 3, column-major: 1 4 2 5 3 6
  ASSERT_TRUE(ok.matrix(ok.root()["T"], "T", 2, 3, r));
  EXPECT_EQ(r[0], 1.0);
  EXPECT_EQ(r[1], 4.0);
  EXPECT_EQ(r[2], 2.0);
  EXPECT_EQ(r[5], 6.0);
}

TEST(YamlReader, ReadMapChecksKeysThenRequiredThenReadsInFieldOrder) {
  double a = 0, b = 0;
  std::string s;
  auto fields = [&](const YamlReader& y) {
    return std::vector<YamlField>{y.number_field("a", a, "a number"), y.number_field("b", b), y.string_field("s", s)};
  };
  const YamlReader ok = parse("top: {s: hi, a: 2}\n");
  ASSERT_TRUE(ok.read_map(ok.root()["top"], "top", fields(ok)));
  EXPECT_EQ(a, 2.0);
  EXPECT_EQ(b, 0.0);
  EXPECT_EQ(s, "hi");

  const YamlReader unknown = parse("top:\n  a: x\n  c: 1\n");
  const Status u = unknown.read_map(unknown.root()["top"], "top", fields(unknown));
  ASSERT_FALSE(u);  // the unknown key is reported before the bad value
  EXPECT_EQ(u.error().message, "t.yaml:3:3: top.c: unknown key (expected one of: a, b, s)");

  const YamlReader missing = parse("top:\n  b: 1\n");
  const Status m = missing.read_map(missing.root()["top"], "top", fields(missing));
  ASSERT_FALSE(m);
  EXPECT_EQ(m.error().message, "t.yaml:2:3: top.a: missing, expected a number");

  const YamlReader not_map = parse("top: [1]\n");
  const Status n = not_map.read_map(not_map.root()["top"], "top", fields(not_map), "a map with a, b, s");
  ASSERT_FALSE(n);
  EXPECT_EQ(n.error().message, "t.yaml:1:6: top: expected a map with a, b, s");
}

TEST(YamlReader, FailKeyPointsAtTheKeyOrItsNearestAncestor) {
  const YamlReader y = parse("acc:\n  K: [1, 0, 1]\nfaults: {stall_s: 1}\n");
  EXPECT_EQ(y.fail_key("acc.K[1]", "scale must be non-zero").error.message,
            "t.yaml:2:10: acc.K[1]: scale must be non-zero");
  EXPECT_EQ(y.fail_key("faults.stall_every_s", "too short").error.message,
            "t.yaml:3:9: faults.stall_every_s: too short");
  EXPECT_EQ(y.fail_key("rate_hz", "must be > 0").error.message, "t.yaml: rate_hz: must be > 0");  // not in the text
  EXPECT_FALSE(y.find("acc.K[3]").has_value());
  EXPECT_FALSE(y.find("gyr").has_value());
  ASSERT_TRUE(y.find("acc.K[2]").has_value());
  EXPECT_EQ(y.find("acc.K[2]")->Scalar(), "1");
  // Lookups leave the document as it was.
  EXPECT_EQ(y.root().size(), 2u);
  EXPECT_EQ(y.root()["acc"]["K"].size(), 3u);
}

TEST(YamlReader, LoadErrorsNameTheFile) {
  const auto syntax = YamlReader::load_string("acc: [1, 2\n", "cfg.yaml");
  ASSERT_FALSE(syntax);
  EXPECT_EQ(syntax.error().message.rfind("cfg.yaml:2:1: not valid YAML: ", 0), 0u) << syntax.error().message;
  const auto missing = YamlReader::load_file("/nonexistent/x.yaml");
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().message, "/nonexistent/x.yaml: cannot open for reading: No such file or directory");
  EXPECT_EQ(missing.error().code, ENOENT);
  const auto dir = YamlReader::load_file("/");
  ASSERT_FALSE(dir);
  EXPECT_EQ(dir.error().message, "/: cannot read: Is a directory");

  const std::string p = ::testing::TempDir() + "imurt_text_" + std::to_string(::getpid()) + ".yaml";
  std::ofstream(p) << "a: 1\n";
  const auto file = YamlReader::load_file(p);
  ASSERT_TRUE(file) << file.error().message;
  EXPECT_EQ(file->source(), p);
  EXPECT_EQ(file->where(file->root()["a"]), p + ":1:4");
  std::filesystem::remove(p);
  const YamlReader empty = parse("");
  EXPECT_TRUE(empty.root().IsNull());
  EXPECT_EQ(empty.where(empty.root()["x"]), "t.yaml");  // no such node: no position
}

TEST(YamlEmitter, NumbersAndSequences) {
  YAML::Emitter e;
  const double v[3] = {1e-5, 0.0021, -3};
  e << YAML::BeginMap << YAML::Key << "rw" << YAML::Value << YamlNumber{2e-7} << YAML::Key << "b" << YAML::Value
    << YamlNumbers{v} << YAML::EndMap;
  EXPECT_EQ(std::string(e.c_str()), "rw: 2.0e-07\nb: [1.0e-05, 0.0021, -3]");
}
