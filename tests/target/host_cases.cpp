/// \file host_cases.cpp
/// The host side of the firmware test (docs/firmware.md): makes the fixed cases, checks the
/// Cortex-M4F's results against the host's float results of the same code, and measures float
/// against double over the near-vertical range.
///
///   firmware_host_cases data FILE      writes the cases' header for the target build: the stored
///                                      corrections and tables (float bits) and the readings
///   firmware_host_cases print          the host's results, in the target's line format
///   firmware_host_cases compare FILE   compares FILE (the target's output) with the host's
///                                      results; exit 0 when they agree, 1 when not
///   firmware_host_cases precision      float against double over the near-vertical range
///                                      (Markdown table, for scripts/firmware-size)
///
/// The corrections are calibrated in double on a sensor with scale, misalignment, bias and a
/// small quadratic term (so that the rules give different matrices, and the matrices change
/// with inclination), at Ic = 1° (the tables: at table_inclinations_deg; the temperature tables
/// at temperature_table_temperatures_c × temperature_table_inclinations_deg, the sensor's scale
/// and bias drifting with temperature), and rounded to float as a firmware stores them. With the
/// generated firmware headers compiled in (BALCAL_TARGET_GENERATED_CPP, _C and
/// BALCAL_TARGET_GENERATED_TEMPERATURE_CPP, _C: generated_cpp.cpp, generated_c.c,
/// generated_temperature_cpp.cpp, generated_temperature_c.c), their appliers run on the same
/// readings too, those over temperature at every solve_temperatures_c (lines G <format> ...).

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "balcal/angles.hpp"
#include "firmware_cases.hpp"
#include "generated_applier.h"

namespace {

using balcal::firmware::correction_count;
using balcal::firmware::Entry;
using balcal::firmware::EntryResult;
using balcal::firmware::ReadingBits;
using balcal::firmware::StoredCorrection;
using balcal::firmware::StoredTable;
using balcal::firmware::StoredTemperatureTable;
using balcal::firmware::table_count;
using balcal::firmware::table_set_count;
using balcal::firmware::temperature_count;
using balcal::firmware::temperature_set_count;
using balcal::firmware::temperature_table_count;

constexpr double ic = 1.0;  // calibration inclination of every correction, degrees
/// Calibration inclinations of each table's sets, degrees.
constexpr std::array<double, table_set_count> table_inclinations_deg = {0.5, 1.0, 2.0, 4.0};
/// Calibration temperatures (°C) and inclinations (degrees) of each temperature table's sets.
constexpr std::array<double, temperature_count> temperature_table_temperatures_c = {25.0, 85.0,
                                                                                    150.0};
constexpr std::array<double, temperature_set_count> temperature_table_inclinations_deg = {1.0, 3.0};

/// The test sensor, volts: 5 V/g with scale and misalignment errors, a bias and a quadratic term.
balcal::Vector3<double> sensor(const balcal::Vector3<double>& g) {
  balcal::Matrix3<double> a;
  a << 1.002, 0.003, -0.002, -0.001, 0.997, 0.004, 0.002, -0.003, 1.001;
  const balcal::Vector3<double> bias(4e-4, -3e-4, 2e-4);
  const balcal::Vector3<double> quadratic(g.x() * g.y(), g.y() * g.z() - g.x() * g.x(),
                                          g.x() * g.z());
  return 5.0 * (a * g + bias + 2e-3 * quadratic);
}

/// The test sensor at `temperature_c` (°C): sensor() at 25 °C, its scale drifting by 2e-4 per
/// °C and its bias by 5e-5 V per °C away from it.
balcal::Vector3<double> sensor_at(const balcal::Vector3<double>& g, double temperature_c) {
  const double dt = temperature_c - 25.0;
  return (1.0 + 2e-4 * dt) * sensor(g) + 5e-5 * dt * balcal::Vector3<double>(1.0, -1.0, 0.5);
}

balcal::Correction<double> calibrated(const balcal::Design<double>& design,
                                      double temperature_c = 25.0) {
  std::vector<balcal::Vector3<double>> readings;
  for (const balcal::Position<double>& p : design.position_span()) {
    readings.push_back(
        sensor_at(balcal::gravity_vector_deg(p.inclination_deg, p.toolface_deg), temperature_c));
  }
  const balcal::CalibrationResult<double> r = balcal::calibrate<double>(design, readings);
  if (!r.ok()) {
    std::fprintf(stderr, "firmware_host_cases: calibration of %s failed: %s\n", design.name,
                 balcal::to_string(r.status));
    std::exit(1);
  }
  return *r.correction;
}

std::array<float, 9> row_major(const balcal::Matrix3<double>& m) {
  std::array<float, 9> a{};
  for (int i = 0; i < 9; ++i) a[static_cast<std::size_t>(i)] = static_cast<float>(m(i / 3, i % 3));
  return a;
}

/// A correction as the firmware stores it: in float.
StoredCorrection<float> stored_of(const balcal::Correction<double>& c) {
  StoredCorrection<float> s;
  s.rule = c.rule();
  s.group_count = c.group_count();
  s.sector_origin_deg = static_cast<float>(c.sector_origin_deg());
  s.blend_half_width_deg = static_cast<float>(c.blend_half_width_deg());
  s.matrix = row_major(c.matrix());
  for (int g = 0; g < c.group_count(); ++g) {
    s.group_matrices[static_cast<std::size_t>(g)] = row_major(c.group_matrix(g));
  }
  return s;
}

/// The double corrections, in BALCAL_FIRMWARE_CORRECTIONS order.
std::vector<balcal::Correction<double>> double_corrections() {
  std::vector<balcal::Correction<double>> c;
#define BALCAL_FIRMWARE_CALIBRATE(name, design) c.push_back(calibrated(design));
  BALCAL_FIRMWARE_CORRECTIONS(BALCAL_FIRMWARE_CALIBRATE)
#undef BALCAL_FIRMWARE_CALIBRATE
  return c;
}

std::array<StoredCorrection<float>, correction_count> stored_corrections() {
  const std::vector<balcal::Correction<double>> d = double_corrections();
  std::array<StoredCorrection<float>, correction_count> s{};
  for (std::size_t k = 0; k < s.size(); ++k) s[k] = stored_of(d[k]);
  return s;
}

using DoubleTable = balcal::CorrectionTable<double, table_set_count>;

/// The double tables, in BALCAL_FIRMWARE_TABLES order: the design calibrated at each of
/// table_inclinations_deg.
std::vector<DoubleTable> double_tables() {
  std::vector<DoubleTable> tables;
#define BALCAL_FIRMWARE_CALIBRATE_TABLE(name, design)                               \
  tables.emplace_back();                                                            \
  for (const double ic : table_inclinations_deg) {                                  \
    if (tables.back().add(ic, calibrated(design)) != balcal::TableStatus::ok) {     \
      std::fprintf(stderr, "firmware_host_cases: table %s refused a set\n", #name); \
      std::exit(1);                                                                 \
    }                                                                               \
  }
  BALCAL_FIRMWARE_TABLES(BALCAL_FIRMWARE_CALIBRATE_TABLE)
#undef BALCAL_FIRMWARE_CALIBRATE_TABLE
  return tables;
}

/// The tables as the firmware stores them: each set's inclination and correction in float.
std::array<StoredTable, table_count> stored_tables() {
  const std::vector<DoubleTable> d = double_tables();
  std::array<StoredTable, table_count> s{};
  for (std::size_t t = 0; t < s.size(); ++t) {
    for (int k = 0; k < table_set_count; ++k) {
      s[t][static_cast<std::size_t>(k)] = {static_cast<float>(d[t].inclination_deg(k)),
                                           stored_of(d[t].correction(k))};
    }
  }
  return s;
}

using DoubleTemperatureTable =
    balcal::TemperatureTable<double, temperature_count, temperature_set_count>;

/// The double temperature tables, in BALCAL_FIRMWARE_TEMPERATURE_TABLES order: the design
/// calibrated at each of temperature_table_temperatures_c × temperature_table_inclinations_deg.
std::vector<DoubleTemperatureTable> double_temperature_tables() {
  std::vector<DoubleTemperatureTable> tables;
#define BALCAL_FIRMWARE_CALIBRATE_TEMPERATURE_TABLE(name, design)                                 \
  tables.emplace_back();                                                                          \
  for (const double tc : temperature_table_temperatures_c) {                                      \
    for (const double ic : temperature_table_inclinations_deg) {                                  \
      if (tables.back().add(tc, ic, calibrated(design, tc)) !=                                    \
          balcal::TemperatureTableStatus::ok) {                                                   \
        std::fprintf(stderr, "firmware_host_cases: temperature table %s refused a set\n", #name); \
        std::exit(1);                                                                             \
      }                                                                                           \
    }                                                                                             \
  }
  BALCAL_FIRMWARE_TEMPERATURE_TABLES(BALCAL_FIRMWARE_CALIBRATE_TEMPERATURE_TABLE)
#undef BALCAL_FIRMWARE_CALIBRATE_TEMPERATURE_TABLE
  return tables;
}

/// The temperature tables as the firmware stores them: each set's temperature, inclination and
/// correction in float, row by row.
std::array<StoredTemperatureTable, temperature_table_count> stored_temperature_tables() {
  const std::vector<DoubleTemperatureTable> d = double_temperature_tables();
  std::array<StoredTemperatureTable, temperature_table_count> s{};
  for (std::size_t t = 0; t < s.size(); ++t) {
    std::size_t n = 0;
    for (int k = 0; k < d[t].size(); ++k) {
      const DoubleTemperatureTable::Row& row = d[t].row(k);
      for (int j = 0; j < row.size(); ++j) {
        s[t][n++] = {static_cast<float>(d[t].temperature_c(k)),
                     static_cast<float>(row.inclination_deg(j)), stored_of(row.correction(j))};
      }
    }
  }
  return s;
}

ReadingBits bits_of(const balcal::Vector3<float>& v) {
  return {std::bit_cast<std::uint32_t>(v.x()), std::bit_cast<std::uint32_t>(v.y()),
          std::bit_cast<std::uint32_t>(v.z())};
}

/// The readings: the sensor at inclinations from 0.05° to 120° and toolfaces at and beside the
/// quadrant boundaries, then the special cases (zero, exactly vertical, non-finite, extreme
/// magnitudes).
std::vector<ReadingBits> readings() {
  std::vector<ReadingBits> r;
  for (double i : {0.05, 0.1, 0.3, 0.612, 1.0, 2.0, 3.0, 5.0, 10.0, 45.0, 90.0, 120.0}) {
    for (double t : {0.0,   1.0,   14.9,   15.0,  30.0,  44.99,  45.0,  45.01, 89.99, 90.0,
                     90.01, 135.0, 179.99, 180.0, 225.0, 269.99, 270.0, 315.0, 345.0, 359.99}) {
      r.push_back(bits_of(sensor(balcal::gravity_vector_deg(i, t)).cast<float>()));
    }
  }
  const float inf = std::numeric_limits<float>::infinity();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (const balcal::Vector3<float>& v :
       {balcal::Vector3<float>(0, 0, 0), balcal::Vector3<float>(0, 0, 5),
        balcal::Vector3<float>(0, 0, -5), balcal::Vector3<float>(nan, 0, 5),
        balcal::Vector3<float>(0, inf, 5), balcal::Vector3<float>(3e37f, -2e37f, 1e37f),
        balcal::Vector3<float>(3e-38f, 2e-38f, 1e-37f)}) {
    r.push_back(bits_of(v));
  }
  return r;
}

std::string hex(std::uint32_t v) {
  char b[16];
  std::snprintf(b, sizeof b, "%08" PRIx32, v);
  return b;
}

std::string hex(float v) { return hex(std::bit_cast<std::uint32_t>(v)); }

/// One result line, as target_main.cpp writes it.
std::string result_line(Entry e, int i, const EntryResult<float>& r) {
  std::ostringstream s;
  s << "R " << static_cast<int>(e) << ' ' << i << ' ' << hex(r.corrected.x()) << ' '
    << hex(r.corrected.y()) << ' ' << hex(r.corrected.z()) << ' ' << r.sector << ' '
    << hex(r.attitude.inclination_deg) << ' ' << hex(r.attitude.toolface_deg) << ' ' << r.passes
    << ' ' << r.range << ' ' << r.temperature_range << ' ' << (r.converged ? 1 : 0) << ' '
    << static_cast<int>(r.attitude.status);
  return s.str();
}

/// One line of a generated header's applier, as target_main.cpp writes it: the R line's fields
/// with the format's name for the entry and −1 for the sector.
std::string generated_line(const char* format, int i, const balcal_generated_result& r) {
  std::ostringstream s;
  s << "G " << format << ' ' << i << ' ' << hex(r.corrected[0]) << ' ' << hex(r.corrected[1]) << ' '
    << hex(r.corrected[2]) << " -1 " << hex(r.inclination_deg) << ' ' << hex(r.toolface_deg) << ' '
    << r.passes << ' ' << r.range << ' ' << r.temperature_range << ' ' << r.converged << ' '
    << r.status;
  return s.str();
}

std::vector<std::string> host_lines() {
  const auto stored = stored_corrections();
  const auto tables = stored_tables();
  const auto temperature_tables = stored_temperature_tables();
  const std::vector<ReadingBits> rs = readings();
  std::vector<std::string> lines;
  balcal::firmware::run_cases(
      std::span<const StoredCorrection<float>, correction_count>(stored),
      std::span<const StoredTable, table_count>(tables),
      std::span<const StoredTemperatureTable, temperature_table_count>(temperature_tables), rs,
      [&](Entry e, int i, const EntryResult<float>& r) { lines.push_back(result_line(e, i, r)); },
      [&](Entry e) {
        lines.push_back("R " + std::to_string(static_cast<int>(e)) + " -1 invalid");
      });
  balcal::firmware::run_generated_cases(
      rs, [&](const char* format, int i, const balcal_generated_result& r) {
        lines.push_back(generated_line(format, i, r));
      });
  return lines;
}

// --- data -----------------------------------------------------------------------------------

void write_matrix(std::ostream& out, const std::array<float, 9>& m) {
  out << "{";
  for (std::size_t i = 0; i < 9; ++i) {
    out << (i == 0 ? "" : ", ") << "std::bit_cast<float>(0x" << hex(m[i]) << "u)";
  }
  out << "}";
}

void write_stored(std::ostream& out, const StoredCorrection<float>& s) {
  out << "{static_cast<CombineRule>(" << static_cast<int>(s.rule) << "), " << s.group_count
      << ", std::bit_cast<float>(0x" << hex(s.sector_origin_deg) << "u), std::bit_cast<float>(0x"
      << hex(s.blend_half_width_deg) << "u),\n     ";
  write_matrix(out, s.matrix);
  out << ",\n     {{";
  for (int g = 0; g < s.group_count; ++g) {
    out << (g == 0 ? "" : ",\n       ");
    write_matrix(out, s.group_matrices[static_cast<std::size_t>(g)]);
  }
  out << "}}}";
}

int write_data(const char* path) {
  std::ostringstream out;
  out << "// The firmware test's cases, written by firmware_host_cases "
         "(tests/target/host_cases.cpp).\n"
         "#pragma once\n\n#include <array>\n#include <bit>\n\n#include \"firmware_cases.hpp\"\n\n"
         "namespace balcal::firmware::cases {\n\n";
  out << "inline constexpr std::array<StoredCorrection<float>, correction_count> stored = {{\n";
  for (const StoredCorrection<float>& s : stored_corrections()) {
    out << "    ";
    write_stored(out, s);
    out << ",\n";
  }
  out << "}};\n\n";
  out << "inline constexpr std::array<StoredTable, table_count> tables = {{\n";
  for (const StoredTable& t : stored_tables()) {
    out << "    {{\n";
    for (const auto& set : t) {
      out << "        {std::bit_cast<float>(0x" << hex(set.calibration_inclination_deg) << "u), ";
      write_stored(out, set.correction);
      out << "},\n";
    }
    out << "    }},\n";
  }
  out << "}};\n\n";
  out << "inline constexpr std::array<StoredTemperatureTable, temperature_table_count> "
         "temperature_tables = {{\n";
  for (const StoredTemperatureTable& t : stored_temperature_tables()) {
    out << "    {{\n";
    for (const auto& set : t) {
      out << "        {std::bit_cast<float>(0x" << hex(set.calibration_temperature_c)
          << "u), std::bit_cast<float>(0x" << hex(set.calibration_inclination_deg) << "u), ";
      write_stored(out, set.correction);
      out << "},\n";
    }
    out << "    }},\n";
  }
  out << "}};\n\n";
  const std::vector<ReadingBits> rs = readings();
  out << "inline constexpr std::array<ReadingBits, " << rs.size() << "> readings = {{\n";
  for (const ReadingBits& r : rs) {
    out << "    {0x" << hex(r[0]) << "u, 0x" << hex(r[1]) << "u, 0x" << hex(r[2]) << "u},\n";
  }
  out << "}};\n\n}  // namespace balcal::firmware::cases\n";
  std::ofstream file(path);
  file << out.str();
  file.close();
  if (!file) {
    std::fprintf(stderr, "firmware_host_cases: cannot write %s\n", path);
    return 1;
  }
  return 0;
}

// --- compare --------------------------------------------------------------------------------

struct Fields {
  std::vector<std::string> f;
};

Fields split(const std::string& line) {
  Fields r;
  std::istringstream s(line);
  std::string w;
  while (s >> w) r.f.push_back(w);
  return r;
}

float float_of(const std::string& h) {
  return std::bit_cast<float>(static_cast<std::uint32_t>(std::stoul(h, nullptr, 16)));
}

bool same_float(const std::string& a, const std::string& b) {
  const float x = float_of(a);
  const float y = float_of(b);
  return a == b || (std::isnan(x) && std::isnan(y));
}

/// |a − b| in degrees, NaN-aware (both NaN: 0; one NaN: infinity); toolfaces wrapped.
double angle_difference(const std::string& a, const std::string& b, bool toolface) {
  const double x = float_of(a);
  const double y = float_of(b);
  if (std::isnan(x) || std::isnan(y)) {
    return std::isnan(x) && std::isnan(y) ? 0.0 : std::numeric_limits<double>::infinity();
  }
  return std::abs(toolface ? balcal::wrap_deg_180(x - y) : x - y);
}

/// The spacing of floats at angle `a` (degrees).
double ulp_deg(const std::string& a) {
  const float x = std::abs(float_of(a));
  return std::isfinite(x) ? double(std::nextafter(x, std::numeric_limits<float>::infinity()) - x)
                          : 0.0;
}

/// The comparison's figures of one entry point (R lines) or generated header (G lines).
struct Agreement {
  std::string name;
  int compared = 0;
  int same_i = 0;
  int same_t = 0;
  double worst_i = 0;
  double worst_t = 0;
  double worst_i_ulp = 0;
  double worst_t_ulp = 0;
};

int compare(const char* path) {
  // What the two sides compute with the same operations on the same bits must be bit-identical:
  // the corrected vector C·M (for a table and a generated header, that of the first pass: the
  // matrices interpolated at the table's middle, the rule applied), the sector chosen, the status
  // and, for a table and a generated header, the iteration's passes, range and convergence, and
  // for a temperature table and a generated header over temperature the temperature range
  // (inside, clamped, non-finite)
  // (required equal; each pass interpolates at the inclination of the one before, which comes
  // from the C library).
  // The angles come from each side's C library (glibc's atan2f and hypotf on the host, newlib's
  // on the target), each within about an ulp of the true value: they agree within 1e-5°, or
  // 2 ulp of the angle where float's spacing is coarser than 5e-6° (I ≥ 64°, T ≥ 64°).
  constexpr double tolerance_deg = 1e-5;
  constexpr double tolerance_ulp = 2;
  std::ifstream file(path);
  if (!file) {
    std::fprintf(stderr, "firmware_host_cases: cannot read %s\n", path);
    return 1;
  }
  std::vector<std::string> target;
  bool ended = false;
  for (std::string line; std::getline(file, line);) {
    if (line.rfind("R ", 0) == 0 || line.rfind("G ", 0) == 0) target.push_back(line);
    if (line.rfind("END", 0) == 0) ended = true;
  }
  const std::vector<std::string> host = host_lines();
  int failures = 0;
  const auto fail = [&](const std::string& what, const std::string& h, const std::string& t) {
    if (++failures <= 20) {
      std::fprintf(stderr, "%s:\n  host:   %s\n  target: %s\n", what.c_str(), h.c_str(), t.c_str());
    }
  };
  if (!ended) fail("the target's output has no END line (it stopped early)", "", "");
  if (target.size() != host.size()) {
    fail("the target wrote " + std::to_string(target.size()) + " results, the host " +
             std::to_string(host.size()),
         "", "");
  }
  std::vector<Agreement> rows;
  for (const char* name : balcal::firmware::entry_names) rows.push_back({name});
  for (const char* format : balcal::firmware::generated_formats) {
    rows.push_back({std::string("generated ") + format});
  }
  const std::size_t n = std::min(target.size(), host.size());
  for (std::size_t k = 0; k < n; ++k) {
    const Fields h = split(host[k]);
    const Fields t = split(target[k]);
    if (h.f.size() != t.f.size() || h.f.size() < 3 || h.f[0] != t.f[0] || h.f[1] != t.f[1] ||
        h.f[2] != t.f[2]) {
      fail("result " + std::to_string(k) + ": different case", host[k], target[k]);
      continue;
    }
    if (h.f.size() != 14) {
      if (host[k] != target[k]) fail("result " + std::to_string(k), host[k], target[k]);
      continue;
    }
    const bool same_vector =
        same_float(h.f[3], t.f[3]) && same_float(h.f[4], t.f[4]) && same_float(h.f[5], t.f[5]);
    if (!same_vector) fail("corrected vector not bit-identical", host[k], target[k]);
    if (h.f[6] != t.f[6]) fail("different sector", host[k], target[k]);
    if (h.f[9] != t.f[9] || h.f[10] != t.f[10] || h.f[12] != t.f[12]) {
      fail("different passes, range or convergence", host[k], target[k]);
    }
    if (h.f[11] != t.f[11]) fail("different temperature range", host[k], target[k]);
    if (h.f[13] != t.f[13]) fail("different status", host[k], target[k]);
    std::size_t row = rows.size();
    if (h.f[0] == "G") {
      const auto& formats = balcal::firmware::generated_formats;
      const auto* format = std::find(formats.begin(), formats.end(), h.f[1]);
      row = static_cast<std::size_t>(balcal::firmware::entry_count + (format - formats.begin()));
    } else if (const int e = std::stoi(h.f[1]); e >= 0 && e < balcal::firmware::entry_count) {
      row = static_cast<std::size_t>(e);
    }
    if (row >= rows.size()) {
      fail("unknown entry", host[k], target[k]);
      continue;
    }
    const double di = angle_difference(h.f[7], t.f[7], false);
    const double dt = h.f[13] == "0" ? angle_difference(h.f[8], t.f[8], true) : 0.0;
    if (!(di <= std::max(tolerance_deg, tolerance_ulp * ulp_deg(h.f[7])))) {
      fail("inclination differs by more than max(1e-5 deg, 2 ulp)", host[k], target[k]);
    }
    if (!(dt <= std::max(tolerance_deg, tolerance_ulp * ulp_deg(h.f[8])))) {
      fail("toolface differs by more than max(1e-5 deg, 2 ulp)", host[k], target[k]);
    }
    Agreement& a = rows[row];
    ++a.compared;
    a.same_i += same_float(h.f[7], t.f[7]) ? 1 : 0;
    a.same_t += same_float(h.f[8], t.f[8]) ? 1 : 0;
    a.worst_i = std::max(a.worst_i, di);
    a.worst_t = std::max(a.worst_t, dt);
    a.worst_i_ulp = std::max(a.worst_i_ulp, di / std::max(ulp_deg(h.f[7]), 1e-30));
    a.worst_t_ulp = std::max(a.worst_t_ulp, dt / std::max(ulp_deg(h.f[8]), 1e-30));
  }
  std::printf(
      "entry                      results  I bit-identical  T bit-identical  max |dI| (deg, ulp)  "
      "max |dT| (deg, ulp)\n");
  for (const Agreement& a : rows) {
    std::printf("%-26s %7d  %15d  %15d  %10.3g %8.2g  %10.3g %8.2g\n", a.name.c_str(), a.compared,
                a.same_i, a.same_t, a.worst_i, a.worst_i_ulp, a.worst_t, a.worst_t_ulp);
  }
  if (failures > 0) {
    std::fprintf(stderr, "firmware_host_cases: the target disagrees with the host (%d failures)\n",
                 failures);
    return 1;
  }
  std::printf(
      "the target agrees with the host: %zu results, corrected vectors, sectors, statuses and "
      "the tables' passes and temperature ranges bit-identical\n",
      n);
  return 0;
}

// --- precision ------------------------------------------------------------------------------

int precision() {
  // The near-vertical range: I from 0.05° to 5° in steps of 0.05°, T from 0° to 359.9° in steps
  // of 0.1°: 360 000 readings per entry point, made in double and rounded to float; a
  // temperature table at precision_temperature_c, between its rows.
  constexpr double precision_temperature_c = 60.0;
  const std::vector<balcal::Correction<double>> d = double_corrections();
  const auto stored = stored_corrections();
  const std::vector<DoubleTable> dt_tables = double_tables();
  const auto stored_t = stored_tables();
  const std::vector<DoubleTemperatureTable> dtt_tables = double_temperature_tables();
  const auto stored_tt = stored_temperature_tables();
  std::printf(
      "| entry point | max \\|dI\\| (°) | max \\|dT\\| (°) | at I (°) | float picks another "
      "sector | max \\|dT\\| there (°) |\n");
  std::printf("|---|---|---|---|---|---|\n");
  for (int e = 0; e < balcal::firmware::entry_count; ++e) {
    const bool table = balcal::firmware::is_table(static_cast<Entry>(e));
    const bool temperature_table = balcal::firmware::is_temperature_table(static_cast<Entry>(e));
    std::optional<balcal::Correction<float>> cf;
    balcal::CorrectionTable<float, table_set_count> tf;
    const DoubleTable* td = nullptr;
    balcal::firmware::FirmwareTemperatureTable ttf;
    const DoubleTemperatureTable* ttd = nullptr;
    constexpr auto tc_f = static_cast<float>(precision_temperature_c);
    std::optional<balcal::Correction<double>> first_d;
    if (temperature_table) {
      const auto t = static_cast<std::size_t>(e - 1 - correction_count - table_count);
      ttd = &dtt_tables[t];
      first_d = ttd->at(precision_temperature_c, ttd->mid_inclination_deg()).correction;
      if (!balcal::firmware::make_temperature_table<float>(stored_tt[t], ttf)) {
        std::fprintf(stderr, "firmware_host_cases: stored temperature table %zu refused\n", t);
        return 1;
      }
      cf = ttf.at(tc_f, ttf.mid_inclination_deg()).correction;
    } else if (table) {
      const auto t = static_cast<std::size_t>(e - 1 - correction_count);
      td = &dt_tables[t];
      first_d = td->at(td->mid_inclination_deg()).correction;
      if (!balcal::firmware::make_table<float>(stored_t[t], tf)) {
        std::fprintf(stderr, "firmware_host_cases: stored table %zu refused\n", t);
        return 1;
      }
      cf = tf.at(tf.mid_inclination_deg()).correction;
    } else if (e > 0) {
      cf = balcal::firmware::correction_of(stored[static_cast<std::size_t>(e - 1)]).correction;
    }
    double worst_i = 0;
    double worst_t = 0;
    double worst_t_at = 0;
    double worst_t_flipped = 0;
    long flips = 0;
    for (int ii = 1; ii <= 100; ++ii) {
      const double inc = 0.05 * ii;
      for (int tt = 0; tt < 3600; ++tt) {
        const balcal::Vector3<double> m = sensor(balcal::gravity_vector_deg(inc, 0.1 * tt));
        const balcal::Vector3<float> mf = m.cast<float>();
        balcal::AttitudeDeg<double> ad{};
        balcal::AttitudeDeg<float> af{};
        bool flipped = false;
        if (e == 0) {
          ad = balcal::solve_attitude_deg(m);
          af = balcal::solve_attitude_deg(mf);
        } else if (temperature_table) {
          flipped = first_d->sector_of(m) != cf->sector_of(mf);
          flips += flipped ? 1 : 0;
          const balcal::TemperatureTableAttitude<double> a =
              balcal::solve(*ttd, m, precision_temperature_c);
          const balcal::TemperatureTableAttitude<float> b = balcal::solve(ttf, mf, tc_f);
          ad = {a.inclination_deg, a.toolface_deg, a.status};
          af = {b.inclination_deg, b.toolface_deg, b.status};
        } else if (table) {
          // The sector of the first pass (the correction at the table's middle).
          flipped = first_d->sector_of(m) != cf->sector_of(mf);
          flips += flipped ? 1 : 0;
          const balcal::TableAttitude<double> a = balcal::solve(*td, m);
          const balcal::TableAttitude<float> b = balcal::solve(tf, mf);
          ad = {a.inclination_deg, a.toolface_deg, a.status};
          af = {b.inclination_deg, b.toolface_deg, b.status};
        } else {
          const balcal::Correction<double>& c = d[static_cast<std::size_t>(e - 1)];
          flipped = c.sector_of(m) != cf->sector_of(mf);
          flips += flipped ? 1 : 0;
          ad = balcal::solve_attitude_deg(c.apply(m));
          af = balcal::solve_attitude_deg(cf->apply(mf));
        }
        if (!ad.toolface_valid() || !af.toolface_valid()) {
          std::fprintf(stderr, "firmware_host_cases: toolface undefined at I = %g\n", inc);
          return 1;
        }
        worst_i = std::max(worst_i, std::abs(double(af.inclination_deg) - ad.inclination_deg));
        const double dt = std::abs(balcal::wrap_deg_180(double(af.toolface_deg) - ad.toolface_deg));
        if (flipped) {
          worst_t_flipped = std::max(worst_t_flipped, dt);
        } else if (dt > worst_t) {
          worst_t = dt;
          worst_t_at = inc;
        }
      }
    }
    char flipped_text[32] = "";
    if (flips > 0) std::snprintf(flipped_text, sizeof flipped_text, "%.2g", worst_t_flipped);
    std::printf("| %s | %.2g | %.2g | %.2f | %ld of 360000 | %s |\n",
                balcal::firmware::entry_names[e], worst_i, worst_t, worst_t_at, flips,
                flipped_text);
  }
  return 0;
}

int usage() {
  std::fprintf(stderr, "usage: firmware_host_cases data FILE | print | compare FILE | precision\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return usage();
  const std::string command = argv[1];
  if (command == "data" && argc == 3) return write_data(argv[2]);
  if (command == "compare" && argc == 3) return compare(argv[2]);
  if (command == "print" && argc == 2) {
    for (const std::string& line : host_lines()) std::printf("%s\n", line.c_str());
    return 0;
  }
  if (command == "precision" && argc == 2) return precision();
  return usage();
}
