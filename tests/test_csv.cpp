// Tests of the turntable CSV reader (src/io/turntable_csv.cpp, docs/csv.md).
#include <fmt/format.h>
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <random>
#include <span>
#include <sstream>
#include <streambuf>
#include <string>
#include <vector>

#include "io/csv_fields.hpp"
#include "io/csv_pieces.hpp"
#include "io/input_error.hpp"
#include "io/turntable_csv.hpp"

using balcal::app::InputError;
using balcal::app::read_turntable_csv;
using balcal::app::TurntableData;

namespace {

TurntableData read(const std::string& text, const std::string& source = "t.csv") {
  std::istringstream in(text);
  return read_turntable_csv(in, source);
}

/// The InputError that reading `text` throws (fails the test when none is thrown).
InputError error_of(const std::string& text) {
  try {
    (void)read(text);
  } catch (const InputError& e) {
    return e;
  }
  FAIL("no InputError thrown for:\n" << text);
  return InputError("", 0, "", "");
}

const std::string kHeader = "inclination_deg,toolface_deg,ax,ay,az\n";

}  // namespace

TEST_CASE("csv: columns are found by name in any order; extra columns are ignored") {
  const auto d = read(
      "az, note ,toolface_deg,ay,inclination_deg,ax\n"
      "4.9, first ,30,0.2,5.004,0.1\n"
      "4.8,anything at all,60,-0.25,3.006,-0.125\n");
  REQUIRE(d.positions.size() == 2);
  CHECK(d.row_count == 2);
  CHECK(d.source == "t.csv");
  const auto& p = d.positions[0];
  CHECK(p.inclination_deg == 5.004);
  CHECK(p.toolface_deg == 30.0);
  CHECK(p.mean_reading.x() == 0.1);
  CHECK(p.mean_reading.y() == 0.2);
  CHECK(p.mean_reading.z() == 4.9);
  CHECK(p.reading_count == 1);
  CHECK(p.first_line == 2);
  const auto& q = d.positions[1];
  CHECK(q.inclination_deg == 3.006);
  CHECK(q.toolface_deg == 60.0);
  CHECK(q.mean_reading.x() == -0.125);
  CHECK(q.mean_reading.y() == -0.25);
  CHECK(q.mean_reading.z() == 4.8);
  CHECK(q.first_line == 3);
}

TEST_CASE("csv: comments, blank lines, CRLF, BOM and spaces around fields") {
  const auto d = read(
      "\xEF\xBB\xBF# turntable TX-4S, unit V\r\n"
      "\r\n"
      "   \t \r\n"
      "  inclination_deg , toolface_deg ,ax,ay,  az  \r\n"
      "#second comment\r\n"
      "  1.206 ,\t 90 , 0.5 ,-1.5e-2, 4.99 \r\n"
      "\r\n"
      "1.206,180,+0.25,0,5\r\n");
  REQUIRE(d.comments.size() == 2);
  CHECK(d.comments[0] == " turntable TX-4S, unit V");
  CHECK(d.comments[1] == "second comment");
  REQUIRE(d.positions.size() == 2);
  CHECK(d.row_count == 2);
  CHECK(d.positions[0].inclination_deg == 1.206);
  CHECK(d.positions[0].toolface_deg == 90.0);
  CHECK(d.positions[0].mean_reading.x() == 0.5);
  CHECK(d.positions[0].mean_reading.y() == -0.015);
  CHECK(d.positions[0].mean_reading.z() == 4.99);
  CHECK(d.positions[0].first_line == 6);
  CHECK(d.positions[1].mean_reading.x() == 0.25);
  CHECK(d.positions[1].first_line == 8);
}

TEST_CASE("csv: a header preceded by a BOM alone on the first line is still found") {
  const auto d = read("\xEF\xBB\xBF" + kHeader + "0.612,5,1,2,3\n");
  REQUIRE(d.positions.size() == 1);
  CHECK(d.positions[0].inclination_deg == 0.612);
}

TEST_CASE("csv: rows at the same exact position are averaged") {
  const auto d = read(kHeader +
                      "5.004,45,0.25,1,4\n"
                      "3.006,45,9,9,9\n"
                      "5.004,45,0.5,2,5\n"
                      "5.004,45,0.75,3,6\n"
                      "5.0040,45.0,1.0,-2,7\n"  // the same numbers written differently
                      "5.00401,45,7,7,7\n");    // a different position
  REQUIRE(d.positions.size() == 3);
  CHECK(d.row_count == 6);
  const auto& p = d.positions[0];
  CHECK(p.reading_count == 4);
  CHECK(p.first_line == 2);
  CHECK(p.mean_reading.x() == 0.625);  // (0.25 + 0.5 + 0.75 + 1) / 4, exact in binary
  CHECK(p.mean_reading.y() == 1.0);
  CHECK(p.mean_reading.z() == 5.5);
  CHECK(d.positions[1].inclination_deg == 3.006);
  CHECK(d.positions[1].reading_count == 1);
  CHECK(d.positions[1].first_line == 3);
  CHECK(d.positions[2].inclination_deg == 5.00401);
  CHECK(d.positions[2].first_line == 7);
}

TEST_CASE("csv: toolface is stored as given; 0, 360 and 720 are distinct positions") {
  const auto d = read(
      kHeader + "90,0,1,0,0\n90,360,2,0,0\n90,720,3,0,0\n90,-90,4,0,0\n0,-0,0,0,1\n0,0,0,0,3\n");
  REQUIRE(d.positions.size() == 5);
  CHECK(d.positions[1].toolface_deg == 360.0);
  CHECK(d.positions[2].toolface_deg == 720.0);
  CHECK(d.positions[3].toolface_deg == -90.0);
  // −0 and 0 are the same number, hence the same position.
  CHECK(d.positions[4].reading_count == 2);
  CHECK(d.positions[4].mean_reading.z() == 2.0);
  CHECK_FALSE(std::signbit(d.positions[4].toolface_deg));
}

TEST_CASE("csv: number syntax is from_chars' general format plus one leading '+'") {
  const auto d = read(kHeader + "1,2,.5,5.,1E3\n1,3,+0.5,-.5e+2,1e-3\n");
  REQUIRE(d.positions.size() == 2);
  CHECK(d.positions[0].mean_reading == Eigen::Vector3d(0.5, 5.0, 1000.0));
  CHECK(d.positions[1].mean_reading == Eigen::Vector3d(0.5, -50.0, 0.001));
  CHECK(std::string(error_of(kHeader + "1,2,1e,4,5\n").what()) ==
        "t.csv:2: column 'ax': not a number: '1e'");
  CHECK(std::string(error_of(kHeader + "1,2,3,1e-400,5\n").what()) ==
        "t.csv:2: column 'ay': number '1e-400' is out of the range of a double");
}

TEST_CASE("csv: inclination 0 and 180 are in range") {
  const auto d = read(kHeader + "0,0,0,0,1\n180,0,0,0,-1\n");
  CHECK(d.positions.size() == 2);
}

TEST_CASE("csv: no header row") {
  for (const std::string text : {"", "\n\n  \n", "# only a comment\n\n", "\xEF\xBB\xBF"}) {
    const auto e = error_of(text);
    CHECK(std::string(e.what()) ==
          "t.csv: no header row (the file is empty or holds only comments and blank lines)");
    CHECK(e.line() == 0);
    CHECK(e.file() == "t.csv");
  }
}

TEST_CASE("csv: a first line of numbers is reported as a missing header") {
  const auto e = error_of("# c\n5.004,0,0.1,0.2,4.9\n5.004,5,0.1,0.2,4.9\n");
  CHECK(std::string(e.what()) ==
        "t.csv:2: no header row: the first line that is not a comment or blank holds numbers; it "
        "must "
        "name the columns inclination_deg, toolface_deg, ax, ay, az");
}

TEST_CASE("csv: no data rows") {
  const auto e = error_of("# comment\n" + kHeader + "# trailing comment\n\n");
  CHECK(std::string(e.what()) ==
        "t.csv:2: no data rows (the header is the last line that is not a comment or blank)");
  CHECK(e.line() == 2);
}

TEST_CASE("csv: missing required column") {
  const auto e = error_of("\n#c\ninclination_deg,toolface_deg,ax,az\n1,2,3,4\n");
  CHECK(
      std::string(e.what()) ==
      "t.csv:3: column 'ay': missing required column (required: inclination_deg, toolface_deg, ax, "
      "ay, az; the header has 'inclination_deg', 'toolface_deg', 'ax', 'az')");
  CHECK(e.line() == 3);
  CHECK(e.column() == "ay");
}

TEST_CASE("csv: missing column hints: case, separator") {
  const auto e1 = error_of("inclination_deg,toolface_deg,AX,ay,az\n1,2,3,4,5\n");
  CHECK(e1.column() == "ax");
  CHECK_THAT(e1.what(),
             Catch::Matchers::EndsWith("; found 'AX', but column names are case-sensitive"));
  const auto e2 = error_of("inclination_deg;toolface_deg;ax;ay;az\n1;2;3;4;5\n");
  CHECK(e2.column() == "inclination_deg");
  CHECK_THAT(e2.what(), Catch::Matchers::EndsWith(
                            "; the field separator must be a comma, not a semicolon or tab"));
}

TEST_CASE("csv: duplicated required column") {
  const auto e = error_of("ax,inclination_deg,toolface_deg,ay,az,ax\n1,2,3,4,5,6\n");
  CHECK(std::string(e.what()) ==
        "t.csv:1: column 'ax': duplicated required column (fields 1 and 6 of the header)");
  CHECK(e.column() == "ax");
  // A duplicated extra column is ignored like any extra column.
  const auto d = read("note,inclination_deg,toolface_deg,ax,ay,az,note\nx,1,2,3,4,5,y\n");
  CHECK(d.positions.size() == 1);
}

TEST_CASE("csv: too few fields") {
  const auto e = error_of(kHeader + "1,2,3,4,5\n1,2,3,4\n");
  CHECK(std::string(e.what()) ==
        "t.csv:3: column 'az': too few fields: expected 5 (as in the header), found 4");
  CHECK(e.line() == 3);
  CHECK(e.column() == "az");
}

TEST_CASE("csv: too many fields") {
  const auto e = error_of(kHeader + "1.5,2.5,3.5,4.5,5.5,6.5\n");
  CHECK(std::string(e.what()) ==
        "t.csv:2: too many fields: expected 5 (as in the header), found 6");
  CHECK(e.line() == 2);
  CHECK(e.column().empty());
}

TEST_CASE("csv: a decimal comma shows up as too many fields, with a hint") {
  const auto e = error_of(kHeader + "1,206,90,0.5,0.25,4.99\n");
  CHECK(std::string(e.what()) ==
        "t.csv:2: too many fields: expected 5 (as in the header), found 6; is '1,206' one number "
        "written with a decimal comma? Write numbers with a decimal point (1.206)");
  const auto e2 = error_of(kHeader + "0.612,5,-0,00123,0.5,4.99\n");
  CHECK_THAT(e2.what(),
             Catch::Matchers::EndsWith("is '-0,00123' one number written with a decimal comma? "
                                       "Write numbers with a decimal point (-0.00123)"));
}

TEST_CASE("csv: non-numeric fields are quoted") {
  const auto e = error_of(kHeader + "1,2,3,4,5\n1,2,3,4x,5\n");
  CHECK(std::string(e.what()) == "t.csv:3: column 'ay': not a number: '4x'");
  CHECK(e.line() == 3);
  CHECK(e.column() == "ay");
  // The whole trimmed field must be a number; a leading '+' is the only extra accepted.
  CHECK(std::string(error_of(kHeader + "1,2,3 4,4,5\n").what()) ==
        "t.csv:2: column 'ax': not a number: '3 4'");
  CHECK(std::string(error_of(kHeader + "1,2,0x10,4,5\n").what()) ==
        "t.csv:2: column 'ax': not a number: '0x10'");
  CHECK(std::string(error_of(kHeader + "1,2,++3,4,5\n").what()) ==
        "t.csv:2: column 'ax': not a number: '++3'");
  CHECK(std::string(error_of(kHeader + "1,2,+-3,4,5\n").what()) ==
        "t.csv:2: column 'ax': not a number: '+-3'");
  CHECK(std::string(error_of(kHeader + "1,2,3,4,\"5\"\n").what()) ==
        "t.csv:2: column 'az': not a number: '\"5\"'");
  // The first bad field in file order is the one reported.
  CHECK(std::string(error_of("az,ax,ay,toolface_deg,inclination_deg\nz,x,0,0,0\n").what()) ==
        "t.csv:2: column 'az': not a number: 'z'");
  // Long or binary text is shortened and escaped.
  CHECK(std::string(error_of(kHeader + "1,2,3,4," + std::string(50, 'a') + "\n").what()) ==
        "t.csv:2: column 'az': not a number: '" + std::string(40, 'a') + "...'");
  CHECK(std::string(error_of(kHeader + "1,2,3,4,5\x01\n").what()) ==
        "t.csv:2: column 'az': not a number: '5\\x01'");
}

TEST_CASE("csv: empty fields") {
  const auto e = error_of(kHeader + "1,2,,4,5\n");
  CHECK(std::string(e.what()) == "t.csv:2: column 'ax': empty field (a number is required)");
}

TEST_CASE("csv: extra columns are not validated") {
  const auto d = read("inclination_deg,toolface_deg,ax,ay,az,comment\n1,2,3,4,5,\n1,2,3,4,5,nan\n");
  CHECK(d.positions.size() == 1);
  CHECK(d.positions[0].reading_count == 2);
}

TEST_CASE("csv: NaN and infinity are non-finite") {
  for (const std::string bad :
       {"nan", "NaN", "-nan", "inf", "-inf", "+inf", "Infinity", "nan(0x1)"}) {
    const auto e = error_of(kHeader + "1,2,3," + bad + ",5\n");
    CHECK(std::string(e.what()) == "t.csv:2: column 'ay': non-finite value '" + bad +
                                       "' (NaN and infinity are not accepted)");
    CHECK(e.column() == "ay");
  }
}

TEST_CASE("csv: numbers beyond the range of a double") {
  const auto e = error_of(kHeader + "1,1e400,3,4,5\n");
  CHECK(std::string(e.what()) ==
        "t.csv:2: column 'toolface_deg': number '1e400' is out of the range of a double");
}

TEST_CASE("csv: inclination out of range") {
  const auto e = error_of(kHeader + "5,0,1,2,3\n-0.001,0,1,2,3\n");
  CHECK(
      std::string(e.what()) ==
      "t.csv:3: column 'inclination_deg': inclination '-0.001' is out of range (0 to 180 degrees)");
  CHECK(e.line() == 3);
  const auto e2 = error_of(kHeader + "180.0001,0,1,2,3\n");
  CHECK(std::string(e2.what()) ==
        "t.csv:2: column 'inclination_deg': inclination '180.0001' is out of range (0 to 180 "
        "degrees)");
}

TEST_CASE("csv: the optional temperature_c column: mean, coldest and hottest per position") {
  const TurntableData none = read(kHeader + "5,0,1,2,3\n");
  CHECK_FALSE(none.has_temperature);
  CHECK(none.positions[0].temperature_count == 0);
  CHECK(std::isnan(none.positions[0].mean_temperature_c));

  const TurntableData d = read(
      "temperature_c,inclination_deg,toolface_deg,ax,ay,az\n"
      "25.5,5,0,1,2,3\n"
      "26.5,5,0,1,2,3\n"
      "+24,5,0,1,2,3\n"
      "150,1,90,1,2,3\n");
  CHECK(d.has_temperature);
  REQUIRE(d.positions.size() == 2);
  const auto& p = d.positions[0];
  CHECK(p.temperature_count == 3);
  CHECK(p.mean_temperature_c == Approx(76.0 / 3).epsilon(1e-15));
  CHECK(p.min_temperature_c == 24);
  CHECK(p.min_temperature_line == 4);
  CHECK(p.max_temperature_c == 26.5);
  CHECK(p.max_temperature_line == 3);
  CHECK(d.positions[1].mean_temperature_c == 150);
  // The range's ends are accepted.
  CHECK(
      read(kHeader.substr(0, kHeader.size() - 1) + ",temperature_c\n5,0,1,2,3,-60\n5,0,1,2,3,300\n")
          .positions[0]
          .temperature_count == 2);
}

TEST_CASE("csv: temperature_c is checked as every column, and its range") {
  const std::string h = "inclination_deg,toolface_deg,ax,ay,az,temperature_c\n";
  CHECK(std::string(error_of(h + "5,0,1,2,3,25\n5,0,1,2,3,400\n").what()) ==
        "t.csv:3: column 'temperature_c': temperature '400' is out of range (-60 to 300 degC: a "
        "value in kelvin or degF, or a broken sensor?)");
  CHECK(std::string(error_of(h + "5,0,1,2,3,-60.5\n").what()).find("'-60.5' is out of range") !=
        std::string::npos);
  CHECK(std::string(error_of(h + "5,0,1,2,3,hot\n").what()) ==
        "t.csv:2: column 'temperature_c': not a number: 'hot'");
  CHECK(std::string(error_of(h + "5,0,1,2,3,nan\n").what()).find("non-finite value 'nan'") !=
        std::string::npos);
  CHECK(std::string(error_of(h + "5,0,1,2,3,\n").what()) ==
        "t.csv:2: column 'temperature_c': empty field (a number is required)");
  // Left to right: a bad temperature before a bad reading is the one reported.
  CHECK(error_of("temperature_c,inclination_deg,toolface_deg,ax,ay,az\nx,5,0,1,y,3\n").column() ==
        "temperature_c");
  const auto dup = error_of("temperature_c,inclination_deg,toolface_deg,ax,ay,az,temperature_c\n");
  CHECK(std::string(dup.what()) ==
        "t.csv:1: column 'temperature_c': duplicated column (fields 1 and 7 of the header)");
}

TEST_CASE("csv: UTF-16 files are recognised") {
  const auto e = error_of(std::string("\xFF\xFEi\0n\0", 6));
  CHECK(std::string(e.what()) == "t.csv:1: the file is UTF-16 encoded; save it as UTF-8 or ASCII");
}

TEST_CASE("csv: line numbers count comments, blank lines and CRLF lines") {
  const auto e = error_of("# a\r\n\r\n" + std::string("inclination_deg,toolface_deg,ax,ay,az\r\n") +
                          "1,2,3,4,5\r\n# b\r\n\r\n1,2,3,4,five\r\n");
  CHECK(std::string(e.what()) == "t.csv:7: column 'az': not a number: 'five'");
}

TEST_CASE("csv: a file is read and named in messages") {
  const std::string path = BALCAL_SOURCE_DIR "/tests/data/turntable_small.csv";
  const auto d = balcal::app::read_turntable_csv_file(path);
  CHECK(d.source == path);
  REQUIRE(d.comments.size() == 2);
  CHECK(d.comments[1] == " unit: V (5 V/g)");
  REQUIRE(d.positions.size() == 2);
  CHECK(d.row_count == 4);
  CHECK(d.positions[0].toolface_deg == 45.0);
  CHECK(d.positions[0].reading_count == 2);
  CHECK(d.positions[0].mean_reading.x() == Approx(0.30813).epsilon(1e-14));
  CHECK(d.positions[0].mean_reading.z() == Approx(4.98094).epsilon(1e-14));
  CHECK(d.positions[1].first_line == 6);
  CHECK(d.positions[1].mean_reading.y() == Approx(0.30816).epsilon(1e-14));

  const std::string missing = BALCAL_SOURCE_DIR "/tests/data/no_such_file.csv";
  try {
    (void)balcal::app::read_turntable_csv_file(missing);
    FAIL("no InputError");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()) ==
          missing + ": cannot open the file for reading: No such file or directory");
  }
}

namespace {

/// A stream of generated turntable rows, produced one line at a time: the text of the whole file
/// never exists in memory.
class GeneratedRows : public std::streambuf {
 public:
  explicit GeneratedRows(long rows) : rows_(rows) {}

 protected:
  int_type underflow() override {
    if (gptr() < egptr()) return traits_type::to_int_type(*gptr());
    if (next_ > rows_) return traits_type::eof();
    if (next_ == 0) {
      line_ = "inclination_deg,toolface_deg,ax,ay,az\r\n";
    } else {
      // 5 inclinations × 73 toolfaces (0..360 in 5° steps) = 365 positions, cycled.
      static constexpr const char* kIncl[] = {"5.004", "3.006", "1.998", "1.206", "0.612"};
      const long k = (next_ - 1) % 365;
      line_ = std::string(kIncl[k / 73]) + "," + std::to_string(5 * (k % 73)) + "," +
              std::to_string(next_ % 7) + ",0.25,-" + std::to_string(next_ % 3) + "\r\n";
    }
    ++next_;
    setg(line_.data(), line_.data(), line_.data() + line_.size());
    return traits_type::to_int_type(*gptr());
  }

 private:
  long rows_;
  long next_ = 0;  // 0: the header; then data rows 1..rows_
  std::string line_;
};

}  // namespace

TEST_CASE("csv: a generated stream of 100000 rows is read position by position") {
  constexpr long kRows = 100000;
  GeneratedRows buf(kRows);
  std::istream in(&buf);
  const auto d = read_turntable_csv(in, "generated");
  CHECK(d.row_count == kRows);
  REQUIRE(d.positions.size() == 365);
  long total = 0;
  for (const auto& p : d.positions) total += p.reading_count;
  CHECK(total == kRows);
  // 100000 = 273·365 + 355: the first 355 positions hold 274 rows, the last 10 hold 273.
  CHECK(d.positions[0].reading_count == 274);
  CHECK(d.positions[364].reading_count == 273);
  CHECK(d.positions[0].inclination_deg == 5.004);
  CHECK(d.positions[0].toolface_deg == 0.0);
  CHECK(d.positions[72].toolface_deg == 360.0);
  CHECK(d.positions[73].inclination_deg == 3.006);
  CHECK(d.positions[364].inclination_deg == 0.612);
  CHECK(d.positions[364].first_line == 366);
  CHECK(d.positions[0].mean_reading.y() == 0.25);
}

TEST_CASE("csv: parse_number gives std::from_chars' double for every plain decimal") {
  // parse_number reads plain decimals itself (Clinger's fast path) and hands everything else to
  // std::from_chars: both must give the same bits. Digits and decimals around the fast path's
  // limits (2^53, 19 digits, 22 decimals), signs, leading zeros.
  std::mt19937_64 rng(20261217);
  std::uniform_int_distribution<int> digit(0, 9);
  std::uniform_int_distribution<int> length(1, 24);
  long checked = 0;
  for (int i = 0; i < 200000; ++i) {
    std::string s = (i % 3 == 0) ? "-" : "";
    const int int_digits = length(rng) % 12;
    const int frac_digits = (i % 5 == 0) ? -1 : length(rng);  // -1: no point
    for (int k = 0; k < int_digits; ++k) s += static_cast<char>('0' + digit(rng));
    if (frac_digits >= 0) {
      s += '.';
      for (int k = 0; k < frac_digits; ++k) s += static_cast<char>('0' + digit(rng));
    }
    double want = 0;
    const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), want);
    double got = 0;
    const auto status = balcal::app::csv::parse_number(s, got);
    if (ec != std::errc() || ptr != s.data() + s.size()) {
      CHECK(status != balcal::app::csv::NumberStatus::ok);
      continue;
    }
    INFO(s);
    REQUIRE(status == balcal::app::csv::NumberStatus::ok);
    REQUIRE(std::bit_cast<std::uint64_t>(got) == std::bit_cast<std::uint64_t>(want));
    ++checked;
  }
  CHECK(checked > 150000);
  for (const char* s : {"9007199254740992", "9007199254740993", "0.1", "-0", "-0.0", "5.", ".5",
                        "-.5", "1234567890123456789", "12345678901234567890",
                        "0.0000000000000000000001", "0.00000000000000000000001"}) {
    INFO(s);
    const std::string_view text(s);
    double want = 0;
    REQUIRE(std::from_chars(text.data(), text.data() + text.size(), want).ec == std::errc());
    double got = 0;
    REQUIRE(balcal::app::csv::parse_number(text, got) == balcal::app::csv::NumberStatus::ok);
    CHECK(std::bit_cast<std::uint64_t>(got) == std::bit_cast<std::uint64_t>(want));
  }
}

TEST_CASE("csv: a file of many chunks reports its first bad row by line; means as read in order") {
  // 80000 rows (about 2.5 MB: more than one chunk of the parallel reader, csv_pieces.hpp), a
  // comment in the middle, then two bad rows: the first one is reported, with its line.
  std::string text = "# start\n" + kHeader;
  double sum = 0;
  for (int i = 0; i < 80000; ++i) {
    const double ax = 0.001 * (i % 1000) + 1.0 / 3.0;
    if (i % 4 == 0) sum += ax;
    text += fmt::format("{},{},{},0.5,5\n", 5.004, 90 * (i % 4), ax);
    if (i == 40000) text += "# middle\n";
  }
  const auto d = read(text);
  REQUIRE(d.positions.size() == 4);
  CHECK(d.row_count == 80000);
  CHECK(d.comments == std::vector<std::string>{" start", " middle"});
  CHECK(d.positions[0].mean_reading.x() == sum / 20000);  // the serial sum, bit for bit
  CHECK(d.positions[3].first_line == 6);
  CHECK(d.positions[0].max_line[0] == 3 + 996);  // the largest ax of position 0: row 996
  CHECK(std::string(error_of(text + "1,2,3,4,x\n1,2,3,y,5\n").what()) ==
        "t.csv:80004: column 'az': not a number: 'x'");
}

TEST_CASE("csv: the one-pass row parser gives parse_number's values or declines") {
  // Random rows of plain decimals (1 to 22 digits, signs, points, leading zeros), and rows with
  // what the fast path must decline (spaces, exponents, '+', empty fields, letters, NUL bytes):
  // whenever parse_plain_fields accepts a row, each value is bit for bit parse_number's; it
  // accepts every row whose fields are all plain decimals of at most 19 digits below 2^53.
  std::mt19937_64 rng(20261217);
  const std::string alphabet = "0123456789.-+e ,x";
  std::size_t accepted = 0;
  for (int trial = 0; trial < 200000; ++trial) {
    const int fields = 1 + static_cast<int>(rng() % 5);
    std::string line;
    bool plain = true;
    for (int f = 0; f < fields; ++f) {
      if (f > 0) line += ',';
      std::string field;
      if (rng() % 8 == 0) {  // arbitrary bytes from the alphabet
        const int n = static_cast<int>(rng() % 8);
        for (int i = 0; i < n; ++i) field += alphabet[rng() % alphabet.size()];
        if (rng() % 50 == 0) field += '\0';
      } else {
        if (rng() % 3 == 0) field += '-';
        const int whole = static_cast<int>(rng() % 12);
        const int frac = rng() % 4 == 0 ? -1 : static_cast<int>(rng() % 12);
        for (int i = 0; i < whole; ++i) field += static_cast<char>('0' + rng() % 10);
        if (frac >= 0) {
          field += '.';
          for (int i = 0; i < frac; ++i) field += static_cast<char>('0' + rng() % 10);
        }
      }
      double v = 0;
      const bool number =
          balcal::app::csv::parse_number(field, v) == balcal::app::csv::NumberStatus::ok;
      std::uint64_t digits = 0, w = 0;
      bool only_plain = !field.empty();
      for (std::size_t i = 0; i < field.size(); ++i) {
        const char c = field[i];
        if (c >= '0' && c <= '9') {
          ++digits;
          if (digits <= 19) w = 10 * w + static_cast<std::uint64_t>(c - '0');
        } else if (!(c == '-' && i == 0) && c != '.') {
          only_plain = false;
        }
      }
      plain = plain && number && only_plain && digits >= 1 && digits <= 19 &&
              w <= (std::uint64_t{1} << 53) && std::count(field.begin(), field.end(), '.') <= 1;
      line += field;
    }
    std::array<double, 5> got{};
    const bool ok = balcal::app::csv::parse_plain_fields(
        line, std::span(got.data(), static_cast<std::size_t>(fields)));
    // The same line found in a text (parse_plain_line): ending in LF, CR LF or the text's end,
    // followed by another line; accepted exactly when parse_plain_fields accepts it, with the
    // same values, returning the start of the next line.
    for (const std::string_view line_end : {"\n", "\r\n", ""}) {
      const std::string text = line + std::string(line_end) + (line_end.empty() ? "" : "9,9\n");
      std::array<double, 5> again{};
      const char* next = balcal::app::csv::parse_plain_line(
          text.data(), text.data() + text.size(),
          std::span(again.data(), static_cast<std::size_t>(fields)));
      INFO(line);
      REQUIRE((next != nullptr) == ok);
      if (!ok) continue;
      CHECK(next == text.data() + line.size() + line_end.size());
      CHECK(std::memcmp(again.data(), got.data(),
                        sizeof(double) * static_cast<std::size_t>(fields)) == 0);
    }
    // What split + parse_number make of the same line.
    std::vector<std::string_view> parts;
    balcal::app::csv::split(line, parts);
    if (ok) {
      ++accepted;
      REQUIRE(parts.size() == static_cast<std::size_t>(fields));
      for (int f = 0; f < fields; ++f) {
        double v = 0;
        REQUIRE(balcal::app::csv::parse_number(parts[static_cast<std::size_t>(f)], v) ==
                balcal::app::csv::NumberStatus::ok);
        CHECK(std::bit_cast<std::uint64_t>(v) ==
              std::bit_cast<std::uint64_t>(got[static_cast<std::size_t>(f)]));
      }
    } else {
      CHECK(!plain);
    }
  }
  CHECK(accepted > 50000);  // the generator makes mostly plain rows
}

TEST_CASE("csv: positions, sums, extremes and kept readings as the rows give them one by one") {
  // Random files read against a reference computed here row by row (docs/csv.md): rows at one
  // (I, T) in runs of any length, positions coming back later, one number in several texts
  // ("90", "90.0", "+90", "9e1": the one-pass parse and the field-by-field one), -0, comments,
  // blank lines and CR LF between rows, with and without a temperature_c column; the mean is the
  // serial sum over the count, bit for bit, the extremes at the first row holding them.
  std::mt19937_64 rng(17);
  const std::array<std::array<const char*, 4>, 3> inclinations{
      {{"90", "90.0", "+90", "9e1"},
       {"0.612", "0.6120", "0.612", ".612"},
       {"45", "45", "45.", "45"}}};
  const std::array<std::array<const char*, 4>, 2> toolfaces{
      {{"0", "-0", "0.0", "0"}, {"135", "135", "135.00", "135"}}};
  for (int trial = 0; trial < 40; ++trial) {
    const bool with_temperature = trial % 2 == 1;
    struct Expected {
      int count = 0;
      Eigen::Vector3d sum, min, max;
      std::array<long, 3> min_line{}, max_line{};
      long first_line = 0;
      std::vector<double> kept;
      double t_sum = 0, t_min = 0, t_max = 0;
      long t_min_line = 0, t_max_line = 0;
    };
    std::map<std::pair<int, int>, std::size_t> order;  // (I, T) → index of first appearance
    std::vector<Expected> expected;
    std::string text =
        with_temperature ? "inclination_deg,toolface_deg,ax,ay,az,temperature_c\n" : kHeader;
    long line = 1;
    const int runs = 1 + static_cast<int>(rng() % 400);
    for (int r = 0; r < runs; ++r) {
      const int i = static_cast<int>(rng() % 3), t = static_cast<int>(rng() % 2);
      const int length = 1 + static_cast<int>(rng() % (rng() % 2 ? 3 : 40));
      for (int k = 0; k < length; ++k) {
        if (rng() % 30 == 0) {
          text += rng() % 2 ? "# note\n" : "\n";
          ++line;
        }
        ++line;
        // Readings of few distinct values (ties at the extremes), -0 among them.
        std::array<double, 3> reading{};
        for (double& x : reading)
          x = (rng() % 7 == 0) ? -0.0 : 0.25 * static_cast<double>(static_cast<int>(rng() % 9) - 4);
        const double t_c = 20 + 0.5 * static_cast<double>(rng() % 5);
        text += fmt::format("{},{},{},{},{}", inclinations[i][rng() % 4], toolfaces[t][rng() % 4],
                            reading[0], reading[1], reading[2]);
        if (with_temperature) text += fmt::format(",{}", t_c);
        text += rng() % 5 == 0 ? "\r\n" : "\n";
        const auto [it, inserted] = order.try_emplace({i, t}, expected.size());
        if (inserted) expected.emplace_back();
        Expected& e = expected[it->second];
        const Eigen::Vector3d m(reading[0] == 0 ? 0.0 : reading[0],
                                reading[1] == 0 ? 0.0 : reading[1],
                                reading[2] == 0 ? 0.0 : reading[2]);
        if (e.count == 0) {
          e.sum = e.min = e.max = m;
          e.min_line.fill(line);
          e.max_line.fill(line);
          e.first_line = line;
          e.t_min = e.t_max = t_c;
          e.t_min_line = e.t_max_line = line;
        } else {
          e.sum += m;
          for (int a = 0; a < 3; ++a) {
            if (m[a] < e.min[a]) e.min[a] = m[a], e.min_line[static_cast<std::size_t>(a)] = line;
            if (m[a] > e.max[a]) e.max[a] = m[a], e.max_line[static_cast<std::size_t>(a)] = line;
          }
          if (t_c < e.t_min) e.t_min = t_c, e.t_min_line = line;
          if (t_c > e.t_max) e.t_max = t_c, e.t_max_line = line;
        }
        e.t_sum += t_c;
        if (e.kept.size() < 15) e.kept.insert(e.kept.end(), m.data(), m.data() + 3);
        ++e.count;
      }
    }
    INFO("trial " << trial);
    std::istringstream in(text);
    // With a split tolerance wider than the temperatures: the same positions, row by row.
    const auto d = trial % 4 == 3 ? read_turntable_csv(in, "t.csv", 100.0) : read(text);
    REQUIRE(d.positions.size() == expected.size());
    for (std::size_t k = 0; k < expected.size(); ++k) {
      const auto& p = d.positions[k];
      const Expected& e = expected[k];
      REQUIRE(p.reading_count == e.count);
      CHECK(p.first_line == e.first_line);
      for (int a = 0; a < 3; ++a) {
        CHECK(std::bit_cast<std::uint64_t>(p.mean_reading[a]) ==
              std::bit_cast<std::uint64_t>(e.sum[a] / e.count));
        CHECK(std::bit_cast<std::uint64_t>(p.min_reading[a]) ==
              std::bit_cast<std::uint64_t>(e.min[a]));
        CHECK(std::bit_cast<std::uint64_t>(p.max_reading[a]) ==
              std::bit_cast<std::uint64_t>(e.max[a]));
        CHECK(p.min_line[static_cast<std::size_t>(a)] == e.min_line[static_cast<std::size_t>(a)]);
        CHECK(p.max_line[static_cast<std::size_t>(a)] == e.max_line[static_cast<std::size_t>(a)]);
      }
      REQUIRE(p.kept_reading_count * 3 == static_cast<int>(e.kept.size()));
      CHECK(std::equal(e.kept.begin(), e.kept.end(), p.kept_readings.begin()));
      if (!with_temperature) {
        CHECK(p.temperature_count == 0);
        continue;
      }
      CHECK(p.temperature_count == e.count);
      CHECK(p.temperature_sum_c == e.t_sum);
      CHECK(p.min_temperature_c == e.t_min);
      CHECK(p.max_temperature_c == e.t_max);
      CHECK(p.min_temperature_line == e.t_min_line);
      CHECK(p.max_temperature_line == e.t_max_line);
    }
  }
}

TEST_CASE("csv: read_pieces hands every line to one piece and commits the pieces in file order") {
  // Many small chunks (the threads kept over the whole read), one chunk, and an empty stream,
  // on 1 to 4 threads: the committed pieces, joined in commit order, are the stream's bytes, and
  // every piece is whole lines.
  std::string text;
  for (int i = 0; i < 5000; ++i)
    text += fmt::format("{},{}\n", i, std::string(static_cast<std::size_t>(i % 37), 'x'));
  for (const std::size_t size : {text.size(), std::size_t{300}, std::size_t{0}}) {
    const std::string input = text.substr(0, size);
    for (unsigned threads = 1; threads <= 4; ++threads) {
      balcal::app::csv::PieceOptions options;
      options.threads = threads;
      options.piece_bytes = 64;
      options.pieces_per_chunk = 5;
      std::vector<std::string> slots(2 * options.pieces_per_chunk);
      std::vector<int> used(slots.size(), 0);
      std::string joined;
      std::size_t commits = 0;
      std::istringstream in(input);
      const bool ok = balcal::app::csv::read_pieces(
          in, options,
          [&](unsigned worker, std::size_t slot, std::string_view piece) {
            // Checked on the calling thread, at the commit (Catch's macros are not thread-safe).
            slots[slot] = std::string(piece) + (worker < threads ? "" : "!");
            ++used[slot];
          },
          [&](std::size_t first, std::size_t count) {
            ++commits;
            for (std::size_t k = first; k < first + count; ++k) {
              REQUIRE(used[k] == 1);
              used[k] = 0;
              REQUIRE(!slots[k].empty());
              CHECK(slots[k].find('!') == std::string::npos);  // a worker index out of range
              joined += slots[k];
              // Whole lines; only the stream's last line may lack its '\n'.
              if (joined.size() < input.size()) CHECK(slots[k].back() == '\n');
            }
          });
      INFO("bytes " << size << ", threads " << threads);
      CHECK(ok);
      CHECK(joined == input);
      CHECK(commits >= (size == text.size() ? 100u
                        : input.empty()     ? 0u
                                            : 1u));  // chunks of ~320 bytes
    }
  }
}
