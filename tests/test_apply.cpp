// `balcal apply`: exactness against the scalar path, thread-count invariance, --keep, undefined
// toolfaces, bad input without partial output, and a 2·10⁵-row log (docs/apply.md).

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <catch2/catch.hpp>

#include "balcal/angles.hpp"
#include "balcal/attitude.hpp"
#include "calibration/apply.hpp"
#include "calibration/calibration_export.hpp"
#include "cli_support.hpp"
#include "io/dataset.hpp"
#include "io/input_error.hpp"
#include "io/turntable_csv.hpp"
#include "isa/batch_solver.hpp"
#include "study/evaluate.hpp"

using balcal::test::read_file;
using balcal::test::run_balcal;
using balcal::test::sample_path;
using balcal::test::temp_dir;
using balcal::test::write_file;

namespace {

/// The correction `balcal calibrate FILE --method M --cal-inclination X` computes.
balcal::Correction<double> sample_correction(balcal::app::Method method, double ic_deg) {
  balcal::app::DatasetOptions dopt;
  dopt.print_warnings = false;
  const balcal::app::Dataset dataset =
      balcal::app::build_dataset(balcal::app::read_turntable_csv_file(sample_path()), dopt);
  balcal::app::EvaluationOptions eval;
  eval.methods = {method};
  eval.cal_inclination_deg = ic_deg;
  const auto exported =
      balcal::app::make_calibration_export(balcal::app::evaluate(dataset, eval), method);
  REQUIRE_FALSE(exported.entries.empty());
  return exported.entries.front().correction;
}

struct Row {
  std::vector<std::string> fields;
};

std::vector<Row> parse_csv(const std::string& text) {
  std::vector<Row> rows;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    Row r;
    std::size_t begin = 0;
    for (;;) {
      const auto comma = line.find(',', begin);
      r.fields.push_back(line.substr(begin, comma - begin));
      if (comma == std::string::npos) break;
      begin = comma + 1;
    }
    rows.push_back(r);
  }
  return rows;
}

double to_double(const std::string& s) {
  double v = 0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  REQUIRE(ec == std::errc());
  REQUIRE(ptr == s.data() + s.size());
  return v;
}

/// The sample's (ax, ay, az) rows.
std::vector<balcal::Vector3<double>> sample_readings() {
  std::vector<balcal::Vector3<double>> out;
  std::ifstream in(sample_path());
  std::string line;
  bool header = true;
  std::vector<std::string> names;
  std::size_t ix = 0, iy = 0, iz = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    const Row r = parse_csv(line).front();
    if (header) {
      for (std::size_t i = 0; i < r.fields.size(); ++i) {
        if (r.fields[i] == "ax") ix = i;
        if (r.fields[i] == "ay") iy = i;
        if (r.fields[i] == "az") iz = i;
      }
      header = false;
      continue;
    }
    out.emplace_back(to_double(r.fields[ix]), to_double(r.fields[iy]), to_double(r.fields[iz]));
  }
  return out;
}

std::string run_apply_lib(const std::string& path, const balcal::Correction<double>& c,
                          balcal::app::ApplyOptions options) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  (void)balcal::app::apply_log(in, path, c, options, out);
  return out.str();
}

std::size_t count_lines(const std::string& s) {
  return static_cast<std::size_t>(std::count(s.begin(), s.end(), '\n'));
}

}  // namespace

TEST_CASE("apply: double results equal the scalar path within 1e-12 degrees", "[apply]") {
  const auto readings = sample_readings();
  REQUIRE(readings.size() > 1000);
  for (const auto method :
       {balcal::app::Method::TC, balcal::app::Method::ABC, balcal::app::Method::EABC_mean,
        balcal::app::Method::EABC, balcal::app::Method::LS}) {
    INFO(balcal::app::method_name(method));
    const auto c = sample_correction(method, 1.206);
    balcal::app::ApplyOptions options;
    options.threads = 2;
    options.block_rows = 300;  // several blocks, one partial
    const auto rows = parse_csv(run_apply_lib(sample_path(), c, options));
    REQUIRE(rows.size() == readings.size() + 1);
    CHECK(rows[0].fields == std::vector<std::string>{"inclination_deg", "toolface_deg", "status"});
    double worst_i = 0, worst_t = 0;
    for (std::size_t i = 0; i < readings.size(); ++i) {
      const auto ref = balcal::solve_attitude_deg(c.apply(readings[i]));
      const Row& r = rows[i + 1];
      REQUIRE(r.fields.size() == 3);
      REQUIRE(r.fields[2] == balcal::app::status_name(ref.status));
      worst_i = std::max(worst_i, std::abs(to_double(r.fields[0]) - ref.inclination_deg));
      if (ref.status == balcal::AttitudeStatus::ok) {
        worst_t = std::max(
            worst_t, std::abs(balcal::wrap_deg_180(to_double(r.fields[1]) - ref.toolface_deg)));
      } else {
        CHECK(r.fields[1].empty());
      }
    }
    CHECK(worst_i <= 1e-12);
    CHECK(worst_t <= 1e-12);
  }
}

TEST_CASE("apply: float results within the documented bound of the double scalar path", "[apply]") {
  const auto readings = sample_readings();
  const auto c = sample_correction(balcal::app::Method::EABC, 1.206);
  balcal::app::ApplyOptions options;
  options.scalar = balcal::app::ApplyScalar::f32;
  const auto rows = parse_csv(run_apply_lib(sample_path(), c, options));
  REQUIRE(rows.size() == readings.size() + 1);
  double worst_i = 0, worst_t_scaled = 0;
  for (std::size_t i = 0; i < readings.size(); ++i) {
    const auto ref = balcal::solve_attitude_deg(c.apply(readings[i]));
    const Row& r = rows[i + 1];
    REQUIRE(r.fields[2] == "ok");
    // The shortest text of a float (fmt's "{}"): it reads back, as a float, to a value that
    // prints as the same text.
    float f = 0;
    const std::string& field = r.fields[0];
    REQUIRE(std::from_chars(field.data(), field.data() + field.size(), f).ptr ==
            field.data() + field.size());
    CHECK(fmt::format("{}", f) == field);
    worst_i = std::max(worst_i, std::abs(to_double(r.fields[0]) - ref.inclination_deg));
    // Toolface error in float grows as 1/I near vertical (docs/batch.md): bound dT·I.
    const double dt = std::abs(balcal::wrap_deg_180(to_double(r.fields[1]) - ref.toolface_deg));
    worst_t_scaled = std::max(worst_t_scaled, dt * std::min(ref.inclination_deg, 90.0));
  }
  // docs/apply.md: |dI| ≤ 2e-5°, |dT| ≤ 3e-3°·(1°/I) against the double path (measured: see
  // the WARN line; the readings' own rounding to float dominates).
  WARN(fmt::format("float: max |dI| = {:.3g} deg, max |dT|*I = {:.3g} deg^2", worst_i,
                   worst_t_scaled));
  CHECK(worst_i <= 2e-5);
  CHECK(worst_t_scaled <= 3e-3);
}

TEST_CASE("apply: to_float_correction keeps rule, sectors and matrices", "[apply]") {
  const auto c = sample_correction(balcal::app::Method::EABC, 1.206);
  const auto f = balcal::app::to_float_correction(c);
  CHECK(f.rule() == c.rule());
  REQUIRE(f.group_count() == c.group_count());
  CHECK(f.sector_origin_deg() == static_cast<float>(c.sector_origin_deg()));
  for (int g = 0; g < c.group_count(); ++g)
    CHECK((f.group_matrix(g).cast<double>() - c.group_matrix(g)).norm() <=
          1e-6 * c.group_matrix(g).norm());
}

#ifdef BALCAL_CLI

namespace {
const std::string kCal = " --cal '" + sample_path() + "' --method EABC --cal-inclination 1.206";

/// A log of `n` rows cycling over the sample's readings, with a time and a note column.
void write_log(const std::filesystem::path& p, std::size_t n) {
  const auto readings = sample_readings();
  std::ofstream out(p, std::ios::binary);
  out << "# survey log\ntime,az,note,ax,ay\n";
  for (std::size_t i = 0; i < n; ++i) {
    const auto& m = readings[i % readings.size()];
    out << fmt::format("{},{:.17g},n{},{:.17g},{:.17g}\n", i, m.z(), i % 7, m.x(), m.y());
  }
}
}  // namespace

TEST_CASE("apply CLI: thread counts 1, 2, 3 give byte-identical output; 2e5 rows", "[apply]") {
  const auto dir = temp_dir("apply_threads");
  const auto log = dir / "log.csv";
  const std::size_t n = 200000;
  write_log(log, n);
  std::string first;
  for (const int t : {1, 2, 3}) {
    const auto out = dir / fmt::format("out{}.csv", t);
    const auto r = run_balcal("apply '" + log.string() + "'" + kCal +
                              fmt::format(" --threads {}", t) + " -o '" + out.string() + "'");
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    CHECK(r.out.empty());
    const std::string text = read_file(out);
    CHECK(count_lines(text) == n + 1);
    if (first.empty()) {
      first = text;
    } else {
      CHECK(text == first);
    }
  }
  // stdout gives the same bytes.
  const auto r = run_balcal("apply '" + log.string() + "'" + kCal + " --threads 2");
  REQUIRE(r.exit_code == 0);
  CHECK(r.out == first);
  std::filesystem::remove_all(dir);
}

TEST_CASE("apply CLI: --isa names the batch solver; every set agrees within 1e-11 degrees",
          "[apply]") {
  const auto dir = temp_dir("apply_isa");
  const auto log = dir / "log.csv";
  const std::size_t n = 20000;
  write_log(log, n);
  // The scalar fallback is the reference; "auto" is the widest set this CPU runs.
  const auto ref = run_balcal("apply '" + log.string() + "'" + kCal + " --isa scalar");
  INFO(ref.err);
  REQUIRE(ref.exit_code == 0);
  const std::vector<Row> want = parse_csv(ref.out);
  REQUIRE(want.size() == n + 1);
  std::vector<std::string> names{"auto"};
  for (const balcal::app::BatchSolver* s : balcal::app::available_batch_solvers())
    names.emplace_back(s->name);
  for (const std::string& isa : names) {
    CAPTURE(isa);
    const auto r = run_balcal("apply '" + log.string() + "'" + kCal + " --isa " + isa);
    REQUIRE(r.exit_code == 0);
    const std::vector<Row> got = parse_csv(r.out);
    REQUIRE(got.size() == want.size());
    CHECK(got[0].fields == want[0].fields);
    std::size_t bad = 0;
    for (std::size_t i = 1; i < got.size(); ++i) {
      const auto& g = got[i].fields;
      const auto& w = want[i].fields;
      // time,inclination_deg,toolface_deg,status (write_log's kept columns: none).
      if (g.size() != w.size() || g.back() != w.back()) {
        ++bad;
        continue;
      }
      for (std::size_t k = g.size() - 3; k + 1 < g.size(); ++k) {
        if (g[k].empty() != w[k].empty()) ++bad;
        if (!g[k].empty() &&
            std::abs(balcal::wrap_deg_180(to_double(g[k]) - to_double(w[k]))) > 1e-11)
          ++bad;
      }
    }
    CHECK(bad == 0);
  }
  // "auto" is the widest set, byte for byte.
  const auto widest = run_balcal("apply '" + log.string() + "'" + kCal + " --isa " +
                                 std::string(balcal::app::widest_batch_solver().name));
  CHECK(widest.out == run_balcal("apply '" + log.string() + "'" + kCal).out);
  // A set this build does not know, and the message that lists what this CPU runs.
  const auto bogus = run_balcal("apply '" + log.string() + "'" + kCal + " --isa avx9");
  CHECK(bogus.exit_code == 2);
  CHECK(bogus.out.empty());
  CHECK(bogus.err.find("--isa: unknown instruction set 'avx9' (it runs: auto, ") !=
        std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("apply CLI: --keep, CRLF and BOM, toolface_undefined has an empty toolface", "[apply]") {
  const auto dir = temp_dir("apply_keep");
  const auto c = sample_correction(balcal::app::Method::ABC, 1.206);
  const balcal::Vector3<double> up = c.matrix().inverse() * balcal::Vector3<double>(0, 0, 1);
  REQUIRE(balcal::solve_attitude_deg(c.apply(up)).status ==
          balcal::AttitudeStatus::toolface_undefined);
  const auto log = dir / "log.csv";
  write_file(log, "\xEF\xBB\xBFtime, ay ,ax,az,depth\r\n# a comment\r\n\r\n" +
                      fmt::format("t0,{:.17g},{:.17g},{:.17g}, 12.5 \r\n", up.y(), up.x(), up.z()) +
                      "t1,0.1,0.2,4.9,13\r\n");
  const auto r = run_balcal("apply '" + log.string() + "' --cal '" + sample_path() +
                            "' --method ABC --cal-inclination 1.206 --keep depth,time");
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto rows = parse_csv(r.out);
  REQUIRE(rows.size() == 3);
  CHECK(rows[0].fields ==
        std::vector<std::string>{"depth", "time", "inclination_deg", "toolface_deg", "status"});
  CHECK(rows[1].fields[0] == "12.5");
  CHECK(rows[1].fields[1] == "t0");
  CHECK(std::abs(to_double(rows[1].fields[2])) < 1e-12);
  CHECK(rows[1].fields[3].empty());
  CHECK(rows[1].fields[4] == "toolface_undefined");
  CHECK(rows[2].fields[0] == "13");
  CHECK(rows[2].fields[4] == "ok");
  CHECK(r.out.find("nan") == std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("apply CLI: bad input names file, line and column; exit 2; no partial output",
          "[apply]") {
  const auto dir = temp_dir("apply_bad");
  struct Case {
    std::string name, text, message;
  };
  const std::vector<Case> cases{
      {"missing.csv", "ax,ay,time\n1,2,3\n", "missing.csv:1: column 'az': missing required column"},
      {"text.csv", "ax,ay,az\n1,2,3\n1,2x,3\n",
       "text.csv:3: column 'ay': field 2: not a number: '2x'"},
      {"nan.csv", "ax,ay,az\n1,2,3\nnan,2,3\n",
       "nan.csv:3: column 'ax': field 1: non-finite value 'nan'"},
      {"few.csv", "ax,ay,az\n1,2\n", "few.csv:2: column 'az': too few fields"},
      {"many.csv", "ax,ay,az\n1,2,3,4\n", "many.csv:2: too many fields"},
      {"empty.csv", "", "empty.csv: no header row"},
      {"norows.csv", "ax,ay,az\n", "norows.csv:1: no data rows"},
      {"keep.csv", "ax,ay,az\n1,2,3\n", "keep.csv:1: column 'depth': --keep names a column"},
      {"hot.csv", "ax,ay,az,temperature_c\n1,2,3,25\n1,2,3,400\n",
       "hot.csv:3: column 'temperature_c': field 4: temperature '400' is out of range (-60 to 300 "
       "degC"},
      {"cold.csv", "temperature_c,ax,ay,az\nx,2,y,3\n",
       "cold.csv:2: column 'temperature_c': field 1: not a number: 'x'"},
      {"twice.csv", "ax,ay,az,temperature_c,temperature_c\n1,2,3,25,25\n",
       "twice.csv:1: column 'temperature_c': duplicated column (fields 4 and 5"},
  };
  for (const Case& c : cases) {
    INFO(c.name);
    const auto log = dir / c.name;
    write_file(log, c.text);
    const std::string keep = c.name == "keep.csv" ? " --keep depth" : "";
    const auto r = run_balcal("apply '" + log.string() + "'" + kCal + keep);
    CHECK(r.exit_code == 2);
    CHECK(r.out.empty());
    CHECK(r.err.find(c.message) != std::string::npos);
    const auto out = dir / "out.csv";
    const auto ro =
        run_balcal("apply '" + log.string() + "'" + kCal + keep + " -o '" + out.string() + "'");
    CHECK(ro.exit_code == 2);
    CHECK_FALSE(std::filesystem::exists(out));
  }
  // A bad row after more than one block (2^16 rows) of good ones: still nothing written.
  const auto log = dir / "late.csv";
  write_log(log, 70000);
  {
    std::ofstream append(log, std::ios::app);
    append << "70000,1,n,2,inf\n";
  }
  const auto r = run_balcal("apply '" + log.string() + "'" + kCal);
  CHECK(r.exit_code == 2);
  CHECK(r.out.empty());
  CHECK(r.err.find("late.csv:70003: column 'ay': field 5: non-finite value 'inf'") !=
        std::string::npos);
  const auto out = dir / "late_out.csv";
  const auto ro = run_balcal("apply '" + log.string() + "'" + kCal + " -o '" + out.string() + "'");
  CHECK(ro.exit_code == 2);
  CHECK_FALSE(std::filesystem::exists(out));
  for (const auto& entry : std::filesystem::directory_iterator(dir))
    CHECK(entry.path().filename().string().find(".tmp.") == std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("apply CLI: a log with a temperature_c column is read as one without", "[apply]") {
  const auto dir = temp_dir("apply_temperature");
  write_file(dir / "plain.csv", "ax,ay,az\n0.1,0.2,5\n0.3,-0.1,4.9\n");
  write_file(dir / "hot.csv", "ax,ay,temperature_c,az\n0.1,0.2,125.5,5\n0.3,-0.1,-60,4.9\n");
  const auto plain = run_balcal("apply '" + (dir / "plain.csv").string() + "'" + kCal);
  const auto hot = run_balcal("apply '" + (dir / "hot.csv").string() + "'" + kCal);
  REQUIRE(plain.exit_code == 0);
  CHECK(hot.exit_code == 0);
  CHECK(hot.out == plain.out);
  const auto kept =
      run_balcal("apply '" + (dir / "hot.csv").string() + "'" + kCal + " --keep temperature_c");
  CHECK(kept.exit_code == 0);
  CHECK(kept.out.find("temperature_c,inclination_deg") == 0);
  CHECK(kept.out.find("\n125.5,") != std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("apply CLI: a method that cannot calibrate, bad options", "[apply]") {
  const auto dir = temp_dir("apply_cal");
  const auto cal = dir / "tc_only.csv";
  write_file(cal,
             "inclination_deg,toolface_deg,ax,ay,az\n90,0,5,0,0\n90,90,0,5,0\n0,0,0,0,5\n"
             "1,0,0.1,0,5\n");
  const auto log = dir / "log.csv";
  write_file(log, "ax,ay,az\n0.1,0.2,5\n");
  const auto r = run_balcal("apply '" + log.string() + "' --cal '" + cal.string() +
                            "' --method ABC --cal-inclination 1");
  CHECK(r.exit_code == 2);
  CHECK(r.out.empty());
  CHECK(r.err.find("ABC cannot calibrate") != std::string::npos);
  const auto tc =
      run_balcal("apply '" + log.string() + "' --cal '" + cal.string() + "' --method TC");
  INFO(tc.err);
  CHECK(tc.exit_code == 0);
  CHECK(count_lines(tc.out) == 2);
  // Options before the log: --cal takes one value.
  CHECK(run_balcal("apply --cal '" + cal.string() + "' '" + log.string() + "' --method TC").out ==
        tc.out);
  // An existing OUT is left as it was when the run fails.
  const auto out = dir / "keep_me.csv";
  write_file(out, "old\n");
  CHECK(run_balcal("apply '" + log.string() + "'" + kCal + " --keep nope -o '" + out.string() + "'")
            .exit_code == 2);
  CHECK(read_file(out) == "old\n");
  CHECK(run_balcal("apply '" + log.string() + "'" + kCal + " --scalar half").exit_code == 2);
  CHECK(run_balcal("apply '" + log.string() + "' --cal '" + sample_path() +
                   "' --method ABC --cal-inclination per-set")
            .exit_code == 2);
  CHECK(run_balcal("apply - " + kCal).exit_code == 2);
  // --keep names trimmed as header names are; twice is an error.
  write_file(dir / "timed.csv", "time,ax,ay,az\n7,0.1,0.2,5\n");
  const std::string timed = "apply '" + (dir / "timed.csv").string() + "'" + kCal;
  CHECK(run_balcal(timed + " --keep ' time '").out.starts_with("time,inclination_deg"));
  const auto twice = run_balcal(timed + " --keep time,time");
  CHECK(twice.exit_code == 2);
  CHECK(twice.err.find("column 'time' given twice") != std::string::npos);
  CHECK(run_balcal(timed + " --threads 65").exit_code == 2);
  // A finite reading beyond float's range: ok in double, non_finite_input in float (never an
  // out-of-range conversion).
  write_file(dir / "huge.csv", "ax,ay,az\n1e300,1e300,1e300\n");
  const std::string huge = "apply '" + (dir / "huge.csv").string() + "'" + kCal;
  CHECK(run_balcal(huge).out.ends_with(",ok\n"));
  CHECK(run_balcal(huge + " --scalar float").out.ends_with("\n,,non_finite_input\n"));
  const auto bad_ic = run_balcal("apply '" + (dir / "timed.csv").string() + "' --cal '" +
                                 sample_path() + "' --method ABC --cal-inclination abc");
  CHECK(bad_ic.exit_code == 2);
  CHECK(bad_ic.err.find("or 'lowest', got 'abc'") != std::string::npos);
  // -o never replaces an input or a non-regular file.
  const auto onto_log = run_balcal(timed + " -o '" + (dir / "timed.csv").string() + "'");
  CHECK(onto_log.exit_code == 2);
  CHECK(onto_log.err.find("it is an input of this run") != std::string::npos);
  CHECK(read_file(dir / "timed.csv") == "time,ax,ay,az\n7,0.1,0.2,5\n");
  const auto onto_dir = run_balcal(timed + " -o '" + dir.string() + "'");
  CHECK(onto_dir.exit_code == 2);
  CHECK(onto_dir.err.find("refused as output: it is a directory") != std::string::npos);
  // A failed write to stdout is an error (exit 1), not a silently short output.
  if (std::filesystem::exists("/dev/full")) {
    const auto err = dir / "full_err.txt";
    const std::string cmd =
        std::string("'") + BALCAL_CLI + "' " + timed + " >/dev/full 2>'" + err.string() + "'";
    const int status = std::system(cmd.c_str());
    CHECK(WIFEXITED(status));
    CHECK(WEXITSTATUS(status) == 1);
    CHECK(read_file(err).find("stdout: write failed") != std::string::npos);
  }
  const auto help = run_balcal("apply --help");
  CHECK(help.exit_code == 0);
  CHECK(help.out.find("toolface_undefined") != std::string::npos);
  std::filesystem::remove_all(dir);
}

#endif

TEST_CASE("apply: rows parsed in one pass and field by field give the same bytes", "[apply]") {
  // The same readings written as plain decimals (the one-pass parse straight from the piece,
  // csv::parse_plain_line) and with a space or an exponent (split and parsed field by field),
  // with CR LF and LF line ends, comments and blank lines between, the last line without its
  // line end: the output is byte for byte the same.
  const auto dir = temp_dir("apply_paths");
  const balcal::Correction<double> c = sample_correction(balcal::app::Method::ABC, 0.612);
  std::mt19937_64 rng(3);
  std::string plain = "ax,ay,az\n";
  std::string general = plain;
  for (int i = 0; i < 30000; ++i) {
    std::array<double, 3> m{};
    for (double& x : m)
      x = std::uniform_real_distribution<double>(-5, 5)(rng) * (rng() % 50 == 0 ? 0.0 : 1.0);
    const std::string end = i + 1 == 30000 ? "" : rng() % 3 == 0 ? "\r\n" : "\n";
    plain += fmt::format("{:.6f},{:.6f},{:.6f}{}", m[0], m[1], m[2], end);
    general += fmt::format(" {:.6f},{:.6f}e0,{:.6f}{}", m[0], m[1], m[2], end);
    if (rng() % 1000 == 0) {
      plain += "# note\n\n";
      general += "# note\n\n";
    }
  }
  write_file(dir / "plain.csv", plain);
  write_file(dir / "general.csv", general);
  for (const unsigned threads : {1u, 2u}) {
    balcal::app::ApplyOptions options;
    options.threads = threads;
    const std::string a = run_apply_lib((dir / "plain.csv").string(), c, options);
    const std::string b = run_apply_lib((dir / "general.csv").string(), c, options);
    CHECK(count_lines(a) == 30001);
    CHECK(a == b);
  }
  std::filesystem::remove_all(dir);
}
