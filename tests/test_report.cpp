// Stats reports: text, markdown, CSV and JSON (src/report/report.hpp, docs/output.md).

#include <fmt/format.h>
#include <catch2/catch.hpp>

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "balcal/balcal.hpp"
#include "io/input_error.hpp"
#include "io/shortest_text.hpp"
#include "report/report.hpp"
#include "study/evaluate.hpp"

using balcal::app::Evaluation;
using balcal::app::Figure;
using balcal::app::Method;
using balcal::app::MethodSetResult;
using balcal::app::ReportFormat;
using balcal::app::ReportOptions;

namespace {

/// A per-process suffix for temporary files, so concurrent test runs do not collide.
const std::string& temp_suffix() {
  static const std::string suffix = std::to_string(std::random_device{}());
  return suffix;
}

constexpr double nan_value = std::numeric_limits<double>::quiet_NaN();

/// The paper's figures of one row: dI_aver, dI_pp, dT_aver, dT_pp, sigma_I, sigma_T.
struct Row {
  double dI_aver, dI_pp, dT_aver, dT_pp, sigma_I, sigma_T;
};

balcal::ErrorStats<double> stats_of(const Row& r, int n_dI = 73, int n_dT = 73) {
  balcal::ErrorStats<double> s;
  s.point_count = n_dI;
  s.toolface_undefined_count = n_dI - n_dT;
  s.inclination_error_deg.count = n_dI;
  s.inclination_error_deg.mean = r.dI_aver;
  s.inclination_error_deg.peak_to_peak = r.dI_pp;
  s.inclination_error_deg.std_dev = r.sigma_I;
  s.inclination_error_deg.rms = 0.5;
  s.inclination_error_deg.max_abs = 0.25;
  s.toolface_error_deg.count = n_dT;
  s.toolface_error_deg.mean = r.dT_aver;
  s.toolface_error_deg.peak_to_peak = r.dT_pp;
  s.toolface_error_deg.std_dev = r.sigma_T;
  s.toolface_error_deg.rms = 1.5;
  s.toolface_error_deg.max_abs = 1.25;
  return s;
}

/// A correction from readings M = K·g + b (5 V/g with misalignment and bias): not the identity.
balcal::Correction<double> correction_of(const balcal::Design<double>& design) {
  balcal::Matrix3<double> k;
  k << 5.0, 0.02, -0.01, 0.03, 4.9, 0.015, -0.02, 0.01, 5.1;
  const balcal::Vector3<double> b(0.011, -0.023, 0.037);
  std::vector<balcal::Vector3<double>> readings;
  for (const auto& p : design.position_span()) {
    readings.push_back(k * balcal::gravity_vector_deg(p.inclination_deg, p.toolface_deg) + b);
  }
  auto result = balcal::calibrate(design, std::span<const balcal::Vector3<double>>(readings));
  REQUIRE(result.ok());
  return *result.correction;
}

/// TC, ABC, EABC on the paper's sets 5.004° and 0.612°, figures from its Tables 1–3; ABC is
/// unavailable at 0.612° and EABC's σ is NaN there (as with n < 2).
Evaluation paper_evaluation() {
  Evaluation e;
  e.source = "paper \"tables\".csv";
  e.set_inclinations_deg = {5.004, 0.612};
  e.methods = {Method::TC, Method::ABC, Method::EABC};
  const std::map<std::pair<int, int>, Row> rows{
      {{0, 0}, {0.00961, 0.04065, 0.10160, 0.62373, 0.01368, 0.20000}},
      {{0, 1}, {0.01124, 0.03856, 1.03728, 3.17802, 0.01246, 1.09028}},
      {{1, 0}, {-0.00001, 0.02337, 0.00769, 0.15963, 0.00518, 0.03094}},
      {{2, 0}, {-0.00943, 0.01156, 0.00321, 0.10031, 0.00195, 0.01544}},
      {{2, 1}, {-0.01236, 0.01384, -0.00831, 0.72548, nan_value, nan_value}},
  };
  for (int m = 0; m < 3; ++m) {
    for (int s = 0; s < 2; ++s) {
      MethodSetResult r;
      r.method = e.methods[static_cast<std::size_t>(m)];
      r.set_index = s;
      r.set_inclination_deg = e.set_inclinations_deg[static_cast<std::size_t>(s)];
      const auto it = rows.find({m, s});
      r.available = it != rows.end();
      if (!r.available) {
        r.unavailable_reason = "missing position T = 45°";
      } else {
        r.stats = stats_of(it->second, 73, m == 0 && s == 0 ? 72 : 73);
        r.calibration_inclination_deg = m == 0 ? 0.0 : r.set_inclination_deg;
        r.correction = m == 0   ? correction_of(balcal::tc_design<double>())
                       : m == 1 ? correction_of(balcal::abc_design<double>(r.set_inclination_deg))
                                : correction_of(balcal::eabc_design<double>(r.set_inclination_deg));
      }
      e.results.push_back(r);
    }
  }
  return e;
}

std::string report(const Evaluation& e, ReportFormat f,
                   std::optional<Method> baseline = std::nullopt) {
  std::ostringstream out;
  balcal::app::write_stats_report(out, e, ReportOptions{f, baseline});
  return out.str();
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::vector<std::string> words_of(const std::string& line) {
  std::vector<std::string> words;
  std::istringstream in(line);
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

/// The whitespace-separated cells of the row starting with `first` in the table whose title
/// line starts with `title`; empty when not found.
std::vector<std::string> text_row(const std::string& text, const std::string& title,
                                  const std::string& first) {
  const std::vector<std::string> lines = lines_of(text);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (lines[i].rfind(title, 0) != 0) continue;
    for (std::size_t j = i + 1; j < lines.size() && !lines[j].empty(); ++j) {
      const auto w = words_of(lines[j]);
      if (!w.empty() && w.front() == first) return w;
    }
  }
  return {};
}

bool contains_ci(std::string text, std::string needle) {
  for (char& c : text) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return text.find(needle) != std::string::npos;
}

// --- A minimal JSON parser: enough to check validity and read values back ------------------------

struct Json {
  enum class Type { null, boolean, number, string, array, object } type = Type::null;
  bool b = false;
  double number = 0;
  std::string string;
  std::vector<Json> array;
  struct Member;  // key and value; not std::pair, which clang rejects for an incomplete Json
  std::vector<Member> object;  // in document order

  const Json& operator[](const std::string& key) const;
  const Json& operator[](std::size_t i) const { return array.at(i); }
};

struct Json::Member {
  std::string key;
  Json value;
};

const Json& Json::operator[](const std::string& key) const {
  for (const auto& [k, v] : object) {
    if (k == key) return v;
  }
  throw std::out_of_range("no key " + key);
}

class JsonParser {
 public:
  explicit JsonParser(const std::string& text) : s_(text) {}
  Json parse() {
    Json v = value();
    ws();
    if (i_ != s_.size()) fail("trailing text");
    return v;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error("JSON: " + what + " at offset " + std::to_string(i_));
  }
  void ws() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\n' || s_[i_] == '\t' || s_[i_] == '\r'))
      ++i_;
  }
  bool eat(char c) {
    ws();
    if (i_ < s_.size() && s_[i_] == c) {
      ++i_;
      return true;
    }
    return false;
  }
  void expect(char c) {
    if (!eat(c)) fail(std::string("expected '") + c + "'");
  }
  bool literal(const char* word) {
    const std::string w(word);
    if (s_.compare(i_, w.size(), w) != 0) return false;
    i_ += w.size();
    return true;
  }
  std::string str() {
    expect('"');
    std::string r;
    while (true) {
      if (i_ >= s_.size()) fail("unterminated string");
      const char c = s_[i_++];
      if (c == '"') return r;
      if (static_cast<unsigned char>(c) < 0x20) fail("control character in string");
      if (c != '\\') {
        r += c;
        continue;
      }
      if (i_ >= s_.size()) fail("bad escape");
      const char e = s_[i_++];
      switch (e) {
        case '"': r += '"'; break;
        case '\\': r += '\\'; break;
        case '/': r += '/'; break;
        case 'b': r += '\b'; break;
        case 'f': r += '\f'; break;
        case 'n': r += '\n'; break;
        case 'r': r += '\r'; break;
        case 't': r += '\t'; break;
        case 'u': {
          if (i_ + 4 > s_.size()) fail("bad \\u escape");
          const unsigned code = static_cast<unsigned>(std::stoul(s_.substr(i_, 4), nullptr, 16));
          i_ += 4;
          if (code >= 0x80) fail("test parser handles ASCII \\u escapes only");
          r += static_cast<char>(code);
          break;
        }
        default: fail("bad escape");
      }
    }
  }
  Json value() {
    ws();
    Json v;
    if (i_ >= s_.size()) fail("unexpected end");
    const char c = s_[i_];
    if (c == '{') {
      ++i_;
      v.type = Json::Type::object;
      if (eat('}')) return v;
      do {
        ws();
        std::string k = str();
        expect(':');
        v.object.push_back({std::move(k), value()});
      } while (eat(','));
      expect('}');
    } else if (c == '[') {
      ++i_;
      v.type = Json::Type::array;
      if (eat(']')) return v;
      do {
        v.array.push_back(value());
      } while (eat(','));
      expect(']');
    } else if (c == '"') {
      v.type = Json::Type::string;
      v.string = str();
    } else if (literal("true")) {
      v.type = Json::Type::boolean;
      v.b = true;
    } else if (literal("false")) {
      v.type = Json::Type::boolean;
    } else if (literal("null")) {
      v.type = Json::Type::null;
    } else {
      // JSON number grammar: -?(0|[1-9][0-9]*)(\.[0-9]+)?([eE][+-]?[0-9]+)?
      const std::size_t start = i_;
      if (s_[i_] == '-') ++i_;
      const auto digits = [&] {
        const std::size_t from = i_;
        while (i_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[i_]))) ++i_;
        if (i_ == from) fail("digit expected");
        return i_ - from;
      };
      if (i_ < s_.size() && s_[i_] == '0') {
        ++i_;
      } else {
        digits();
      }
      if (i_ < s_.size() && s_[i_] == '.') {
        ++i_;
        digits();
      }
      if (i_ < s_.size() && (s_[i_] == 'e' || s_[i_] == 'E')) {
        ++i_;
        if (i_ < s_.size() && (s_[i_] == '+' || s_[i_] == '-')) ++i_;
        digits();
      }
      v.type = Json::Type::number;
      v.number = std::strtod(s_.substr(start, i_ - start).c_str(), nullptr);
    }
    return v;
  }

  const std::string& s_;
  std::size_t i_ = 0;
};

bool have_python() {
  static const bool found = std::system("python3 -c 'pass' >/dev/null 2>&1") == 0;
  return found;
}

/// Runs python3's json module on `text`; true when it loads.
bool python_json_loads(const std::string& text) {
  const auto path =
      std::filesystem::temp_directory_path() / ("balcal_test_report_" + temp_suffix() + ".json");
  std::ofstream(path) << text;
  const std::string cmd =
      "python3 -c 'import json,sys; json.load(open(sys.argv[1], encoding=\"utf-8\"))' '" +
      path.string() + "'";
  const bool ok = std::system(cmd.c_str()) == 0;
  std::filesystem::remove(path);
  return ok;
}

}  // namespace

TEST_CASE("percentages are |figure| / |baseline| x 100, n/a without a usable baseline") {
  using balcal::app::percentage_of;
  CHECK(*percentage_of(0.10031, 0.15963) == Approx(62.8391).epsilon(1e-5));
  CHECK(*percentage_of(-0.00428, 0.00769) == Approx(55.6567).epsilon(1e-5));  // absolute values
  CHECK(*percentage_of(0.5, -0.25) == Approx(200.0));
  CHECK_FALSE(percentage_of(1.0, 0.0));
  CHECK_FALSE(percentage_of(nan_value, 1.0));
  CHECK_FALSE(percentage_of(1.0, nan_value));
  CHECK_FALSE(percentage_of(1.0, std::numeric_limits<double>::infinity()));
  CHECK_FALSE(percentage_of(1e300, 1e-300));  // overflows to inf
}

TEST_CASE("a calibration failure reads without inf or nan") {
  using balcal::CalibrationStatus;
  using balcal::app::describe_calibration_failure;
  constexpr double inf = std::numeric_limits<double>::infinity();
  // Found by fuzz_csv: a reading of -2.2e48 made TC's triplet numerically singular, and the
  // reason printed "condition number inf"
  // (tests/fuzz/corpus/fuzz_csv/found_singular_huge_reading.csv).
  CHECK(describe_calibration_failure(CalibrationStatus::ill_conditioned_group, 0, -1, inf) ==
        "ill-conditioned group (group 1): singular (infinite condition number)");
  CHECK(describe_calibration_failure(CalibrationStatus::ill_conditioned_group, 2, -1, 7.94e49) ==
        "ill-conditioned group (group 3): condition number 7.94e+49");
  CHECK(describe_calibration_failure(CalibrationStatus::singular_group, 0, -1, 2.5e-48) ==
        "singular group (group 1): relative determinant 2.5e-48");
  CHECK(describe_calibration_failure(CalibrationStatus::non_finite_reading, -1, 4, 0) ==
        "non-finite reading (position 5)");
}

TEST_CASE("number formatting never prints nan or inf") {
  using balcal::app::format_fixed;
  using balcal::app::format_shortest;
  CHECK(format_fixed(0.101604, 5) == "0.10160");
  CHECK(format_fixed(-0.000001, 5) == "0.00000");  // no "-0.00000"
  CHECK(format_fixed(-0.00001, 5) == "-0.00001");
  CHECK(format_fixed(nan_value, 5) == "n/a");
  CHECK(format_fixed(std::numeric_limits<double>::infinity(), 5) == "n/a");
  CHECK(format_shortest(0.1) == "0.1");
  CHECK(format_shortest(5.004) == "5.004");
  CHECK(std::strtod(format_shortest(1.0 / 3.0).c_str(), nullptr) == 1.0 / 3.0);
  CHECK(format_shortest(nan_value, "null") == "null");
  CHECK(format_shortest(nan_value).empty());
}

TEST_CASE("write_shortest writes fmt's \"{}\" text, which reads back to the same number") {
  // Random bit patterns cover every exponent (subnormals included) and both notations; the
  // values near the notation thresholds (1e-4, 1e16) and round numbers cover the edges.
  std::mt19937_64 rng(17);
  const auto check = [](auto v) {
    std::array<char, balcal::app::max_shortest_chars> text{};
    const std::string got(text.data(), balcal::app::write_shortest(text.data(), v));
    INFO(got);
    CHECK(got == fmt::format("{}", v));
  };
  for (int i = 0; i < 100000; ++i) {
    const std::uint64_t bits = rng();
    check(std::bit_cast<double>(bits));
    check(std::bit_cast<float>(static_cast<std::uint32_t>(bits >> 32)));
    check(std::uniform_real_distribution<double>(0, 360)(rng));
    check(static_cast<float>(std::uniform_real_distribution<double>(0, 360)(rng)));
  }
  for (const double v : {0.0, -0.0, 1.0, 10.0, 1e-4, 9.999999999999999e-5, 1e-5, 1e15, 1e16,
                         9999999999999998.0, 123456789012345680.0, 5e-324, 1.7976931348623157e308,
                         -2.2250738585072014e-308, 0.1, 359.99999999999994, 90.0}) {
    check(v);
    check(static_cast<float>(v));
  }
}

TEST_CASE("csv report: exact header, golden rows, empty figures when unavailable") {
  const std::string csv = report(paper_evaluation(), ReportFormat::csv);
  const auto lines = lines_of(csv);
  REQUIRE(lines.size() == 7);  // header + 3 methods × 2 sets, nothing else
  CHECK(lines[0] == "method,inclination_deg,n,dI_aver,dI_pp,dT_aver,dT_pp,sigma_I,sigma_T");
  // n counts the dT series (72 here: one point without toolface).
  CHECK(lines[1] == "TC,5.004,72,0.00961,0.04065,0.1016,0.62373,0.01368,0.2");
  CHECK(lines[2] == "TC,0.612,73,0.01124,0.03856,1.03728,3.17802,0.01246,1.09028");
  CHECK(lines[3] == "ABC,5.004,73,-1e-05,0.02337,0.00769,0.15963,0.00518,0.03094");
  CHECK(lines[4] == "ABC,0.612,0,,,,,,");
  CHECK(lines[6] == "EABC,0.612,73,-0.01236,0.01384,-0.00831,0.72548,,");  // NaN σ: empty
  for (const auto& line : lines) CHECK(std::count(line.begin(), line.end(), ',') == 8);
}

TEST_CASE("csv report keeps full precision") {
  Evaluation e = paper_evaluation();
  e.results[0].stats.toolface_error_deg.peak_to_peak = 0.1 + 0.2;  // 0.30000000000000004
  const auto lines = lines_of(report(e, ReportFormat::csv));
  CHECK(lines[1].find(",0.30000000000000004,") != std::string::npos);
}

TEST_CASE("text report: one table per method, five decimals, units, unavailable rows") {
  const std::string text = report(paper_evaluation(), ReportFormat::text);
  CHECK(text.find("Source: paper \"tables\".csv") != std::string::npos);
  CHECK(text.find("Table: TC — attitude errors, degrees (n = 72–73)") != std::string::npos);
  CHECK(text.find("Table: ABC — attitude errors, degrees (n = 73)") != std::string::npos);
  CHECK(text.find("Table: EABC — attitude errors, degrees (n = 73)") != std::string::npos);
  for (const char* h :
       {"I (°)", "dI_aver (°)", "dI_p-p (°)", "dT_aver (°)", "dT_p-p (°)", "σ_I (°)", "σ_T (°)"}) {
    CHECK(text.find(h) != std::string::npos);
  }
  CHECK(text_row(text, "Table: TC", "5.004") ==
        std::vector<std::string>{"5.004", "0.00961", "0.04065", "0.10160", "0.62373", "0.01368",
                                 "0.20000"});
  CHECK(text_row(text, "Table: ABC", "5.004") ==
        std::vector<std::string>{"5.004", "-0.00001", "0.02337", "0.00769", "0.15963", "0.00518",
                                 "0.03094"});
  // Unavailable: a row with the reason, and the other set still prints.
  CHECK(text.find("0.612  unavailable: missing position T = 45°") != std::string::npos);
  // NaN σ prints n/a.
  CHECK(text_row(text, "Table: EABC", "0.612") ==
        std::vector<std::string>{"0.612", "-0.01236", "0.01384", "-0.00831", "0.72548", "n/a",
                                 "n/a"});
  CHECK(text.find("I = 5.004°: 1 point(s) with undefined toolface left out of dT.") !=
        std::string::npos);
  CHECK(text.find("Calibrated per set: Ic = the set's inclination.") != std::string::npos);
  CHECK_FALSE(contains_ci(text, "nan"));
  CHECK_FALSE(contains_ci(text, "inf"));
}

TEST_CASE("text report: columns are aligned") {
  const std::string text = report(paper_evaluation(), ReportFormat::text);
  const auto lines = lines_of(text);
  // Header and full rows of one table end at the same display column.
  const auto width = [](const std::string& s) {
    return std::count_if(s.begin(), s.end(),
                         [](char c) { return (static_cast<unsigned char>(c) & 0xC0) != 0x80; });
  };
  std::size_t title = 0;
  while (lines[title].rfind("Table: TC", 0) != 0) ++title;
  CHECK(width(lines[title + 1]) == width(lines[title + 2]));
  CHECK(width(lines[title + 1]) == width(lines[title + 3]));
}

TEST_CASE("comparison: by default each method against the one listed before it") {
  const std::string text = report(paper_evaluation(), ReportFormat::text);
  CHECK(text.find("Comparison: ABC as % of TC") != std::string::npos);
  CHECK(text.find("Comparison: EABC as % of ABC") != std::string::npos);
  CHECK(text.find("of EABC") == std::string::npos);
  // EABC / ABC at 5.004°, by hand: 0.00943/0.00001 = 94300.0, 0.01156/0.02337 = 49.5,
  // 0.00321/0.00769 = 41.7, 0.10031/0.15963 = 62.8, 0.00195/0.00518 = 37.6, 0.01544/0.03094 = 49.9.
  CHECK(text_row(text, "Comparison: EABC as % of ABC", "5.004") ==
        std::vector<std::string>{"5.004", "94300.0", "49.5", "41.7", "62.8", "37.6", "49.9"});
  // ABC / TC at 5.004°: 0.1, 57.5, 7.6, 25.6, 37.9, 15.5.
  CHECK(text_row(text, "Comparison: ABC as % of TC", "5.004") ==
        std::vector<std::string>{"5.004", "0.1", "57.5", "7.6", "25.6", "37.9", "15.5"});
  // A side unavailable at 0.612°: every cell n/a.
  CHECK(text_row(text, "Comparison: EABC as % of ABC", "0.612") ==
        std::vector<std::string>{"0.612", "n/a", "n/a", "n/a", "n/a", "n/a", "n/a"});
}

TEST_CASE("comparison: an explicit baseline compares every other method against it") {
  const std::string text = report(paper_evaluation(), ReportFormat::text, Method::TC);
  CHECK(text.find("Comparison: ABC as % of TC") != std::string::npos);
  CHECK(text.find("Comparison: EABC as % of TC") != std::string::npos);
  CHECK(text.find("of ABC") == std::string::npos);
  CHECK(text.find("TC as % of TC") == std::string::npos);
  // EABC / TC at 0.612°: 110.0, 35.9, 0.8, 22.8, σ NaN → n/a.
  CHECK(text_row(text, "Comparison: EABC as % of TC", "0.612") ==
        std::vector<std::string>{"0.612", "110.0", "35.9", "0.8", "22.8", "n/a", "n/a"});

  const std::string base_last = report(paper_evaluation(), ReportFormat::text, Method::EABC);
  CHECK(base_last.find("Comparison: TC as % of EABC") != std::string::npos);
  CHECK(base_last.find("Comparison: ABC as % of EABC") != std::string::npos);
}

TEST_CASE("comparison: a baseline figure of 0 prints n/a") {
  Evaluation e = paper_evaluation();
  e.results[0].stats.inclination_error_deg.mean = 0.0;  // TC at 5.004°
  const std::string text = report(e, ReportFormat::text);
  const auto row = text_row(text, "Comparison: ABC as % of TC", "5.004");
  REQUIRE(row.size() == 7);
  CHECK(row[1] == "n/a");
  CHECK(row[2] == "57.5");
}

TEST_CASE("a baseline that was not evaluated is an input error, before anything is written") {
  std::ostringstream out;
  CHECK_THROWS_AS(balcal::app::write_stats_report(out, paper_evaluation(),
                                                  ReportOptions{ReportFormat::text, Method::LS}),
                  balcal::app::InputError);
  CHECK(out.str().empty());
  CHECK_THROWS_WITH(balcal::app::comparison_pairs(paper_evaluation(), Method::BC),
                    Catch::Contains("BC") && Catch::Contains("TC, ABC, EABC"));
}

TEST_CASE("one method: no comparison table") {
  Evaluation e;
  e.set_inclinations_deg = {1.0};
  e.methods = {Method::EABC};
  MethodSetResult r;
  r.method = Method::EABC;
  r.set_inclination_deg = 1.0;
  r.available = true;
  r.stats = stats_of({0, 0, 0, 0, 0, 0});
  e.results.push_back(r);
  const std::string text = report(e, ReportFormat::text);
  CHECK(text.find("Table: EABC") != std::string::npos);
  CHECK(text.find("Comparison") == std::string::npos);
  CHECK(text.find("Source:") == std::string::npos);  // no source given
}

TEST_CASE("markdown report: GitHub tables with the same figures") {
  const std::string md = report(paper_evaluation(), ReportFormat::md);
  CHECK(md.find("### Table: TC — attitude errors, degrees (n = 72–73)") != std::string::npos);
  CHECK(
      md.find(
          "| I (°) | dI_aver (°) | dI_p-p (°) | dT_aver (°) | dT_p-p (°) | σ_I (°) | σ_T (°) |") !=
      std::string::npos);
  CHECK(md.find("|---:|---:|---:|---:|---:|---:|---:|") != std::string::npos);
  CHECK(md.find("| 5.004 | 0.00961 | 0.04065 | 0.10160 | 0.62373 | 0.01368 | 0.20000 |") !=
        std::string::npos);
  CHECK(md.find("| 0.612 | unavailable: missing position T = 45° |  |  |  |  |  |") !=
        std::string::npos);
  CHECK(md.find("| 5.004 | 94300.0 | 49.5 | 41.7 | 62.8 | 37.6 | 49.9 |") != std::string::npos);
  CHECK(md.find("### Comparison: EABC as % of ABC") != std::string::npos);
  // Every table line has 8 unescaped pipes (7 columns).
  for (const auto& line : lines_of(md)) {
    if (line.empty() || line[0] != '|') continue;
    int pipes = 0;
    for (std::size_t i = 0; i < line.size(); ++i)
      pipes += line[i] == '|' && (i == 0 || line[i - 1] != '\\');
    CHECK(pipes == 8);
  }
  CHECK_FALSE(contains_ci(md, "nan"));
}

TEST_CASE("markdown report escapes pipes in reasons") {
  Evaluation e = paper_evaluation();
  e.results[3].unavailable_reason = "a|b\nc";
  const std::string md = report(e, ReportFormat::md);
  CHECK(md.find("unavailable: a\\|b c |") != std::string::npos);
}

TEST_CASE("json report: valid, stable keys, figures, reasons and corrections") {
  const Evaluation e = paper_evaluation();
  const std::string text = report(e, ReportFormat::json);
  Json j;
  REQUIRE_NOTHROW(j = JsonParser(text).parse());
  CHECK(text.find("\n  \"source\": ") != std::string::npos);  // 2-space indent
  CHECK(j["source"].string == "paper \"tables\".csv");
  REQUIRE(j["set_inclinations_deg"].array.size() == 2);
  CHECK(j["set_inclinations_deg"][1].number == 0.612);
  CHECK(j["methods"][2].string == "EABC");
  const auto& results = j["results"].array;
  REQUIRE(results.size() == 6);

  std::vector<std::string> keys;
  for (const auto& [k, v] : results[0].object) keys.push_back(k);
  CHECK(keys == std::vector<std::string>{"method", "set_index", "inclination_deg", "available",
                                         "unavailable_reason", "calibration_inclination_deg",
                                         "point_count", "toolface_undefined_count",
                                         "rejected_count", "dI", "dT", "correction"});

  const Json& tc = results[0];
  CHECK(tc["method"].string == "TC");
  CHECK(tc["available"].b);
  CHECK(tc["unavailable_reason"].type == Json::Type::null);
  CHECK(tc["dI"]["n"].number == 73);
  CHECK(tc["dT"]["n"].number == 72);
  CHECK(tc["toolface_undefined_count"].number == 1);
  CHECK(tc["dT"]["pp"].number == 0.62373);
  CHECK(tc["dI"]["aver"].number == 0.00961);
  CHECK(tc["dT"]["sigma"].number == 0.2);
  CHECK(tc["dT"]["rms"].number == 1.5);
  CHECK(tc["dT"]["max_abs"].number == 1.25);

  // The correction, row-major: matrix[r][c] == C(r, c).
  const balcal::Correction<double>& c = *e.results[4].correction;  // EABC at 5.004°
  const Json& jc = results[4]["correction"];
  CHECK(jc["rule"].string == "sector");
  CHECK(jc["sector_origin_deg"].number == 0.0);
  CHECK(jc["sector_width_deg"].number == 90.0);
  CHECK(jc["calibration_inclination_deg"].number == 5.004);
  CHECK(jc["condition"].number == c.condition());
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k)
      CHECK(jc["matrix"][static_cast<std::size_t>(r)][static_cast<std::size_t>(k)].number ==
            c.matrix()(r, k));
  }
  CHECK(c.matrix()(0, 1) != c.matrix()(1, 0));  // the layout check means something
  REQUIRE(jc["groups"].array.size() == 4);
  CHECK(jc["groups"][3]["matrix"][2][0].number == c.group_matrix(3)(2, 0));
  CHECK(jc["groups"][3]["condition"].number == c.group_condition(3));
  CHECK(jc["groups"][3]["relative_det"].number == c.group_relative_det(3));

  const Json& abc = results[3];  // ABC at 0.612°: unavailable
  CHECK_FALSE(abc["available"].b);
  CHECK(abc["unavailable_reason"].string == "missing position T = 45°");
  CHECK(abc["correction"].type == Json::Type::null);
  CHECK(abc["dT"]["pp"].type == Json::Type::null);  // NaN → null

  CHECK(results[5]["dT"]["sigma"].type == Json::Type::null);  // EABC σ NaN
  CHECK_FALSE(contains_ci(text, "nan"));
  CHECK_FALSE(contains_ci(text, "inf"));

  if (have_python()) {
    CHECK(python_json_loads(text));
  } else {
    WARN("python3 not found: JSON checked by the test's own parser only");
  }
}

TEST_CASE("json: strings are escaped, sector corrections carry origin and width") {
  Evaluation e = paper_evaluation();
  e.source = "a\"b\\c\n\td\x01";
  e.methods[2] = Method::EABC_mean;
  for (std::size_t s = 0; s < 2; ++s) {
    e.results[4 + s].method = Method::EABC_mean;
    e.results[4 + s].correction =
        correction_of(balcal::eabc_design<double>(e.set_inclinations_deg[s]));
  }
  const std::string text = report(e, ReportFormat::json);
  CHECK(text.find(R"("source": "a\"b\\c\n\td\u0001")") != std::string::npos);
  const Json j = JsonParser(text).parse();
  CHECK(j["source"].string == e.source);
  const Json& c = j["results"][4]["correction"];
  CHECK(c["rule"].string == "sector");
  CHECK(c["sector_origin_deg"].number == 0.0);
  CHECK(c["sector_width_deg"].number == 90.0);
  CHECK(j["methods"][2].string == "EABC-mean");
  if (have_python()) CHECK(python_json_loads(text));
}

TEST_CASE("json writer: nesting, inline arrays, empty containers") {
  std::ostringstream out;
  balcal::app::JsonWriter w(out);
  w.begin_object();
  w.key("a").begin_array(true).number(1).number(0.5).null().end_array();
  w.key("b").begin_object().end_object();
  w.key("c").begin_array().end_array();
  w.key("d").begin_array().begin_object().key("x").boolean(false).end_object().end_array();
  w.key("e").number(std::numeric_limits<double>::infinity());
  w.end_object();
  CHECK(out.str() ==
        "{\n"
        "  \"a\": [1, 0.5, null],\n"
        "  \"b\": {},\n"
        "  \"c\": [],\n"
        "  \"d\": [\n"
        "    {\n"
        "      \"x\": false\n"
        "    }\n"
        "  ],\n"
        "  \"e\": null\n"
        "}");
  CHECK_NOTHROW(JsonParser(out.str()).parse());
}

TEST_CASE("figures: keys, labels and values in the tables' column order") {
  using balcal::app::all_figures;
  const auto s = stats_of({1, 2, 3, 4, 5, 6});
  std::vector<double> values;
  std::vector<std::string> keys;
  for (Figure f : all_figures) {
    values.push_back(balcal::app::figure_value(s, f));
    keys.emplace_back(balcal::app::figure_key(f));
  }
  CHECK(values == std::vector<double>{1, 2, 3, 4, 5, 6});
  CHECK(keys ==
        std::vector<std::string>{"dI_aver", "dI_pp", "dT_aver", "dT_pp", "sigma_I", "sigma_T"});
  CHECK(balcal::app::figure_label(Figure::sigma_T) == "σ_T");
  CHECK(balcal::app::figure_label(Figure::dT_pp) == "dT_p-p");
}
