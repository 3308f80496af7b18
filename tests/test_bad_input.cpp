// The bad-input corpus (tests/data/bad/cases.tsv): every file through `balcal stats`, with its
// exit code and message; on failure nothing may reach stdout. Also the rule for rows at one
// position whose readings conflict (src/io/dataset.cpp, docs/csv.md "Plausibility checks").

#include <algorithm>
#include <array>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <catch2/catch.hpp>

#include "cli_support.hpp"
#include "io/dataset.hpp"
#include "io/input_error.hpp"
#include "io/turntable_csv.hpp"

namespace {

struct Case {
  std::string file;
  int exit_code;
  std::string stream;
  std::string message;
};

std::vector<Case> read_cases(const std::string& dir) {
  std::ifstream in(dir + "/cases.tsv");
  std::vector<Case> cases;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::stringstream s(line);
    Case c;
    std::string code;
    std::getline(s, c.file, '\t');
    std::getline(s, code, '\t');
    std::getline(s, c.stream, '\t');
    std::getline(s, c.message);
    c.exit_code = std::stoi(code);
    cases.push_back(c);
  }
  return cases;
}

}  // namespace

TEST_CASE("every file of the bad-input corpus gives its exit code and message") {
  const std::string dir = std::string(BALCAL_SOURCE_DIR) + "/tests/data/bad";
  const std::vector<Case> cases = read_cases(dir);
  REQUIRE(cases.size() >= 20);
  for (const Case& c : cases) {
    INFO("case " << c.file);
    const auto r = balcal::test::run_balcal("stats '" + dir + "/" + c.file + "'");
    CHECK(r.exit_code == c.exit_code);
    if (c.stream == "stderr") {
      CHECK(r.out.empty());
      CHECK(r.err.find(c.message) != std::string::npos);
      CHECK(r.err.rfind("balcal: error: ", 0) == 0);
    } else if (c.stream == "warning") {
      CHECK(r.out.find("Table: ") != std::string::npos);
      CHECK(r.err.find(c.message) != std::string::npos);
      CHECK(r.err.rfind("balcal: warning: ", 0) == 0);
    } else {
      REQUIRE(c.stream == "stdout");
      CHECK(r.err.empty());
      CHECK(r.out.find(c.message) != std::string::npos);
    }
  }
}

namespace {

const std::string kHeader = "inclination_deg,toolface_deg,ax,ay,az\n";

balcal::app::Dataset dataset_of(const std::string& text, double max_spread = 0.01) {
  std::istringstream in(text);
  balcal::app::DatasetOptions options;
  options.max_reading_spread = max_spread;
  options.print_warnings = false;
  return balcal::app::build_dataset(balcal::app::read_turntable_csv(in, "t.csv"), options);
}

}  // namespace

TEST_CASE("conflicting readings: the reader keeps each axis' extremes and their lines") {
  std::istringstream in(kHeader + "1,0,0.5,-1,4\n1,0,0.25,-2,6\n2,0,1,1,1\n1,0,0.75,-2,3\n");
  const auto d = balcal::app::read_turntable_csv(in, "t.csv");
  REQUIRE(d.positions.size() == 2);
  const auto& p = d.positions[0];
  CHECK(p.min_reading == Eigen::Vector3d(0.25, -2, 3));
  CHECK(p.max_reading == Eigen::Vector3d(0.75, -1, 6));
  // The first row holding an extreme: -2 is on lines 3 and 5, line 3 is kept.
  CHECK(p.min_line == std::array<long, 3>{3, 3, 5});
  CHECK(p.max_line == std::array<long, 3>{5, 2, 3});
  CHECK(d.positions[1].min_reading == d.positions[1].max_reading);
  CHECK(d.positions[1].min_line == std::array<long, 3>{4, 4, 4});
}

TEST_CASE("conflicting readings: a row beyond 1% of |reading| from the median is a warning") {
  // Median reading (0, 0, 5): the limit is 0.05 from it in every axis.
  SECTION("within the limit, and exactly at it: no warning") {
    CHECK(dataset_of(kHeader + "1,0,0,0,4.99\n1,0,0,0,5.01\n").warnings.empty());
    CHECK(dataset_of(kHeader + "1,0,0.025,0,5\n1,0,-0.025,0,5\n").warnings.empty());
    CHECK(dataset_of(kHeader + "1,0,0,0,5\n").warnings.empty());  // one row: nothing to compare
  }
  SECTION("beyond it: one warning naming the worst axis and the odd row's line") {
    const auto ds = dataset_of(kHeader +
                               "1,45,0.001,0,5\n"
                               "1,45,0.002,0.03,5\n"
                               "1,45,0.08,0.001,5\n"  // the odd row out, in ax (0.079 > 0.05)
                               "1,45,0.001,-0.03,5\n");
    REQUIRE(ds.warnings.size() == 1);
    CHECK(ds.warnings[0] ==
          "t.csv:4: column 'ax': the 4 rows at I = 1°, T = 45° disagree: ax = 0.08 on line 4 is "
          "0.0785 from their median 0.0015, more than 1% of the median |reading| 5 of all rows; "
          "their mean is used, but rows this far apart usually mean a mislabelled "
          "position, a reading in another unit or a spike: check line 4");
    // The data is used as it is: the mean of all four rows.
    CHECK(ds.data.positions[0].mean_reading.x() == Approx(0.021));
  }
  SECTION("the odd row below the others is found too; every position is checked") {
    const auto ds = dataset_of(kHeader +
                               "90,0,5,0,0\n90,0,5,0,0\n90,0,5,0,0\n90,0,4.2,0,0\n"
                               "0,0,0,0,5\n0,0,0,0.3,5\n");
    REQUIRE(ds.warnings.size() == 2);
    CHECK_THAT(ds.warnings[0], Catch::Matchers::StartsWith("t.csv:5: column 'ax': the 4 rows at "
                                                           "I = 90°, T = 0° disagree"));
    CHECK_THAT(ds.warnings[1], Catch::Matchers::StartsWith("t.csv:7: column 'ay': the 2 z-up rows "
                                                           "(I within 0.05° of 0°"));
  }
  SECTION("the fraction is an option") {
    const std::string text = kHeader + "1,0,0,0,4.8\n1,0,0,0,5.2\n";  // 4% of 5 from 5
    CHECK(dataset_of(text).warnings.size() == 1);
    CHECK(dataset_of(text, 0.05).warnings.empty());
    CHECK(dataset_of(text, 0.0).warnings.size() == 1);
    CHECK_THROWS_AS(dataset_of(text, -0.01), balcal::app::InputError);
  }
  SECTION("positions made by hand (no extremes recorded) never warn") {
    balcal::app::TurntableData data;
    data.source = "mem";
    balcal::app::TurntablePosition p;
    p.inclination_deg = 1;
    p.mean_reading = Eigen::Vector3d(0, 0, 1);
    p.reading_count = 4;
    data.positions.push_back(p);
    balcal::app::DatasetOptions o;
    o.print_warnings = false;
    CHECK(balcal::app::build_dataset(data, o).warnings.empty());
  }
}

TEST_CASE("conflicting readings: balcal stats prints the warning, then the report") {
  const std::string dir = std::string(BALCAL_SOURCE_DIR) + "/tests/data/bad";
  const auto r = balcal::test::run_balcal("stats '" + dir + "/duplicate_conflicting.csv'");
  CHECK(r.exit_code == 0);
  // One line on stderr: one position conflicts.
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  CHECK(r.out.find("Table: TC") != std::string::npos);
  // The sample without the mislabelled row gives no warning (utf8_bom.csv is that file).
  const auto clean = balcal::test::run_balcal("stats '" + dir + "/utf8_bom.csv'");
  CHECK(clean.exit_code == 0);
  CHECK(clean.err.empty());
}

TEST_CASE("design --temperature-*: bad input is exit 2 with the option named, stdout empty") {
  for (const auto& [args, option] : std::vector<std::pair<std::string, std::string>>{
           {"--temperature-range 150:25", "--temperature-range"},
           {"--temperature-range 25-150", "--temperature-range"},
           {"--temperature-range 25:150 --temperature-grids 1,2", "--temperature-grids"},
           {"--temperature-range 25:150 --temperature-step 0", "--temperature-step"},
           {"--temperature-range 25:150 --temperature-tolerance x", "--temperature-tolerance"},
           {"--temperature-grids 2,3", "--temperature-range"},
           {"--temperature-plot t.svg", "--temperature-range"},
           {"--temperature-fit poly3", "--temperature-range"},
           {"--temperature-range 25:150 --temperature-fit cubic", "--temperature-fit"},
           {"--temperature-range 25:150 --plot same.svg --temperature-plot same.svg",
            "--temperature-plot"}}) {
    const auto r = balcal::test::run_balcal("design --trials 0 " + args);
    INFO(args << ": " << r.err);
    CHECK(r.exit_code == 2);
    CHECK(r.out.empty());
    CHECK(r.err.find(option) != std::string::npos);
  }
}

TEST_CASE(
    "design options: lists and ranges rounded to 1e-9, protocols, choices; a bad one is "
    "exit 2 naming the option") {
  const auto json = [](const std::string& args) {
    const auto r =
        balcal::test::run_balcal("design --trials 0 --methods ABC --format json " + args);
    INFO(args << ": " << r.err);
    CHECK(r.exit_code == 0);
    return r.out;
  };
  using balcal::test::contains;
  CHECK(contains(json("--inclinations 0.5:5:0.5"),
                 R"("inclinations_deg": [0.5, 1, 1.5, 2, 2.5, 3, 3.5, 4, 4.5, 5])"));
  // 1 + 2 × 0.1 is 1.2000000000000002: rounded to 1e-9°, 1.2.
  CHECK(contains(
      json("--inclinations '0.612, 1:2:0.1'"),
      R"("inclinations_deg": [0.612, 1, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1.7, 1.8, 1.9, 2])"));
  CHECK(contains(json("--inclinations 1 --ic per-set,1.206"),
                 R"("protocols": ["per-set", "1.206"])"));
  const std::string temperature = json(
      "--inclinations 1 --temperature-range ' 0 : 175 ' --temperature-step 25 --temperature-grids "
      "4,2:3:1,4");
  CHECK(contains(temperature, R"("low_c": 0,)"));
  CHECK(contains(temperature, R"("high_c": 175,)"));
  CHECK(contains(temperature, R"("grid_counts": [2, 3, 4])"));
  for (const auto& [args, option] : std::vector<std::pair<std::string, std::string>>{
           {"--inclinations a", "--inclinations: 'a' is not a number"},
           {"--inclinations +1", "--inclinations: '+1' is not a number"},
           {"--inclinations 1,,2", "--inclinations: empty item"},
           {"--inclinations 1:2", "--inclinations"},
           {"--inclinations 1:2:0", "--inclinations"},
           {"--inclinations 2:1:0.5", "--inclinations"},
           {"--inclinations 1:2:3:4", "--inclinations"},
           {"--inclinations 0:1000:0.5", "--inclinations"},
           {"--inclinations 1e400", "--inclinations"},
           {"--inclinations 200", "--inclinations: inclination 200° is outside (0°, 180°)"},
           {"--inclinations 1,1", "--inclinations: inclination 1° given twice"},
           {"--ic perset", "--ic: expected 'per-set' or a calibration inclination"},
           {"--ic 1,1", "--ic: calibration protocol '1.000' given twice"},
           {"--ic per-set,", "--ic: empty item"},
           {"--temperature-range 25", "--temperature-range"},
           {"--temperature-range 25:hot", "--temperature-range: 'hot' is not a number"},
           {"--temperature-range 25:150 --temperature-grids 2.5", "--temperature-grids"},
           {"--temperature-range 25:150 --temperature-grids 2,20", "--temperature-grids"},
           {"--temperature-range 25:150 --single-temperature +25", "--single-temperature"},
           {"--normals box-muller", "--normals: expected 'polar' or 'ziggurat', got 'box-muller'"},
           {"--trig fast", "--trig: expected 'polynomial' or 'libm', got 'fast'"}}) {
    const auto r = balcal::test::run_balcal("design --trials 0 " + args);
    INFO(args << ": " << r.err);
    CHECK(r.exit_code == 2);
    CHECK(r.out.empty());
    CHECK(contains(r.err, option));
  }
}

TEST_CASE("a choice is named in any case; a format's other names are accepted, not listed") {
  const auto out = [](const std::string& args) {
    const auto r = balcal::test::run_balcal(args);
    INFO(args << ": " << r.err);
    CHECK(r.exit_code == 0);
    return r.out;
  };
  // The firmware header's creation time (to the second) is left out of the comparison.
  const auto undated = [](std::string text) {
    const std::size_t at = text.find("; created ");
    if (at != std::string::npos) text.erase(at, text.find('\n', at) - at);
    return text;
  };
  CHECK(out("stats --methods ABC --format MarkDown") == out("stats --methods ABC --format md"));
  const std::string hpp = out("calibrate --format HPP");
  CHECK(balcal::test::contains(hpp, "; created "));
  CHECK(undated(hpp) == undated(out("calibrate --format cpp")));
}

TEST_CASE("a bad setting found by src/ is named by its option, or by the model file's key") {
  const std::string sample = std::string(BALCAL_SOURCE_DIR) + "/data/sample_turntable.csv";
  const auto dir = balcal::test::temp_dir("setting_options");
  const std::string tool = (dir / "tool.json").string();
  REQUIRE(balcal::test::run_balcal("calibrate '" + sample + "' --method EABC -o '" + tool + "'")
              .exit_code == 0);
  const std::string log = (dir / "log.csv").string();
  const std::string model = (dir / "model.txt").string();
  const std::string not_dir = (dir / "not_a_directory").string();
  std::ofstream(log) << "ax,ay,az\n0.1,0.2,0.9\n";
  std::ofstream(model) << "sets_deg = 3,0\n";
  std::ofstream(not_dir) << "x\n";
  for (const auto& [args, message] : std::vector<std::pair<std::string, std::string>>{
           {"stats --baseline LS --methods TC,ABC",
            "--baseline: method LS is not among the evaluated methods (TC, ABC)"},
           {"stats '" + sample + "' --cal '" + tool + "' --format json",
            "--format: json is not offered with a calibration file as --cal (text, md and csv "
            "are)"},
           {"stats '" + sample + "' --cal '" + tool + "' --temperature 30",
            "--temperature: " + tool + ": the calibration has no temperature axis"},
           {"stats '" + sample + "' --cal '" + tool + "' --unit g",
            tool + ": column 'unit': the calibration is for readings in 'V', the log is declared "
                   "in 'g' (--unit; default V): convert the log or give --unit V"},
           {"stats --plot '" + not_dir + "'",
            not_dir + ": --plot takes a directory, and this is not one"},
           {"stats --format xml", "--format: expected 'text', 'md', 'csv' or 'json', got 'xml'"},
           {"apply '" + log + "' --cal '" + tool + "' --keep depth",
            log + ":1: column 'depth': --keep names a column the header does not have (the header "
                  "has 'ax', 'ay', 'az')"},
           {"apply '" + log + "' --cal '" + tool + "' --temperature 30",
            log + ":1: column 'temperature_c': --temperature: the calibration has no temperature "
                  "axis"},
           {"calibrate --format c --name 1x", "--name: '1x' is not a C identifier"},
           {"calibrate --format yaml",
            "--format: expected 'text', 'json', 'cpp', 'c' or 'cpp-data', got 'yaml'"},
           {"design --trials 0 --format XML",
            "--format: expected 'text', 'md', 'csv' or 'json', got 'XML'"},
           {"design --trials 0 --model '" + model + "'",
            model + ": column 'sets_deg': inclination 0° is outside (0°, 180°)"},
           {"design --trials 0 --model '" + model + "' --inclinations 3,3",
            "--inclinations: inclination 3° given twice"}}) {
    const auto r = balcal::test::run_balcal(args);
    INFO(args << ": " << r.err);
    CHECK(r.exit_code == 2);
    CHECK(r.out.empty());
    CHECK(balcal::test::contains(r.err, "balcal: error: " + message));
  }
  std::filesystem::remove_all(dir);
}
