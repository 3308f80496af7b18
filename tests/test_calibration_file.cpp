// The calibration file (src/calibration/calibration_file.hpp) and SHA-256 (src/io/sha256.hpp): the
// standard test vectors, bit-exact round trips of every method's corrections, every refusal with
// its message, and through the CLI: calibrate -o, apply --cal tool.json, stats --cal tool.json.

#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "balcal/balcal.hpp"
#include "calibration/calibration_file.hpp"
#include "cli_support.hpp"
#include "io/dataset.hpp"
#include "io/input_error.hpp"
#include "io/sha256.hpp"
#include "io/turntable_csv.hpp"
#include "study/evaluate.hpp"

using balcal::app::CalibrationFile;
using balcal::app::InputError;
using balcal::app::Method;
using balcal::test::read_file;
using balcal::test::sample_path;
using balcal::test::temp_dir;
using balcal::test::write_file;

namespace {

bool same_bits(const balcal::Matrix3<double>& a, const balcal::Matrix3<double>& b) {
  for (int i = 0; i < 9; ++i) {
    if (!(a.data()[i] == b.data()[i]) || std::signbit(a.data()[i]) != std::signbit(b.data()[i]))
      return false;
  }
  return true;
}

balcal::app::Evaluation sample_evaluation(Method m) {
  balcal::app::DatasetOptions dopt;
  dopt.print_warnings = false;
  const balcal::app::Dataset d =
      balcal::app::build_dataset(balcal::app::read_turntable_csv_file(sample_path()), dopt);
  balcal::app::EvaluationOptions opt;
  opt.methods = {m};
  return balcal::app::evaluate(d, opt);
}

CalibrationFile sample_file(Method m) {
  balcal::app::CalibrationFileInfo info;
  info.unit = "V";
  info.serial = "T-042";
  info.created_utc = "2026-01-31T12:00:00Z";
  info.sources = {sample_path()};
  return balcal::app::make_calibration_file(sample_evaluation(m), m, info);
}

std::string text_of(const CalibrationFile& f) {
  std::ostringstream s;
  balcal::app::write_calibration_file(s, f);
  return s.str();
}

/// The message parse_calibration_file() throws for `text`, or "" when it accepts it.
std::string refusal(const std::string& text) {
  try {
    (void)balcal::app::parse_calibration_file(text, "tool.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::string replaced(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  REQUIRE(at != std::string::npos);
  return s.replace(at, from.size(), to);
}

}  // namespace

TEST_CASE("SHA-256: the FIPS 180-4 and NIST test vectors", "[calibration_file]") {
  using balcal::app::sha256_hex;
  CHECK(sha256_hex("") == "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  CHECK(sha256_hex("abc") == "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  CHECK(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq") ==
        "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  CHECK(
      sha256_hex("abcdefghbcdefghicdefghijdefghijkefghijklfghijklmghijklmnhijklmnoijklmnopjklmnopq"
                 "klmnopqrlmnopqrsmnopqrstnopqrstu") ==
      "cf5b16a778af8380036ce59e7b0492370b249b11e8f07a51afac45037afee9d1");
  const std::string million(1000000, 'a');
  CHECK(sha256_hex(million) == "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
  // Fed in pieces of every length around the 64-byte block and the 56-byte padding boundary.
  for (std::size_t split = 0; split <= 130; ++split) {
    const std::string msg(130, 'x');
    balcal::app::Sha256 h;
    h.update(msg.substr(0, split));
    h.update(msg.substr(split));
    CHECK(h.hex_digest() == sha256_hex(msg));
  }
  CHECK(sha256_hex(std::string(55, 'a')) ==
        "9f4390f8d30c2dd92ec9f095b65e2b9ae9b0a925a5258e241c9f1e910f734318");
  CHECK(sha256_hex(std::string(56, 'a')) ==
        "b35439a4ac6f0948b6d6f9e3c6af0f5f590ce20f1bde7090ef7970686ec6738a");
}

TEST_CASE("calibration file: every method's corrections read back bit for bit",
          "[calibration_file]") {
  for (const Method m : balcal::app::all_methods()) {
    INFO(balcal::app::method_name(m));
    const CalibrationFile f = sample_file(m);
    const std::string text = text_of(f);
    const CalibrationFile back = balcal::app::parse_calibration_file(text, "tool.json");
    CHECK(back.format_version == balcal::app::calibration_file_version_without_temperature);
    CHECK(back.method == balcal::app::method_name(m));
    CHECK(back.unit == "V");
    CHECK(back.serial == "T-042");
    CHECK(back.created_utc == "2026-01-31T12:00:00Z");
    REQUIRE(back.sources.size() == 1);
    CHECK(back.sources[0].sha256 == balcal::app::sha256_file_hex(sample_path()));
    REQUIRE(back.sets.size() == f.sets.size());
    for (std::size_t s = 0; s < f.sets.size(); ++s) {
      const auto& a = f.sets[s].correction;
      const auto& b = back.sets[s].correction;
      CHECK(back.sets[s].set_inclination_deg == f.sets[s].set_inclination_deg);
      CHECK(back.sets[s].calibration_inclination_deg == f.sets[s].calibration_inclination_deg);
      CHECK(a.rule() == b.rule());
      CHECK(same_bits(a.matrix(), b.matrix()));
      CHECK(a.condition() == b.condition());
      CHECK(a.sector_origin_deg() == b.sector_origin_deg());
      REQUIRE(a.group_count() == b.group_count());
      for (int g = 0; g < a.group_count(); ++g) {
        CHECK(same_bits(a.group_matrix(g), b.group_matrix(g)));
        CHECK(a.group_condition(g) == b.group_condition(g));
        CHECK(a.group_relative_det(g) == b.group_relative_det(g));
      }
      REQUIRE(back.sets[s].in_sample);
      CHECK(back.sets[s].in_sample->toolface_error_deg.std_dev ==
            f.sets[s].in_sample->toolface_error_deg.std_dev);
    }
    // Writing what was read gives the same bytes.
    CHECK(text_of(back) == text);
  }
}

TEST_CASE("calibration file: the table of a per-set file, and one entry for a shared calibration",
          "[calibration_file]") {
  const CalibrationFile f = sample_file(Method::EABC);
  const auto table = balcal::app::make_correction_table(f, "tool.json");
  REQUIRE(table->size() == 5);
  CHECK(table->inclination_deg(0) < table->inclination_deg(4));
  const CalibrationFile tc = sample_file(Method::TC);  // one calibration for every set
  CHECK(balcal::app::make_correction_table(tc, "tc.json")->size() == 1);
  CHECK(balcal::app::nearest_set(f, 1.0).calibration_inclination_deg == Approx(1.206).margin(0.01));
}

TEST_CASE("calibration file: refusals name the file, line and field", "[calibration_file]") {
  const std::string good = text_of(sample_file(Method::EABC));
  CHECK(refusal(good).empty());

  CHECK_THAT(refusal(replaced(good, "\"format_version\": 1", "\"format_version\": 4")),
             Catch::Contains("tool.json:3: column 'format_version': format version 4 is newer"));
  CHECK_THAT(refusal(replaced(good, "\"format_version\": 1", "\"format_version\": 0")),
             Catch::Contains("unknown format version 0"));
  CHECK_THAT(refusal(replaced(good, "\"format_version\": 1", "\"format_version\": 1.5")),
             Catch::Contains("unknown format version 1.5"));
  CHECK_THAT(refusal(replaced(good, "balcal-calibration", "imucal")),
             Catch::Contains("not a balcal calibration file"));
  CHECK_THAT(refusal("[1, 2]"), Catch::Contains("not a balcal calibration file"));
  CHECK_THAT(refusal(good.substr(0, good.size() / 2)), Catch::Contains("not valid JSON"));
  CHECK_THAT(refusal(replaced(good, "\"unit\": \"V\"", "\"unit\": 5")),
             Catch::Contains("column 'unit': expected a string, found a number"));
  CHECK_THAT(refusal(replaced(good, "\"serial\": \"T-042\",", "")),
             Catch::Contains("column 'serial': missing field"));

  // A matrix calibrate would not return: a zero row (singular), a non-number, the mean edited,
  // a group's stored condition number beyond the limit.
  const auto groups = good.find("\"groups\"");
  REQUIRE(groups != std::string::npos);
  /// The first row "[a, b, c]" of the first matrix after `from`: its '[' and ']'.
  const auto first_row = [&](std::size_t from) {
    const auto outer = good.find('[', good.find("\"matrix\"", from));
    const auto inner = good.find('[', outer + 1);
    return std::pair{inner, good.find(']', inner)};
  };
  const auto [g0, g1] = first_row(groups);
  std::string singular = good;
  singular.replace(g0, g1 - g0 + 1, "[0, 0, 0]");
  CHECK_THAT(refusal(singular),
             Catch::Contains(
                 "column 'sets[0].correction': the correction fails calibrate's checks: singular "
                 "group (group 1)"));
  std::string null_entry = good;
  null_entry.replace(g0 + 1, good.find(',', g0) - g0 - 1, "null");
  CHECK_THAT(
      refusal(null_entry),
      Catch::Contains("column 'sets[0].correction.groups[0].matrix': row 1, column 1: expected a "
                      "finite number"));
  const auto [m0, m1] = first_row(0);
  std::string edited_mean = good;
  edited_mean.replace(m0 + 1, good.find(',', m0) - m0 - 1, "0.5");
  CHECK_THAT(
      refusal(edited_mean),
      Catch::Contains(
          "column 'sets[0].correction.matrix': differs from the mean of the group matrices"));
  std::string ill = good;
  const auto cond = good.find("\"condition\": ", groups) + 13;
  ill.replace(cond, good.find(',', cond) - cond, "1e300");
  CHECK_THAT(refusal(ill),
             Catch::Contains("ill-conditioned group (group 1): condition number 1e+300"));

  // The unit the user declares for the log must be the file's.
  const CalibrationFile f = balcal::app::parse_calibration_file(good, "tool.json");
  CHECK_NOTHROW(balcal::app::require_unit(f, "tool.json", "V"));
  CHECK_THROWS_WITH(balcal::app::require_unit(f, "tool.json", "g"),
                    Catch::Contains("tool.json: column 'unit': the calibration is for readings in "
                                    "'V', the log is declared in 'g' (`unit`; default V): convert "
                                    "the log or give `unit` V"));
}

#ifdef BALCAL_CLI

TEST_CASE("CLI: calibrate -o tool.json, apply and stats --cal tool.json", "[calibration_file]") {
  const auto dir = temp_dir("calibration_file");
  const std::string tool = (dir / "tool.json").string();
  auto r = balcal::test::run_balcal("calibrate '" + sample_path() +
                                    "' --method EABC --serial T-042 -o '" + tool + "'");
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(r.out.empty());
  const CalibrationFile f = balcal::app::read_calibration_file(tool);
  CHECK(f.unit == "V");  // the default, stated in the file
  CHECK(f.serial == "T-042");
  CHECK(f.sets.size() == 5);

  // A log of the sample's lowest-set readings: apply through the table equals solve(table, M).
  const std::string log = (dir / "log.csv").string();
  const std::vector<balcal::Vector3<double>> m{
      {0.01, -0.02, 5.0}, {0.3, 0.1, 4.99}, {0.0, 0.2, 4.99}, {-0.12, 0.0, 5.0}};
  std::string text = "ax,ay,az\n";
  for (const auto& v : m) text += fmt::format("{:.17g},{:.17g},{:.17g}\n", v.x(), v.y(), v.z());
  write_file(log, text);
  r = balcal::test::run_balcal("apply '" + log + "' --cal '" + tool + "'");
  REQUIRE(r.exit_code == 0);
  const auto table = balcal::app::make_correction_table(f, tool);
  std::istringstream lines(r.out);
  std::string line;
  std::getline(lines, line);
  CHECK(line == "inclination_deg,toolface_deg,status");
  for (const auto& v : m) {
    REQUIRE(std::getline(lines, line));
    const balcal::TableAttitude<double> a = balcal::solve(*table, v);
    // The same operations compiled in another translation unit: the last bits may differ.
    std::vector<std::string> fields;
    std::stringstream ss(line);
    std::string field;
    while (std::getline(ss, field, ',')) fields.push_back(field);
    REQUIRE(fields.size() == 3);
    CHECK(std::stod(fields[0]) == Approx(a.inclination_deg).margin(1e-12));
    CHECK(std::stod(fields[1]) == Approx(a.toolface_deg).margin(1e-12));
    CHECK(fields[2] == "ok");
  }

  // Refusals: another unit, another method, a newer version; exit 2 and nothing on stdout.
  r = balcal::test::run_balcal("apply '" + log + "' --cal '" + tool + "' --unit g");
  CHECK(r.exit_code == 2);
  CHECK(r.out.empty());
  CHECK_THAT(r.err,
             Catch::Contains("the calibration is for readings in 'V', the log is declared "
                             "in 'g' (--unit; default V): convert the log or give --unit V"));
  r = balcal::test::run_balcal("apply '" + log + "' --cal '" + tool + "' --method LS");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("differs from the calibration file's method EABC"));
  const std::string newer = (dir / "newer.json").string();
  write_file(newer, replaced(read_file(tool), "\"format_version\": 1", "\"format_version\": 7"));
  r = balcal::test::run_balcal("apply '" + log + "' --cal '" + newer + "'");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("format version 7 is newer"));
  r = balcal::test::run_balcal("stats '" + sample_path() + "' --cal '" + newer + "'");
  CHECK(r.exit_code == 2);

  // --cal-inclination X with a file: the one set nearest X, as calibrate --cal-inclination X.
  r = balcal::test::run_balcal("apply '" + log + "' --cal '" + tool + "' --cal-inclination 1.2");
  REQUIRE(r.exit_code == 0);
  const auto& single = balcal::app::nearest_set(f, 1.2).correction;
  std::istringstream lines1(r.out);
  std::getline(lines1, line);
  for (const auto& v : m) {
    REQUIRE(std::getline(lines1, line));
    const auto a = balcal::solve_attitude_deg<double>(single.apply(v));
    // apply's batch solver agrees with the scalar path within 1e-12° (docs/batch.md).
    std::vector<std::string> fields;
    std::stringstream ss(line);
    std::string field;
    while (std::getline(ss, field, ',')) fields.push_back(field);
    REQUIRE(fields.size() == 3);
    CHECK(std::stod(fields[0]) == Approx(a.inclination_deg).margin(1e-11));
    CHECK(std::stod(fields[1]) == Approx(a.toolface_deg).margin(1e-11));
  }

  // stats on the session the file came from: held out equals in sample set by set.
  r = balcal::test::run_balcal("stats '" + sample_path() + "' --cal '" + tool + "' --format csv");
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  std::istringstream rows(r.out);
  std::getline(rows, line);
  CHECK(line.rfind("set_inclination_deg,points,", 0) == 0);
  int sets = 0;
  while (std::getline(rows, line)) {
    std::vector<std::string> fields;
    std::stringstream ss(line);
    std::string field;
    while (std::getline(ss, field, ',')) fields.push_back(field);
    REQUIRE(fields.size() == 12);
    // σ_T held out (field 8) near the in-sample σ_T (field 10): the table is interpolated at each
    // reading's solved inclination, a little off its set's (measured: within 0.5%).
    CHECK(std::stod(fields[7]) == Approx(std::stod(fields[9])).epsilon(0.02));
    ++sets;
  }
  CHECK(sets == 5);
  // With the one set at 1.206°, that set's held-out figures are its in-sample ones exactly.
  r = balcal::test::run_balcal("stats '" + sample_path() + "' --cal '" + tool +
                               "' --cal-inclination 1.206 --format csv");
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.out, Catch::Contains("\n1.206,"));
  std::istringstream rows1(r.out);
  while (std::getline(rows1, line)) {
    if (line.rfind("1.206,", 0) != 0) continue;
    std::vector<std::string> fields;
    std::stringstream ss(line);
    std::string field;
    while (std::getline(ss, field, ',')) fields.push_back(field);
    REQUIRE(fields.size() == 12);
    CHECK(fields[7] == fields[9]);
    CHECK(fields[4] == fields[8]);
  }
  std::filesystem::remove_all(dir);
}

#endif

#if defined(BALCAL_CLI) && defined(BALCAL_CXX) && defined(BALCAL_CC)

namespace {

/// A driver that reads "ax,ay,az" lines from argv[1] and prints "I,T,status" per line with 17
/// significant digits, calling the generated header's solve().
/// A driver of the generated header: reads "ax,ay,az" lines (with `temperature`
/// "ax,ay,az,temperature_c", solved at that temperature), prints "inclination,toolface,status"
/// (with `temperature` also the temperature range).
std::string driver(bool c, bool f32, bool temperature = false) {
  const std::string t = f32 ? "float" : "double";
  const std::string p = c ? "balcal_cal_" : "balcal_cal::";
  return fmt::format(
      R"(#include <stdio.h>
#include "{0}"
int main(int argc, char** argv) {{
  double x, y, z{3};
  FILE* f;
  if (argc < 2) return 1;
  f = fopen(argv[1], "r");
  if (!f) return 1;
  while (fscanf(f, {4}) == {5}) {{
    {1} m[3];
    {2}attitude a;
    m[0] = ({1})x;
    m[1] = ({1})y;
    m[2] = ({1})z;
    a = {2}solve(m{6});
    printf({7});
  }}
  fclose(f);
  return 0;
}}
)",
      c ? "gen.h" : "gen.hpp", t, p, temperature ? ", temperature" : "",
      temperature ? R"("%lf,%lf,%lf,%lf", &x, &y, &z, &temperature)"
                  : R"("%lf,%lf,%lf", &x, &y, &z)",
      temperature ? 4 : 3, temperature ? ", (" + t + ")temperature" : "",
      temperature
          ? R"("%.17g,%.17g,%d,%d\n", (double)a.inclination_deg, (double)a.toolface_deg, a.status, a.temperature_range)"
          : R"("%.17g,%.17g,%d\n", (double)a.inclination_deg, (double)a.toolface_deg, a.status)");
}

struct Parsed {
  double inclination = 0;
  double toolface = 0;
  std::string status;
};

std::vector<Parsed> parse_rows(const std::string& text, bool header) {
  std::vector<Parsed> rows;
  std::istringstream in(text);
  std::string line;
  if (header) std::getline(in, line);
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string field;
    while (std::getline(ss, field, ',')) f.push_back(field);
    while (f.size() < 3) f.emplace_back();
    Parsed p;
    p.inclination = f[0].empty() ? std::nan("") : std::stod(f[0]);
    p.toolface = f[1].empty() ? std::nan("") : std::stod(f[1]);
    p.status = f[2];
    rows.push_back(p);
  }
  return rows;
}

/// Compiles `source` (a driver of the generated header in `dir`) as C99 or C++17 with the
/// firmware's warnings as errors, runs it on `input` and returns its output.
std::string run_driver(const std::filesystem::path& dir, bool c, const std::string& source,
                       const std::string& input) {
  const std::string src = (dir / (c ? "main.c" : "main.cpp")).string();
  write_file(src, source);
  const std::string exe = (dir / "driver").string();
  const std::string compile =
      c ? std::string("'") + BALCAL_CC +
              "' -std=c99 -pedantic -O2 -Wall -Wextra -Werror "
              "-Wdouble-promotion -I'" +
              dir.string() + "' '" + src + "' -o '" + exe + "' -lm 2>'" +
              (dir / "cc.txt").string() + "'"
        : std::string("'") + BALCAL_CXX +
              "' -std=c++17 -O2 -fno-exceptions -fno-rtti -Wall -Wextra -Werror "
              "-Wdouble-promotion -Wno-unused-function -I'" +
              dir.string() + "' '" + src + "' -o '" + exe + "' 2>'" + (dir / "cc.txt").string() +
              "'";
  const int built = std::system(compile.c_str());
  INFO(read_file(dir / "cc.txt"));
  REQUIRE(built == 0);
  const std::string got_path = (dir / "got.txt").string();
  REQUIRE(std::system(("'" + exe + "' '" + input + "' >'" + got_path + "'").c_str()) == 0);
  return read_file(got_path);
}

struct Agreement {
  double worst_deg = 0;      ///< the largest difference in I or T, degrees
  std::size_t compared = 0;  ///< rows compared
};

/// Checks the header's rows `got` against apply's `want`: statuses equal, I (and T where ok)
/// within `tol_deg`; with `skip_edges` the rows where `on_edge` is true are left out. At least
/// half the rows must be compared.
Agreement compare_with_apply(const std::vector<Parsed>& got, const std::vector<Parsed>& want,
                             double tol_deg, bool skip_edges, const std::vector<bool>& on_edge) {
  const std::array<std::string, 4> names{"ok", "toolface_undefined", "zero_vector",
                                         "non_finite_input"};
  Agreement a;
  for (std::size_t i = 0; i < got.size(); ++i) {
    CAPTURE(i);
    if (skip_edges && on_edge[i]) continue;
    ++a.compared;
    REQUIRE(std::stoi(got[i].status) < 4);
    CHECK(names[static_cast<std::size_t>(std::stoi(got[i].status))] == want[i].status);
    if (want[i].status == "ok" || want[i].status == "toolface_undefined") {
      a.worst_deg = std::max(a.worst_deg, std::abs(got[i].inclination - want[i].inclination));
      CHECK(std::abs(got[i].inclination - want[i].inclination) <= tol_deg);
    }
    if (want[i].status == "ok") {
      const double dt = balcal::toolface_error_deg(got[i].toolface, want[i].toolface);
      a.worst_deg = std::max(a.worst_deg, std::abs(dt));
      CHECK(std::abs(dt) <= tol_deg);
    }
  }
  CHECK(a.compared >= got.size() / 2);
  return a;
}

}  // namespace

TEST_CASE("CLI: the firmware headers (C++ and C, double and float) compute what apply computes",
          "[calibration_file]") {
  const std::string method = GENERATE(as<std::string>{}, "EABC", "EABC-blend");
  CAPTURE(method);
  const auto dir = temp_dir("firmware_export");
  const std::string tool = (dir / "tool.json").string();
  auto r = balcal::test::run_balcal("calibrate '" + sample_path() + "' --method " + method +
                                    " --serial T-042 -o '" + tool + "'");
  REQUIRE(r.exit_code == 0);
  const CalibrationFile f = balcal::app::read_calibration_file(tool);
  const auto table = balcal::app::make_correction_table(f, tool);

  // Readings whose corrected toolface lies at and next to the quadrant boundaries, inside and at
  // the border of the blend's ±8° bands, at the sets' inclinations, between them and outside the
  // table; degenerate ones.
  const balcal::Matrix3<double> inverse = table->correction(0).matrix().inverse();
  std::string log = "ax,ay,az\n";
  std::string plain;
  // Readings whose corrected toolface is within float rounding of a quadrant edge: there the
  // sector rule's choice of quadrant is decided by rounding (float's matrices differ from
  // double's, and apply's float copy is recalibrated in float), so only the continuous rules
  // are compared at them in float.
  std::vector<bool> on_edge;
  const auto add = [&](const balcal::Vector3<double>& m, bool edge) {
    log += fmt::format("{:.17g},{:.17g},{:.17g}\n", m.x(), m.y(), m.z());
    plain += fmt::format("{:.17g},{:.17g},{:.17g}\n", m.x(), m.y(), m.z());
    on_edge.push_back(edge);
  };
  for (const double i : {0.3, 0.612, 0.9, 1.206, 1.6, 2.0, 2.5, 3.0, 4.0, 5.0, 7.0, 30.0}) {
    for (const double t : {0.0, 1e-7, 3.0, 44.0, 82.0, 86.5, 89.999, 90.0, 90.001, 97.9, 180.0,
                           184.0, 269.99, 270.0, 352.0, 359.9999}) {
      const double to_edge = std::abs(std::remainder(t, 90.0));
      add(inverse * balcal::gravity_vector_deg(i, t) * 5.0, to_edge < 1e-3);
    }
  }
  add({0, 0, 5}, false);
  add({0, 0, 0}, false);
  const std::string log_path = (dir / "log.csv").string();
  const std::string plain_path = (dir / "plain.csv").string();
  write_file(log_path, log);
  write_file(plain_path, plain);

  for (const bool c : {false, true}) {
    for (const bool f32 : {false, true}) {
      CAPTURE(c, f32);
      const std::string header = (dir / (c ? "gen.h" : "gen.hpp")).string();
      r = balcal::test::run_balcal("calibrate '" + sample_path() + "' --method " + method +
                                   " --serial T-042 --format " + (c ? "c" : "cpp") + " --scalar " +
                                   (f32 ? "float" : "double") + " -o '" + header + "'");
      INFO(r.err);
      REQUIRE(r.exit_code == 0);
      const std::string text = read_file(header);
      CHECK_THAT(text, Catch::Contains("Unit of the raw readings M = (ax, ay, az): V"));
      CHECK_THAT(text, Catch::Contains("sha256 " + f.sources[0].sha256));
      CHECK(text.find("Eigen") == std::string::npos);
      const std::string got_text = run_driver(dir, c, driver(c, f32), plain_path);
      r = balcal::test::run_balcal("apply '" + log_path + "' --cal '" + tool + "' --scalar " +
                                   (f32 ? "float" : "double"));
      REQUIRE(r.exit_code == 0);
      const std::vector<Parsed> want = parse_rows(r.out, true);
      const std::vector<Parsed> got = parse_rows(got_text, false);
      REQUIRE(got.size() == want.size());
      const auto [worst, compared] =
          compare_with_apply(got, want, f32 ? 1e-4 : 1e-9, f32 && method == "EABC", on_edge);
      WARN(method << " firmware " << (c ? "C" : "C++") << (f32 ? " float" : " double")
                  << ": worst difference from balcal apply " << worst << " deg over " << compared
                  << " readings");
    }
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE(
    "CLI: the firmware headers over temperature (C++ and C, double and float) compute what "
    "apply computes at grid and off-grid temperatures, piecewise linear and polynomial",
    "[calibration_file]") {
  // The polynomial fit: a quadratic over four temperatures (a least-squares fit, not through
  // them).
  const auto [method, fit] = GENERATE(table<std::string, std::string>(
      {{"EABC", "linear"}, {"EABC-blend", "linear"}, {"EABC", "poly2"}}));
  CAPTURE(method, fit);
  const bool polynomial = fit != "linear";
  const auto dir = temp_dir("firmware_export_temperature");
  const std::string cal = (dir / "cal.csv").string();
  const std::string tool = (dir / "tool.json").string();
  REQUIRE(balcal::test::run_balcal("simulate --seed 11 --temperatures " +
                                   std::string(polynomial ? "25,75,125,150" : "25,75,150") +
                                   " -o '" + cal + "'")
              .exit_code == 0);
  const std::string calibrate_options = " --method " + method + " --temperature-fit " + fit;
  auto r = balcal::test::run_balcal("calibrate '" + cal + "'" + calibrate_options + " -o '" + tool +
                                    "'");
  REQUIRE(r.exit_code == 0);
  const CalibrationFile f = balcal::app::read_calibration_file(tool);
  CHECK(f.format_version == (polynomial ? 3 : 2));
  const auto table = balcal::app::make_temperature_table(f, tool);
  REQUIRE(table->size() == (polynomial ? 4 : 3));
  CHECK(table->polynomial_degree() == (polynomial ? 2 : 0));

  // Readings at, between and outside the calibration inclinations, toolfaces at and beside the
  // quadrant edges, each at temperatures below the grid, at its temperatures, between them and
  // above it.
  const balcal::Matrix3<double> inverse = table->row(0).correction(0).matrix().inverse();
  const std::vector<double> temperatures{10, 25, 50, 75, 100, 149.9, 150, 175};
  std::string log = "ax,ay,az,temperature_c\n";
  std::string plain;
  std::vector<bool> on_edge;
  std::vector<double> row_temperature;
  for (const double tc : temperatures) {
    for (const double i : {0.3, 0.9, 1.206, 2.5, 5.0, 30.0}) {
      for (const double t : {0.0, 3.0, 44.0, 86.5, 90.0, 184.0, 270.0, 359.9999}) {
        const balcal::Vector3<double> m = inverse * balcal::gravity_vector_deg(i, t) * 5.0;
        const std::string row =
            fmt::format("{:.17g},{:.17g},{:.17g},{}\n", m.x(), m.y(), m.z(), tc);
        log += row;
        plain += row;
        on_edge.push_back(std::abs(std::remainder(t, 90.0)) < 1e-3);
        row_temperature.push_back(tc);
      }
    }
  }
  const std::string log_path = (dir / "log.csv").string();
  const std::string plain_path = (dir / "plain.csv").string();
  write_file(log_path, log);
  write_file(plain_path, plain);

  for (const bool c : {false, true}) {
    for (const bool f32 : {false, true}) {
      CAPTURE(c, f32);
      const std::string header = (dir / (c ? "gen.h" : "gen.hpp")).string();
      r = balcal::test::run_balcal("calibrate '" + cal + "'" + calibrate_options + " --format " +
                                   (c ? "c" : "cpp") + " --scalar " + (f32 ? "float" : "double") +
                                   " -o '" + header + "'");
      INFO(r.err);
      REQUIRE(r.exit_code == 0);
      const std::string text = read_file(header);
      CHECK_THAT(text,
                 Catch::Contains(polynomial ? "4 calibration temperatures (25, 75, 125, 150 degC)"
                                            : "3 calibration temperatures (25, 75, 150 degC)"));
      CHECK((text.find("temperature_hat[3][4]") != std::string::npos) == polynomial);
      CHECK(text.find("Eigen") == std::string::npos);
      const std::string got_text = run_driver(dir, c, driver(c, f32, true), plain_path);
      r = balcal::test::run_balcal("apply '" + log_path + "' --cal '" + tool + "' --scalar " +
                                   (f32 ? "float" : "double"));
      REQUIRE(r.exit_code == 0);
      const std::vector<Parsed> want = parse_rows(r.out, true);
      const std::vector<Parsed> got = parse_rows(got_text, false);
      REQUIRE(got.size() == want.size());
      REQUIRE(got.size() == row_temperature.size());
      // The temperature range of every row: clamped below 25 and above 150 degC.
      std::istringstream lines(got_text);
      std::string line;
      for (std::size_t i = 0; std::getline(lines, line); ++i) {
        const std::string range = line.substr(line.rfind(',') + 1);
        CHECK(range == (row_temperature[i] < 25 ? "1" : row_temperature[i] > 150 ? "2" : "0"));
      }
      const auto [worst, compared] =
          compare_with_apply(got, want, f32 ? 1e-4 : 1e-9, f32 && method == "EABC", on_edge);
      WARN(method << " firmware over temperature, " << fit << ", " << (c ? "C" : "C++")
                  << (f32 ? " float" : " double") << ": worst difference from balcal apply "
                  << worst << " deg over " << compared << " readings");
    }
  }
  std::filesystem::remove_all(dir);
}

#endif
