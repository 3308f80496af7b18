// Calibration over temperature through the CLI (docs/calibration-file.md, docs/apply.md):
// calibrate -o of a file of several soak temperatures writes a version-2 file with its grid,
// apply corrects each row at its temperature_c (or --temperature), clamps outside the grid and
// says so, and a held-out session between the grid temperatures is corrected far better than by
// a calibration at one temperature.

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "calibration/calibration_file.hpp"
#include "cli_support.hpp"
#include "io/input_error.hpp"
#include "io/temperature_groups.hpp"
#include "io/turntable_csv.hpp"

using balcal::test::contains;
using balcal::test::read_file;
using balcal::test::run_balcal;
using balcal::test::write_file;

namespace {

std::vector<std::string> split_fields(const std::string& line) {
  std::vector<std::string> fields;
  std::stringstream ss(line);
  std::string f;
  while (std::getline(ss, f, ',')) fields.push_back(f);
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

/// `csv` without its '#' lines and without column `drop`.
std::string without_column(const std::string& csv, const std::string& drop) {
  std::istringstream in(csv);
  std::string line, out;
  long column = -1;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> f = split_fields(line);
    if (column < 0) {
      for (std::size_t i = 0; i < f.size(); ++i)
        if (f[i] == drop) column = static_cast<long>(i);
      REQUIRE(column >= 0);
    }
    f.erase(f.begin() + column);
    for (std::size_t i = 0; i < f.size(); ++i) out += (i ? "," : "") + f[i];
    out += '\n';
  }
  return out;
}

/// RMS of the toolface error, degrees, of apply's output with --keep inclination_deg,toolface_deg
/// (the reference) over the rows at 0.5° < I < 89° (the test sets; not TC's x-, y- and z-up).
double rms_toolface_error_deg(const std::string& output) {
  std::istringstream in(output);
  std::string line;
  std::getline(in, line);
  REQUIRE(line == "inclination_deg,toolface_deg,inclination_deg,toolface_deg,status");
  double sum = 0;
  long n = 0;
  while (std::getline(in, line)) {
    const std::vector<std::string> f = split_fields(line);
    REQUIRE(f.size() == 5);
    const double i_ref = std::stod(f[0]);
    if (!(i_ref > 0.5 && i_ref < 89) || f[4] != "ok") continue;
    double d = std::stod(f[3]) - std::stod(f[1]);
    d = std::remainder(d, 360.0);
    sum += d * d;
    ++n;
  }
  REQUIRE(n > 100);
  return std::sqrt(sum / static_cast<double>(n));
}

}  // namespace

TEST_CASE(
    "calibrate over temperature: the grid in a version-2 file, apply at each row's "
    "temperature, held out at 75 degC",
    "[temperature_calibration]") {
  const auto dir = balcal::test::temp_dir("temperature_calibration");
  const std::string cal = (dir / "cal.csv").string();
  const std::string cal25 = (dir / "cal25.csv").string();
  const std::string held = (dir / "held75.csv").string();
  const std::string tool = (dir / "tool.json").string();
  const std::string tool25 = (dir / "tool25.json").string();
  REQUIRE(run_balcal("simulate --seed 11 --temperatures 25,150 -o '" + cal + "'").exit_code == 0);
  REQUIRE(run_balcal("simulate --seed 11 --temperatures 25 -o '" + cal25 + "'").exit_code == 0);
  REQUIRE(run_balcal("simulate --seed 12 --temperatures 75 -o '" + held + "'").exit_code == 0);

  auto r = run_balcal("calibrate '" + cal + "' --method EABC -o '" + tool + "'");
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.err, Catch::Contains("temperature grid of 2 temperatures (positions grouped "
                                    "within 5 °C): 25 °C (rows 25 to 25 °C), 150 °C"));
  const std::string text = read_file(tool);
  CHECK_THAT(text, Catch::Contains("\"format_version\": 2,"));
  CHECK_THAT(text, Catch::Contains("\"temperature_grid_c\": [25, 150],"));
  const balcal::app::CalibrationFile file = balcal::app::parse_calibration_file(text, tool);
  REQUIRE(file.temperature_grid_c == std::vector<double>{25, 150});
  CHECK(file.temperature_tolerance_c == 5);
  // One session's sets at each temperature, the 25 degC ones first.
  REQUIRE(file.sets.size() % 2 == 0);
  const std::size_t per_temperature = file.sets.size() / 2;
  REQUIRE(per_temperature >= 2);
  for (std::size_t i = 0; i < file.sets.size(); ++i)
    CHECK(*file.sets[i].temperature_c == (i < per_temperature ? 25.0 : 150.0));
  const auto table = balcal::app::make_temperature_table(file, tool);
  CHECK(table->size() == 2);
  CHECK(table->row(0).size() == static_cast<int>(per_temperature));
  {
    // Writing what was read gives the same bytes.
    std::ostringstream again;
    balcal::app::write_calibration_file(again, file);
    CHECK(again.str() == text);
  }

  // One soak temperature: version 1, no grid, as a file without the column.
  r = run_balcal("calibrate '" + cal25 + "' --method EABC -o '" + tool25 + "'");
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(read_file(tool25), Catch::Contains("\"format_version\": 1,"));
  CHECK_THAT(read_file(tool25), !Catch::Contains("temperature_grid_c"));
  CHECK_THAT(read_file(tool25), !Catch::Contains("\"temperature_c\""));

  // Held out: another seed at 75 degC, between the grid temperatures.
  const std::string keep = " --keep inclination_deg,toolface_deg";
  r = run_balcal("apply '" + held + "' --cal '" + tool + "'" + keep);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.err, !Catch::Contains("outside the calibration's temperatures"));
  const double compensated = rms_toolface_error_deg(r.out);
  const std::string compensated_out = r.out;
  r = run_balcal("apply '" + held + "' --cal '" + tool25 + "'" + keep);
  REQUIRE(r.exit_code == 0);
  const double uncompensated = rms_toolface_error_deg(r.out);
  WARN("held-out 75 degC, EABC, RMS toolface error: " << compensated
                                                      << " deg with the 25/150 "
                                                         "degC grid, "
                                                      << uncompensated
                                                      << " deg calibrated at 25 degC only");
  CHECK(compensated < 0.5 * uncompensated);
  // --scalar float: the table rounded to float agrees with double far below the error.
  r = run_balcal("apply '" + held + "' --cal '" + tool + "' --scalar float" + keep);
  REQUIRE(r.exit_code == 0);
  CHECK(std::abs(rms_toolface_error_deg(r.out) - compensated) < 0.01);

  // The log without its temperature_c column: refused without --temperature (naming the log),
  // and with --temperature 75 the same output (the simulated log records exactly 75 degC).
  const std::string bare = (dir / "bare.csv").string();
  write_file(bare, without_column(read_file(held), "temperature_c"));
  r = run_balcal("apply '" + bare + "' --cal '" + tool + "'" + keep);
  CHECK(r.exit_code == 2);
  CHECK(r.out.empty());
  CHECK_THAT(r.err, Catch::Contains(bare + ":1: column 'temperature_c': the calibration has a "
                                           "temperature axis"));
  CHECK_THAT(r.err, Catch::Contains("log no temperature_c column: give the sensor temperature "
                                    "with --temperature C"));
  r = run_balcal("apply '" + bare + "' --cal '" + tool + "' --temperature 75" + keep);
  REQUIRE(r.exit_code == 0);
  CHECK(r.out == compensated_out);
  // Outside the grid: clamped to the end temperature, counted on stderr.
  r = run_balcal("apply '" + bare + "' --cal '" + tool + "' --temperature 200" + keep);
  REQUIRE(r.exit_code == 0);
  const long rows = static_cast<long>(std::count(r.out.begin(), r.out.end(), '\n')) - 1;
  CHECK_THAT(r.err, Catch::Contains(
                        "balcal: note: 0 rows below 25 °C and " + std::to_string(rows) +
                        " above 150 °C (outside the calibration's temperatures) were corrected "
                        "with the end temperature's matrices (clamped)"));
  // --temperature where it does not apply, or out of range.
  r = run_balcal("apply '" + held + "' --cal '" + tool + "' --temperature 75");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("column 'temperature_c': --temperature is for a log without "
                                    "a temperature_c column; this log has one"));
  r = run_balcal("apply '" + bare + "' --cal '" + tool25 + "' --temperature 75");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("--temperature: the calibration has no temperature axis"));
  r = run_balcal("apply '" + bare + "' --cal '" + tool + "' --temperature 400");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("--temperature"));

  // A newer version is refused; commands that use one temperature refuse the grid.
  const std::string newer = (dir / "newer.json").string();
  std::string v4 = text;
  v4.replace(v4.find("\"format_version\": 2"), 19, "\"format_version\": 4");
  write_file(newer, v4);
  r = run_balcal("apply '" + held + "' --cal '" + newer + "'");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("format version 4 is newer than this balcal"));
  r = run_balcal("stats '" + held + "' --cal '" + tool + "' --interpolation nearest");
  CHECK(r.exit_code == 2);
  CHECK(r.out.empty());
  CHECK_THAT(r.err, Catch::Contains("balcal: error: --interpolation: " + tool +
                                    " has a temperature grid: it is evaluated as its table over "
                                    "temperature and inclination (no --cal-inclination, "
                                    "--interpolation linear)"));
  r = run_balcal("apply '" + held + "' --cal '" + tool + "' --cal-inclination 1");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("has a temperature grid"));
  r = run_balcal("calibrate '" + cal + "' -o '" + tool + "' --temperature-tolerance 0.05");
  CHECK(r.exit_code == 2);
  std::filesystem::remove_all(dir);
}

TEST_CASE("calibration file version 2: grid refusals name the field", "[temperature_calibration]") {
  const auto dir = balcal::test::temp_dir("temperature_grid_refusals");
  const std::string cal = (dir / "cal.csv").string();
  const std::string tool = (dir / "tool.json").string();
  REQUIRE(run_balcal("simulate --seed 3 --temperatures 25,150 -o '" + cal + "'").exit_code == 0);
  REQUIRE(run_balcal("calibrate '" + cal + "' -o '" + tool + "'").exit_code == 0);
  const std::string good = read_file(tool);
  const auto refusal = [](const std::string& text) {
    try {
      (void)balcal::app::parse_calibration_file(text, "tool.json");
    } catch (const balcal::app::InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const auto replaced = [](std::string s, const std::string& from, const std::string& to) {
    const auto at = s.find(from);
    REQUIRE(at != std::string::npos);
    return s.replace(at, from.size(), to);
  };
  CHECK(refusal(good).empty());
  CHECK_THAT(refusal(replaced(good, "[25, 150]", "[150, 25]")),
             Catch::Contains("column 'temperature_grid_c': temperatures not strictly increasing"));
  CHECK_THAT(refusal(replaced(good, "[25, 150]", "[25]")),
             Catch::Contains("1 temperatures: expected 2 to 16"));
  CHECK_THAT(refusal(replaced(good, "[25, 150]", "[25, 100]")),
             Catch::Contains("150 °C is not a temperature of temperature_grid_c"));
  std::string all_hot = good;
  for (auto at = all_hot.find("\"temperature_c\": 25,"); at != std::string::npos;
       at = all_hot.find("\"temperature_c\": 25,"))
    all_hot.replace(at, 19, "\"temperature_c\": 150");
  CHECK_THAT(refusal(all_hot), Catch::Contains("column 'temperature_grid_c': no set at 25 °C"));

  // Version 3: the polynomial degree, a whole number 1 to 3 below the grid's count.
  const std::string version3 =
      replaced(replaced(good, "\"format_version\": 2", "\"format_version\": 3"),
               "\"temperature_tolerance_c\": 5,",
               "\"temperature_tolerance_c\": 5,\n  "
               "\"temperature_polynomial_degree\": 1,");
  CHECK(refusal(version3).empty());
  CHECK(balcal::app::parse_calibration_file(version3, "tool.json").temperature_polynomial_degree ==
        1);
  for (const std::string bad : {"2", "0", "1.5", "4"}) {
    CAPTURE(bad);
    CHECK_THAT(refusal(replaced(version3, "\"temperature_polynomial_degree\": 1",
                                "\"temperature_polynomial_degree\": " + bad)),
               Catch::Contains("column 'temperature_polynomial_degree': expected a whole number "
                               "from 1 to 3 and below the 2 grid temperatures, got " +
                               bad));
  }
  CHECK_THAT(refusal(replaced(version3, "\"temperature_polynomial_degree\": 1,", "")),
             Catch::Contains("temperature_polynomial_degree"));
  std::filesystem::remove_all(dir);
}

TEST_CASE(
    "temperature groups: rows at one (I, T) kept apart beyond the tolerance, positions "
    "grouped by gaps",
    "[temperature_calibration]") {
  const std::string csv =
      "inclination_deg,toolface_deg,ax,ay,az,temperature_c\n"
      "1,0,1,0,0,25\n"
      "1,0,3,0,0,27\n"   // within 5 degC of 25: the same position
      "1,0,5,0,0,150\n"  // another position at the same (I, T)
      "1,90,0,1,0,28\n"
      "1,90,0,2,0,151\n"
      "1,0,7,0,0,152\n";  // joins the 150 degC position
  std::istringstream in(csv);
  const auto d = balcal::app::read_turntable_csv(in, "t.csv", 5.0);
  REQUIRE(d.positions.size() == 4);
  CHECK(d.positions[0].reading_count == 2);
  CHECK(d.positions[0].mean_reading.x() == 2);
  CHECK(d.positions[0].mean_temperature_c == 26);
  CHECK(d.positions[1].reading_count == 2);
  CHECK(d.positions[1].mean_reading.x() == 6);
  CHECK(d.positions[1].mean_temperature_c == 151);
  std::istringstream again(csv);
  CHECK(balcal::app::read_turntable_csv(again, "t.csv").positions.size() == 2);  // no split

  const auto groups = balcal::app::group_by_temperature({d}, 5.0);
  REQUIRE(groups.size() == 2);
  CHECK(groups[0].temperature_c == 26.7);  // (25 + 27 + 28) / 3 rounded to 0.1 degC
  CHECK(groups[0].min_temperature_c == 25);
  CHECK(groups[0].max_temperature_c == 28);
  CHECK(groups[1].temperature_c == 151);
  REQUIRE(groups[1].parts.size() == 1);
  CHECK(groups[1].parts[0].positions.size() == 2);
  CHECK(groups[1].parts[0].row_count == 3);
  CHECK(groups[1].parts[0].positions[0].first_line == 4);  // file order kept
  // Some files with the column, some without: refused, naming the file without.
  std::istringstream plain("inclination_deg,toolface_deg,ax,ay,az\n1,0,1,0,0\n");
  const auto p = balcal::app::read_turntable_csv(plain, "plain.csv", 5.0);
  try {
    (void)balcal::app::group_by_temperature({d, p}, 5.0);
    FAIL("no refusal");
  } catch (const balcal::app::InputError& e) {
    CHECK_THAT(e.what(), Catch::Contains("plain.csv: column 'temperature_c': no temperature_c "
                                         "column, while t.csv has one"));
  }
  CHECK(balcal::app::group_by_temperature({p}, 5.0).empty());
}

namespace {

/// The header and the data lines of `csv` (no '#' line) whose `column` field is the number
/// `value`.
std::string rows_where(const std::string& csv, const std::string& column,
                       const std::string& value) {
  std::istringstream in(csv);
  std::string line, out;
  long at = -1;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> f = split_fields(line);
    if (at < 0) {
      for (std::size_t i = 0; i < f.size(); ++i)
        if (f[i] == column) at = static_cast<long>(i);
      REQUIRE(at >= 0);
      out += line + '\n';
      continue;
    }
    if (std::stod(f[static_cast<std::size_t>(at)]) == std::stod(value)) out += line + '\n';
  }
  return out;
}

/// Per row of a CSV with a header: field `key` → field `value`, for the rows whose `where`
/// field is `equals`.
std::vector<std::pair<std::string, std::string>> csv_pairs(const std::string& csv,
                                                           const std::string& where,
                                                           const std::string& equals,
                                                           const std::string& key,
                                                           const std::string& value) {
  std::istringstream in(csv);
  std::string line;
  std::vector<std::string> header;
  std::vector<std::pair<std::string, std::string>> out;
  const auto index = [&](const std::string& name) {
    const auto it = std::find(header.begin(), header.end(), name);
    REQUIRE(it != header.end());
    return static_cast<std::size_t>(it - header.begin());
  };
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (header.empty()) {
      header = split_fields(line);
      continue;
    }
    const std::vector<std::string> f = split_fields(line);
    REQUIRE(f.size() == header.size());
    if (f[index(where)] == equals) out.emplace_back(f[index(key)], f[index(value)]);
  }
  return out;
}

}  // namespace

TEST_CASE(
    "stats over temperature: the tables per temperature and inclination, the same figures as "
    "each temperature's rows alone, and sigma_T against temperature",
    "[temperature_calibration]") {
  const auto dir = balcal::test::temp_dir("temperature_stats");
  const std::string cal = (dir / "cal.csv").string();
  REQUIRE(run_balcal("simulate --seed 11 --temperatures 25,150 -o '" + cal + "'").exit_code == 0);
  const std::string methods = " --methods TC,ABC,EABC";

  auto r = run_balcal("stats '" + cal + "'" + methods + " --format csv");
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.err, Catch::Contains("balcal: note: data of 2 temperatures (positions grouped "
                                    "within 5 °C): 25 °C (rows 25 to 25 °C), 150 °C"));
  // Nothing averaged over temperature: no temperature-spread warning.
  CHECK_THAT(r.err, !Catch::Contains("more than 2 degC apart"));
  const std::string csv = r.out;
  REQUIRE(csv.rfind("method,temperature_c,inclination_deg,n,dI_aver,dI_pp,dT_aver,dT_pp,"
                    "sigma_I,sigma_T\n",
                    0) == 0);
  // Each temperature's rows are the report of that temperature's rows alone, digit for digit.
  for (const std::string t : {"25", "150"}) {
    const std::string alone = (dir / ("alone" + t + ".csv")).string();
    write_file(alone, rows_where(read_file(cal), "temperature_c", t));
    const auto a = run_balcal("stats '" + alone + "'" + methods + " --format csv");
    REQUIRE(a.exit_code == 0);
    std::string expected;
    std::istringstream in(a.out);
    std::string line;
    std::getline(in, line);  // the header
    while (std::getline(in, line)) {
      const auto comma = line.find(',');
      expected += line.substr(0, comma) + "," + t + line.substr(comma) + '\n';
    }
    std::string got;
    std::istringstream all(csv);
    std::getline(all, line);
    while (std::getline(all, line))
      if (split_fields(line)[1] == t) got += line + '\n';
    CHECK(got == expected);
    CHECK(std::count(got.begin(), got.end(), '\n') == 15);  // 3 methods x 5 sets
  }
  // The figures measured: EABC's sigma_T at 5.004 deg, 25 and 150 degC.
  const auto eabc = csv_pairs(csv, "method", "EABC", "temperature_c", "sigma_T");
  REQUIRE(eabc.size() == 10);
  const double sigma25 = std::stod(eabc.front().second);
  const double sigma150 = std::stod(eabc[5].second);
  CHECK(eabc[5].first == "150");
  WARN("EABC sigma_T at 5.004 deg, per temperature: " << sigma25 << " deg at 25 degC, " << sigma150
                                                      << " deg at 150 degC");
  CHECK(sigma25 == Approx(0.01293).margin(1e-5));

  // Text: every table headed by its temperature, the grid under the source.
  r = run_balcal("stats '" + cal + "'" + methods);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.out, Catch::Contains("Temperatures: 25 °C (rows 25 to 25 °C), 150 °C (rows 150 to "
                                    "150 °C)\n"));
  CHECK_THAT(r.out, Catch::Contains("Table: EABC at 150 °C — attitude errors, degrees (n = 73)"));
  CHECK_THAT(r.out, Catch::Contains("Comparison at 25 °C: ABC as % of TC"));
  CHECK(r.out.find("Table: TC at 25 °C") < r.out.find("Table: TC at 150 °C"));
  // JSON: the temperatures and each result's temperature_c.
  r = run_balcal("stats '" + cal + "'" + methods + " --format json");
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.out, Catch::Contains("\"temperatures\": ["));
  CHECK_THAT(r.out, Catch::Contains("\"method\": \"EABC\",\n      \"temperature_c\": 150,\n"));
  // The sets per temperature, not at the top level.
  CHECK_THAT(r.out, Catch::Contains("\n      \"set_inclinations_deg\": [5.004, 3.006, 1.998, "
                                    "1.206, 0.612]\n"));
  CHECK_THAT(r.out, !Catch::Contains("\n  \"set_inclinations_deg\""));

  // Plots: each temperature's, and sigma_T against temperature with the table's values.
  const std::string plots = (dir / "plots").string();
  r = run_balcal("stats '" + cal + "'" + methods + " --plot '" + plots + "'");
  REQUIRE(r.exit_code == 0);
  CHECK(std::filesystem::exists(dir / "plots" / "errors_EABC_25C.svg"));
  CHECK(std::filesystem::exists(dir / "plots" / "compare_sigma_T_150C.svg"));
  const std::string svg = read_file(dir / "plots" / "sigma_T_temperature.svg");
  CHECK_THAT(svg, Catch::Contains("Temperature (°C)"));
  CHECK_THAT(svg, Catch::Contains("σ<tspan"));  // σ_T (°) on the y axis
  const auto series = svg.find(R"(data-method="EABC" data-set="5.004")");
  REQUIRE(series != std::string::npos);
  CHECK(svg.find("data-temperature=\"25\" data-value=\"" + eabc.front().second + "\"", series) !=
        std::string::npos);
  CHECK(svg.find("data-temperature=\"150\" data-value=\"" + eabc[5].second + "\"", series) !=
        std::string::npos);

  // Standard input is grouped as a file is: the same report but for the source's name.
  for (const std::string format : {"text", "csv"}) {
    const auto from_file = run_balcal("stats '" + cal + "'" + methods + " --format " + format);
    const auto from_stdin = run_balcal("stats -" + methods + " --format " + format, cal);
    REQUIRE(from_stdin.exit_code == 0);
    std::string expected = from_file.out;
    if (format == "text") expected.replace(expected.find(cal), cal.size(), "stdin");
    CHECK(from_stdin.out == expected);
    CHECK_THAT(from_stdin.err, Catch::Contains("data of 2 temperatures"));
  }
  // calibrate records every source's SHA-256: standard input is refused there.
  r = run_balcal("calibrate - -o '" + (dir / "tool.json").string() + "'", cal);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("'-' (standard input) is not accepted here"));
  CHECK_FALSE(std::filesystem::exists(dir / "tool.json"));

  // One soak temperature: exactly the report of the file without its temperature column.
  const std::string one = (dir / "alone25.csv").string();
  const std::string bare = (dir / "bare25.csv").string();
  write_file(bare, without_column(read_file(one), "temperature_c"));
  for (const std::string format : {"csv", "json"}) {
    const auto with = run_balcal("stats '" + one + "'" + methods + " --format " + format);
    const auto without = run_balcal("stats '" + bare + "'" + methods + " --format " + format);
    REQUIRE(with.exit_code == 0);
    REQUIRE(without.exit_code == 0);
    std::string expected = without.out;
    if (format == "json") expected.replace(expected.find(bare), bare.size(), one);
    CHECK(with.out == expected);
    CHECK_THAT(with.err, !Catch::Contains("temperatures (positions grouped"));
  }
  r = run_balcal("stats '" + cal + "' --temperature-tolerance 0.01");
  CHECK(r.exit_code == 2);
  CHECK(r.out.empty());
  CHECK_THAT(r.err, Catch::Contains("--temperature-tolerance: at least 0.1 °C"));
  r = run_balcal("stats '" + cal + "' --temperature 100");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("--temperature: only with --cal tool.json"));
  std::filesystem::remove_all(dir);
}

TEST_CASE(
    "stats --cal with a temperature grid: held-out sessions between the grid temperatures, "
    "against a calibration at 25 degC only",
    "[temperature_calibration]") {
  const auto dir = balcal::test::temp_dir("temperature_stats_cal");
  const auto path = [&](const std::string& name) { return (dir / name).string(); };
  REQUIRE(
      run_balcal("simulate --seed 11 --temperatures 25,75,125,150 -o '" + path("cal4.csv") + "'")
          .exit_code == 0);
  REQUIRE(
      run_balcal("simulate --seed 11 --temperatures 25 -o '" + path("cal25.csv") + "'").exit_code ==
      0);
  REQUIRE(run_balcal("simulate --seed 12 --temperatures 50,100 -o '" + path("held.csv") + "'")
              .exit_code == 0);
  REQUIRE(run_balcal("calibrate '" + path("cal4.csv") + "' -o '" + path("tool4.json") + "'")
              .exit_code == 0);
  REQUIRE(run_balcal("calibrate '" + path("cal25.csv") + "' -o '" + path("tool25.json") + "'")
              .exit_code == 0);
  const std::string held = " '" + path("held.csv") + "'";

  auto grid = run_balcal("stats" + held + " --cal '" + path("tool4.json") + "' --format csv");
  REQUIRE(grid.exit_code == 0);
  CHECK_THAT(grid.err, Catch::Contains("balcal: note: session of 2 temperatures"));
  REQUIRE(grid.out.rfind("temperature_c,set_inclination_deg,points,", 0) == 0);
  CHECK_THAT(grid.out,
             Catch::Contains(",max_passes,clamped,temperature_below,temperature_above\n"));
  auto one = run_balcal("stats" + held + " --cal '" + path("tool25.json") + "' --format csv");
  REQUIRE(one.exit_code == 0);
  REQUIRE(one.out.rfind("temperature_c,set_inclination_deg,points,", 0) == 0);
  for (const std::string t : {"50", "100"}) {
    const auto g =
        csv_pairs(grid.out, "temperature_c", t, "set_inclination_deg", "held_out_std_dt_deg");
    const auto u =
        csv_pairs(one.out, "temperature_c", t, "set_inclination_deg", "held_out_std_dt_deg");
    REQUIRE(g.size() == 5);
    REQUIRE(u.size() == 5);
    for (std::size_t s = 0; s < g.size(); ++s) {
      CHECK(g[s].first == u[s].first);
      const double compensated = std::stod(g[s].second);
      const double uncompensated = std::stod(u[s].second);
      WARN("held out at " << t << " degC, I = " << g[s].first << " deg: EABC sigma_T "
                          << compensated << " deg with the 25/75/125/150 degC grid, "
                          << uncompensated << " deg calibrated at 25 degC only");
      // Between the grid points in temperature and inclination the grid keeps sigma_T within
      // a tenth of the one-temperature calibration's (measured: 1/10 to 1/33).
      CHECK(compensated < 0.1 * uncompensated);
    }
    // The readings lie inside the grid's temperatures.
    for (const auto& [below, above] :
         csv_pairs(grid.out, "temperature_c", t, "temperature_below", "temperature_above")) {
      CHECK(below == "0");
      CHECK(above == "0");
    }
  }
  // The figures measured at 100 degC, 5.004 and 0.612 deg.
  const auto g100 =
      csv_pairs(grid.out, "temperature_c", "100", "set_inclination_deg", "held_out_std_dt_deg");
  const auto u100 =
      csv_pairs(one.out, "temperature_c", "100", "set_inclination_deg", "held_out_std_dt_deg");
  CHECK(std::stod(g100.front().second) == Approx(0.0278).margin(1e-4));
  CHECK(std::stod(u100.front().second) == Approx(0.9079).margin(1e-4));
  CHECK(std::stod(g100.back().second) == Approx(0.2030).margin(1e-4));
  CHECK(std::stod(u100.back().second) == Approx(6.7034).margin(1e-4));

  // --plot: the held-out sigma_T against temperature, the csv's values.
  auto plot = run_balcal("stats" + held + " --cal '" + path("tool4.json") + "' --plot '" +
                         path("plots") + "'");
  REQUIRE(plot.exit_code == 0);
  const std::string svg = read_file(dir / "plots" / "sigma_T_temperature.svg");
  const auto series = svg.find(R"(data-method="EABC" data-set="0.612")");
  REQUIRE(series != std::string::npos);
  const auto g50 =
      csv_pairs(grid.out, "temperature_c", "50", "set_inclination_deg", "held_out_std_dt_deg");
  CHECK(svg.find("data-temperature=\"50\" data-value=\"" + g50.back().second + "\"", series) !=
        std::string::npos);
  CHECK(svg.find("data-temperature=\"100\" data-value=\"" + g100.back().second + "\"", series) !=
        std::string::npos);
  plot = run_balcal("stats --cal '" + path("tool25.json") + "' --plot '" + path("plots1") + "'");
  CHECK(plot.exit_code == 2);
  CHECK(plot.out.empty());
  CHECK_THAT(plot.err, Catch::Contains("--plot: with --cal tool.json only over temperature"));

  // Text: a table per session temperature.
  auto r = run_balcal("stats" + held + " --cal '" + path("tool4.json") + "'");
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.out, Catch::Contains("(EABC, rule sector, unit V, 20 sets, temperature grid 25, "
                                    "75, 125, 150 °C) on "));
  CHECK_THAT(r.out, Catch::Contains("Held out at 50 °C (rows 50 to 50 °C):\n\n| set I (°) |"));
  CHECK_THAT(r.out, Catch::Contains("Held out at 100 °C (rows 100 to 100 °C):"));

  // Hotter than the grid: clamped to 150 degC and said so; at a grid temperature the in-sample
  // figures are the file's at that temperature.
  REQUIRE(
      run_balcal("simulate --seed 12 --temperatures 175 -o '" + path("hot.csv") + "'").exit_code ==
      0);
  r = run_balcal("stats '" + path("hot.csv") + "' --cal '" + path("tool4.json") + "' --format csv");
  REQUIRE(r.exit_code == 0);
  long points = 0;
  for (const auto& [n, above] :
       csv_pairs(r.out, "temperature_c", "175", "points", "temperature_above")) {
    CHECK(n == above);
    points += std::stol(n);
  }
  CHECK(points == 365);
  r = run_balcal("stats '" + path("hot.csv") + "' --cal '" + path("tool4.json") + "'");
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.out, Catch::Contains("365 readings above 150 °C (the calibration's hottest "
                                    "temperature) used its matrices (clamped)."));
  r = run_balcal("stats '" + path("cal4.csv") + "' --cal '" + path("tool4.json") +
                 "' --format csv");
  REQUIRE(r.exit_code == 0);
  const auto in_sample =
      csv_pairs(r.out, "temperature_c", "75", "held_out_std_dt_deg", "in_sample_std_dt_deg");
  const auto per_temperature =
      run_balcal("stats '" + path("cal4.csv") + "' --methods EABC --format csv");
  REQUIRE(per_temperature.exit_code == 0);
  const auto eabc75 =
      csv_pairs(per_temperature.out, "temperature_c", "75", "inclination_deg", "sigma_T");
  REQUIRE(in_sample.size() == 5);
  REQUIRE(eabc75.size() == 5);
  for (std::size_t s = 0; s < in_sample.size(); ++s) {
    // The file's 75 degC sets, as stats computes them per temperature; the table (interpolated
    // at each reading's solved inclination) within 1 % of them on the same rows.
    CHECK(in_sample[s].second == eabc75[s].second);
    CHECK(std::stod(in_sample[s].first) == Approx(std::stod(in_sample[s].second)).epsilon(0.01));
  }

  // A session without the column: --temperature C, the same figures as the column's.
  REQUIRE(run_balcal("simulate --seed 12 --temperatures 100 -o '" + path("held100.csv") + "'")
              .exit_code == 0);
  write_file(path("bare100.csv"), without_column(read_file(path("held100.csv")), "temperature_c"));
  const auto with = run_balcal("stats '" + path("held100.csv") + "' --cal '" + path("tool4.json") +
                               "' --format csv");
  const auto without = run_balcal("stats '" + path("bare100.csv") + "' --cal '" +
                                  path("tool4.json") + "' --format csv --temperature 100");
  REQUIRE(with.exit_code == 0);
  REQUIRE(without.exit_code == 0);
  CHECK(with.out == without.out);
  r = run_balcal("stats '" + path("bare100.csv") + "' --cal '" + path("tool4.json") + "'");
  CHECK(r.exit_code == 2);
  CHECK(r.out.empty());
  CHECK_THAT(r.err, Catch::Contains("bare100.csv:1: column 'temperature_c': the calibration has "
                                    "a temperature axis and the session no temperature_c column: "
                                    "give the sensor temperature with --temperature C"));
  r = run_balcal("stats '" + path("held100.csv") + "' --cal '" + path("tool4.json") +
                 "' --temperature 100");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("--temperature: " + path("held100.csv") +
                                    " has a temperature_c column"));
  r = run_balcal("stats '" + path("bare100.csv") + "' --cal '" + path("tool25.json") +
                 "' --temperature 100");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("--temperature: " + path("tool25.json") +
                                    ": the calibration has no temperature axis"));
  std::filesystem::remove_all(dir);
}

TEST_CASE(
    "calibrate --temperature-fit: a polynomial over four soak temperatures reaches the "
    "isothermal sigma_T between them, where the piecewise-linear table does not; its refusals",
    "[temperature_calibration]") {
  const auto dir = balcal::test::temp_dir("temperature_fit");
  const auto path = [&](const std::string& name) { return (dir / name).string(); };
  // Four equally spaced soak temperatures over 25-150 degC, a held-out session of another seed
  // between them, and the isothermal reference: a calibration at the held-out temperatures
  // themselves (what a table tends to as its spacing shrinks).
  REQUIRE(run_balcal("simulate --seed 11 --temperatures 25,66.667,108.333,150 -o '" +
                     path("cal.csv") + "'")
              .exit_code == 0);
  REQUIRE(run_balcal("simulate --seed 12 --temperatures 45,87.5,130 -o '" + path("held.csv") + "'")
              .exit_code == 0);
  REQUIRE(run_balcal("simulate --seed 11 --temperatures 45,87.5,130 -o '" + path("iso.csv") + "'")
              .exit_code == 0);
  REQUIRE(
      run_balcal("calibrate '" + path("iso.csv") + "' -o '" + path("iso.json") + "'").exit_code ==
      0);
  for (const std::string fit : {"linear", "poly3"}) {
    const auto r = run_balcal("calibrate '" + path("cal.csv") + "' --temperature-fit " + fit +
                              " -o '" + path(fit + ".json") + "'");
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
  }
  CHECK_THAT(read_file(path("poly3.json")),
             Catch::Contains("\"format_version\": 3,") &&
                 Catch::Contains("\"temperature_polynomial_degree\": 3,"));
  CHECK_THAT(read_file(path("linear.json")), Catch::Contains("\"format_version\": 2,"));
  const auto sigma_t = [&](const std::string& tool) {
    const auto r =
        run_balcal("stats '" + path("held.csv") + "' --cal '" + path(tool) + "' --format csv");
    REQUIRE(r.exit_code == 0);
    return r.out;
  };
  const std::string linear = sigma_t("linear.json");
  const std::string cubic = sigma_t("poly3.json");
  const std::string isothermal = sigma_t("iso.json");
  double pooled_linear = 0;
  double pooled_cubic = 0;
  double pooled_isothermal = 0;
  for (const std::string t : {"45", "87.5", "130"}) {
    const auto column = [&](const std::string& csv) {
      double sum = 0;
      for (const auto& [set, value] :
           csv_pairs(csv, "temperature_c", t, "set_inclination_deg", "held_out_std_dt_deg"))
        sum += std::stod(value);
      return sum / 5;  // the five sets
    };
    const double l = column(linear);
    const double c = column(cubic);
    const double i = column(isothermal);
    WARN("held out at " << t << " degC, EABC sigma_T averaged over the five sets: " << l
                        << " deg piecewise linear, " << c << " deg cubic, " << i
                        << " deg isothermal");
    CHECK(c < l);
    pooled_linear += l / 3;
    pooled_cubic += c / 3;
    pooled_isothermal += i / 3;
  }
  // The isothermal reference is one noisy calibration per temperature, so the comparison is
  // pooled over the three. Measured: cubic 1.03 x isothermal, piecewise linear 1.38 x.
  WARN("pooled EABC sigma_T: " << pooled_linear << " deg piecewise linear, " << pooled_cubic
                               << " deg cubic, " << pooled_isothermal << " deg isothermal");
  CHECK(pooled_cubic < 0.85 * pooled_linear);
  CHECK(pooled_cubic < 1.1 * pooled_isothermal);
  CHECK(pooled_linear > 1.25 * pooled_isothermal);

  // Refusals: exit 2, nothing written.
  const auto refused = [&](const std::string& args, const std::string& message) {
    const auto r = run_balcal(args);
    CHECK(r.exit_code == 2);
    CHECK(r.out.empty());
    CHECK_THAT(r.err, Catch::Contains(message));
    CHECK_FALSE(std::filesystem::exists(path("out.json")));
  };
  const std::string cal = " '" + path("cal.csv") + "'";
  refused("calibrate" + cal + " --temperature-fit cubic -o '" + path("out.json") + "'",
          "--temperature-fit: expected linear, poly1, poly2 or poly3, got 'cubic'");
  REQUIRE(run_balcal("simulate --seed 11 --temperatures 25,150 -o '" + path("two.csv") + "'")
              .exit_code == 0);
  refused(
      "calibrate '" + path("two.csv") + "' --temperature-fit poly2 -o '" + path("out.json") + "'",
      "--temperature-fit: a polynomial of degree 2 needs at least 3 calibration "
      "temperatures, and the data has 2");
  refused("calibrate --temperature-fit poly1 -o '" + path("out.json") + "'",
          "--temperature-fit: a polynomial in temperature needs turntable data at two or more "
          "soak temperatures");
  refused("calibrate" + cal + " --temperature-fit poly1", "only with -o");
  std::filesystem::remove_all(dir);
}
