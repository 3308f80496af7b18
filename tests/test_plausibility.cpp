// The plausibility checks of docs/csv.md (issue 11): readings averaged into one position agree
// with the group's median (scale-safe: no squared magnitudes), every position's |reading| agrees
// with the whole data set's; the warnings reach stderr and every output format, --strict makes
// them exit 2; valid data (the sample, balcal simulate at several seeds) draws none.

#include <cmath>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "cli_support.hpp"
#include "io/dataset.hpp"
#include "io/turntable_csv.hpp"

namespace fs = std::filesystem;
using balcal::test::contains;
using balcal::test::read_file;
using balcal::test::run_balcal;
using balcal::test::sample_path;
using balcal::test::write_file;

namespace {

std::string q(const fs::path& p) { return balcal::test::quoted(p); }

/// The sample's lines with `edit` applied to each (it returns the new line).
template <class Edit>
std::string edited_sample(Edit edit) {
  std::istringstream in(read_file(sample_path()));
  std::string line;
  std::string out;
  long number = 0;
  while (std::getline(in, line)) out += edit(line, ++number) + "\n";
  return out;
}

/// Line number (1-based) of the first line of the sample starting with `prefix`.
long first_line_of(const std::string& prefix) {
  std::istringstream in(read_file(sample_path()));
  std::string line;
  long number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.starts_with(prefix)) return number;
  }
  return 0;
}

balcal::app::Dataset dataset_of(const std::vector<std::string>& texts) {
  std::vector<balcal::app::TurntableData> parts;
  for (std::size_t i = 0; i < texts.size(); ++i) {
    std::istringstream in(texts[i]);
    std::string name = "f";  // appends only: GCC 12's -Wrestrict misfires on "x" + std::string
    name.append(std::to_string(i + 1)).append(".csv");
    parts.push_back(balcal::app::read_turntable_csv(in, name));
  }
  balcal::app::DatasetOptions o;
  o.print_warnings = false;
  return balcal::app::build_dataset(std::move(parts), o);
}

const std::string kHeader = "inclination_deg,toolface_deg,ax,ay,az\n";

}  // namespace

TEST_CASE("valid data draws no warning: the sample and balcal simulate at several seeds") {
  CHECK(run_balcal("stats").err.empty());
  const fs::path dir = balcal::test::temp_dir("plausibility_valid");
  for (const int seed : {1, 2, 3, 7, 11, 42}) {
    INFO("seed " << seed);
    const fs::path f = dir / ("s" + std::to_string(seed) + ".csv");
    REQUIRE(run_balcal("simulate --seed " + std::to_string(seed) + " -o " + q(f)).exit_code == 0);
    const auto r =
        run_balcal("stats " + q(f) + " --methods TC,BC,ABC,EABC,EABC-blend,EABC-mean,LS");
    CHECK(r.exit_code == 0);
    CHECK(r.err.empty());
    CHECK(!contains(r.out, "Warning"));
  }
  // Ten times the sample's noise still draws none.
  const fs::path noisy = dir / "noisy.csv";
  REQUIRE(run_balcal("simulate --noise-uv-rms 1300 -o " + q(noisy)).exit_code == 0);
  CHECK(run_balcal("stats " + q(noisy)).err.empty());
  fs::remove_all(dir);
}

TEST_CASE("a row mislabelled into z-up is named with its file and line") {
  const fs::path dir = balcal::test::temp_dir("plausibility_zup");
  const long line = first_line_of("5.004,110,");
  REQUIRE(line > 0);
  for (const std::string& label : {std::string("0"), std::string("-0")}) {
    INFO("label " << label);
    // Only the first row of the position, as in the sed (one row per position there
    // when the sample had one reading per position; here the first of four).
    write_file(dir / "z.csv", edited_sample([&](const std::string& l, long n) {
                 return n == line ? label + l.substr(l.find(',', 0)) : l;
               }));
    const auto r = run_balcal("stats " + q(dir / "z.csv") + " --methods TC");
    CHECK(r.exit_code == 0);
    CHECK(contains(r.err, "balcal: warning: " + (dir / "z.csv").string() + ":" +
                              std::to_string(line) + ": column 'a"));
    CHECK(contains(r.err, "z-up rows"));
    CHECK(contains(r.err, "disagree"));
    const auto strict = run_balcal("stats " + q(dir / "z.csv") + " --methods TC --strict");
    CHECK(strict.exit_code == 2);
    CHECK(strict.out.empty());
    CHECK(contains(strict.err, "--strict: 1 plausibility warning"));
  }
  fs::remove_all(dir);
}

TEST_CASE("the warnings are in every output format of stats and calibrate") {
  const fs::path dir = balcal::test::temp_dir("plausibility_formats");
  const long line = first_line_of("5.004,110,");
  write_file(dir / "z.csv", edited_sample([&](const std::string& l, long n) {
               return n == line ? "0" + l.substr(l.find(',')) : l;
             }));
  const std::string where = ":" + std::to_string(line) + ": column '";
  const std::string f = q(dir / "z.csv");
  CHECK(contains(run_balcal("stats " + f).out, "\nWarning: " + (dir / "z.csv").string() + where));
  CHECK(contains(run_balcal("stats " + f + " --format md").out, "**Warning:** "));
  CHECK(contains(run_balcal("stats " + f + " --format csv").out, "# warning: "));
  const auto json = run_balcal("stats " + f + " --format json");
  CHECK(contains(json.out, "\"warnings\": ["));
  CHECK(contains(json.out, where));
  CHECK(contains(run_balcal("calibrate " + f).out, "Warning: "));
  CHECK(contains(run_balcal("calibrate " + f + " --format json").out, "\"warnings\": ["));
  CHECK(contains(run_balcal("calibrate " + f + " --format cpp").out, "// Warning: "));
  // Valid data: none of them.
  CHECK(!contains(run_balcal("stats --format json").out, "warnings"));
  CHECK(!contains(run_balcal("calibrate --format cpp").out, "Warning"));
  fs::remove_all(dir);
}

TEST_CASE("a spike beyond 1e154 is caught: no squared magnitude overflows") {
  const fs::path dir = balcal::test::temp_dir("plausibility_spike");
  const long line = first_line_of("1.206,45,");
  for (const std::string spike : {"1e150", "1e160", "1e300", "-1e300"}) {
    INFO(spike);
    write_file(dir / "s.csv", edited_sample([&](const std::string& l, long n) {
                 if (n != line) return l;
                 const std::size_t a = l.find(',', l.find(',') + 1);
                 return l.substr(0, a + 1) + spike + l.substr(l.find(',', a + 1));
               }));
    const auto r = run_balcal("stats " + q(dir / "s.csv"));
    CHECK(contains(r.err, "s.csv:" + std::to_string(line) +
                              ": column 'ax': the 4 rows at I = "
                              "1.206°, T = 45° disagree"));
  }
  fs::remove_all(dir);
}

TEST_CASE("a second file in another unit is caught, naming that file") {
  const fs::path dir = balcal::test::temp_dir("plausibility_unit");
  // The x-up rows of the sample, in g instead of volts (5 V/g).
  std::string xup_g = kHeader;
  std::istringstream in(read_file(sample_path()));
  std::string l;
  while (std::getline(in, l)) {
    if (!l.starts_with("90,0,")) continue;
    std::vector<double> v;
    std::stringstream fields(l);
    std::string f;
    while (std::getline(fields, f, ',')) v.push_back(std::stod(f));
    xup_g += "90,0," + std::to_string(v[2] / 5) + "," + std::to_string(v[3] / 5) + "," +
             std::to_string(v[4] / 5) + "\n";
  }
  write_file(dir / "xup_g.csv", xup_g);
  const auto r = run_balcal("stats " + q(sample_path()) + " " + q(dir / "xup_g.csv"));
  CHECK(r.exit_code == 0);
  CHECK(contains(r.err, (dir / "xup_g.csv").string() + ":2: the 4 rows at I = 90°, T = 0° have "
                                                       "|reading| 1.00"));
  CHECK(contains(r.err, "a file in another unit"));
  CHECK(contains(r.err, "in " + sample_path() + ", " + (dir / "xup_g.csv").string() + " disagree"));
  CHECK(run_balcal("stats " + q(sample_path()) + " " + q(dir / "xup_g.csv") + " --strict")
            .exit_code == 2);
  fs::remove_all(dir);
}

TEST_CASE("a dead axis is caught by |reading|") {
  // x-up with ax dead (reads 0): |reading| falls to about 0.3% of the others'.
  const auto ds = dataset_of({kHeader + "90,0,0,0.012,-0.005\n90,0,0,0.012,-0.005\n"
                                        "90,90,0.007,5.01,-0.009\n90,90,0.007,5.01,-0.009\n"
                                        "0,0,0.004,0.015,4.995\n0,0,0.004,0.015,4.995\n"
                                        "1,0,0.087,0,4.99\n1,0,0.087,0,4.99\n"});
  REQUIRE(ds.warnings.size() == 1);
  CHECK_THAT(ds.warnings[0], Catch::Matchers::StartsWith("f1.csv:2: the 2 rows at I = 90°, T = 0° "
                                                         "have |reading| 0.013"));
}

TEST_CASE("the checks are scale-free: consistent data in any unit draws no warning") {
  for (const double unit : {1e-200, 1e-6, 1.0, 1e6, 1e150, 1e200}) {
    INFO("unit " << unit);
    std::string text = kHeader;
    for (const auto& [i, t, x, y, z] :
         std::vector<std::array<double, 5>>{{90, 0, 1, 0.002, -0.001},
                                            {90, 90, 0.001, 1, -0.002},
                                            {0, 0, 0.001, 0.003, 1},
                                            {1, 0, 0.0175, 0.001, 0.9998},
                                            {1, 90, 0.001, 0.0175, 0.9998}}) {
      for (int r = 0; r < 3; ++r) {
        std::ostringstream row;
        row.precision(17);
        const double noise = 1 + 1e-5 * r;
        row << i << ',' << t << ',' << x * unit * noise << ',' << y * unit << ',' << z * unit
            << '\n';
        text += row.str();
      }
    }
    CHECK(dataset_of({text}).warnings.empty());
    // One reading 10% off in z is caught at every scale.
    std::ostringstream odd;
    odd.precision(17);
    odd << "1,0," << 0.0175 * unit << ',' << 0.001 * unit << ',' << 0.9 * unit << '\n';
    const auto ds = dataset_of({text + odd.str()});
    REQUIRE(ds.warnings.size() == 1);
    CHECK_THAT(ds.warnings[0], Catch::Matchers::StartsWith("f1.csv:17: column 'az': the 4 rows at "
                                                           "I = 1°, T = 0° disagree"));
  }
}

TEST_CASE("the median is robust: one wild reading cannot hide itself") {
  // With the mean as centre a huge reading moves the centre and the limit to itself; the median
  // of the kept readings does not move.
  const auto ds = dataset_of({kHeader + "1,0,0,0,5\n1,0,1e300,0,5\n1,0,0,0,5.00001\n"});
  REQUIRE(ds.warnings.size() == 1);
  CHECK_THAT(ds.warnings[0], Catch::Matchers::StartsWith("f1.csv:3: column 'ax'"));
  // Readings at both ends of the double range: named, and no "inf" in the message.
  const auto ends = dataset_of({kHeader + "1,0,1e308,0,5\n1,0,-1.7e308,0,5\n1,0,1e308,0,5\n"});
  REQUIRE(ends.warnings.size() == 1);
  CHECK_THAT(ends.warnings[0], Catch::Matchers::StartsWith("f1.csv:3: column 'ax'") &&
                                   Catch::Matchers::Contains("more than 1.8e308") &&
                                   !Catch::Matchers::Contains("inf"));
  // Rows at one (I, T) in two files are one group: the odd file's row is named.
  const auto two =
      dataset_of({kHeader + "1,0,0,0,5\n1,0,0,0,5\n1,0,0,0,5\n", kHeader + "1,0,0.3,0,5\n"});
  REQUIRE(two.warnings.size() == 1);
  CHECK_THAT(two.warnings[0], Catch::Matchers::StartsWith("f2.csv:2: column 'ax': the 4 rows at "
                                                          "I = 1°, T = 0° in f1.csv, f2.csv"));
}

TEST_CASE("rows of one position at different temperatures are named (check 3)") {
  const fs::path dir = balcal::test::temp_dir("plausibility_temperature");
  // One soaked session: its temperature column draws no warning; stats is as for any file.
  const fs::path one = dir / "one.csv";
  REQUIRE(run_balcal("simulate --temperatures 150 --sets-deg 1.2 -o " + q(one)).exit_code == 0);
  const auto r1 = run_balcal("stats " + q(one));
  CHECK(r1.exit_code == 0);
  CHECK(r1.err.empty());
  // Two sessions in one file, read as one data set (calibrate's text output): every position's
  // rows span 25 to 150 °C. stats keeps the temperatures apart (docs/output.md): no warning.
  const fs::path two = dir / "two.csv";
  REQUIRE(run_balcal("simulate --temperatures 25,150 --sets-deg 1.2 -o " + q(two)).exit_code == 0);
  const auto r2 = run_balcal("calibrate " + q(two));
  CHECK(r2.exit_code == 0);
  CHECK(contains(r2.err,
                 "column 'temperature_c': the 8 rows at I = 90°, T = 0° were recorded at "
                 "25 to 150 degC (lines "));
  CHECK(run_balcal("calibrate --strict " + q(two)).exit_code == 2);
  const auto apart = run_balcal("stats --strict " + q(two));
  CHECK(apart.exit_code == 0);
  CHECK(!contains(apart.err, "degC apart"));
  fs::remove_all(dir);

  // The line named is the later of the coldest and the hottest row; a spread of 2 °C is allowed.
  const std::string h = "inclination_deg,toolface_deg,ax,ay,az,temperature_c\n";
  const auto ok = dataset_of({h + "5,0,1,0,5,25\n5,0,1,0,5,27\n90,0,5,0,0,26\n"});
  CHECK(ok.warnings.empty());
  const auto bad = dataset_of({h + "5,0,1,0,5,25\n5,0,1,0,5,27.5\n90,0,5,0,0,26\n"});
  REQUIRE(bad.warnings.size() == 1);
  CHECK(contains(bad.warnings[0],
                 "f1.csv:3: column 'temperature_c': the 2 rows at I = 5°, T = 0° "
                 "were recorded at 25 to 27.5 degC (lines 2 and 3), more than 2 "
                 "degC apart"));
}
