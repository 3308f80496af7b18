#pragma once
/// \file firmware_cases.hpp
/// The fixed cases the firmware test runs on the Cortex-M4F (target_main.cpp) and on the host
/// (host_cases.cpp), the same code on both: every entry point of firmware_path.hpp on every
/// reading. Each result is one line of text, floats as IEEE-754 bit patterns:
///   R <entry> <case> <Gx> <Gy> <Gz> <sector> <I_deg> <T_deg> <passes> <range>
///     <temperature_range> <converged> <status>
/// (case the reading's index, for a temperature table reading·temperature_cases + k at
/// solve_temperatures_c[k]; G the corrected vector, sector −1 for the combined matrix; for a
/// table G and sector of the first pass, passes, range (TableRange value) and converged (0/1) of
/// the iteration, 0 0 0 elsewhere; temperature_range the TemperatureRange value, 0 elsewhere;
/// status the AttitudeStatus value), or `R <entry> -1 invalid` when a stored correction is
/// refused. The generated firmware headers' results (generated_applier.h) are lines
///   G <format> <case> <Gx> <Gy> <Gz> -1 <I_deg> <T_deg> <passes> <range> <temperature_range>
///     <converged> <status>
/// (format one of generated_formats; for a header over temperature case
/// reading·temperature_cases + k, as for a temperature table).

#include <bit>
#include <cstdint>
#include <limits>
#include <span>

#include "firmware_path.hpp"
#include "generated_applier.h"

namespace balcal::firmware {

/// A reading stored as the bit patterns of its three floats.
using ReadingBits = std::array<std::uint32_t, 3>;

/// The stored sets of one table.
using StoredTable = std::array<StoredTableSet<float>, table_set_count>;

/// The stored sets of one temperature table.
using StoredTemperatureTable =
    std::array<StoredTemperatureSet<float>, temperature_count * temperature_set_count>;

/// The temperatures each reading is solved at through a temperature table, °C (the tables' are
/// 25, 85 and 150 °C, host_cases.cpp, and so are the generated headers', firmware_tests.cmake):
/// below the range (clamped_below), at its ends and at the middle row (inside, one row's own
/// matrices), between rows (interpolated), above the range (clamped_above), NaN (non_finite).
inline constexpr std::array<float, 8> solve_temperatures_c = {
    -20.0f, 25.0f, 60.0f, 85.0f, 110.0f, 150.0f, 175.0f, std::numeric_limits<float>::quiet_NaN()};
inline constexpr int temperature_cases = static_cast<int>(solve_temperatures_c.size());

[[nodiscard]] inline Vector3<float> reading_of(const ReadingBits& b) noexcept {
  return {std::bit_cast<float>(b[0]), std::bit_cast<float>(b[1]), std::bit_cast<float>(b[2])};
}

namespace detail {

template <Entry e, class Emit, class Invoke>
void run_on_readings(const Correction<float>& correction, std::span<const ReadingBits> readings,
                     Emit& emit, Invoke& invoke) {
  for (std::size_t i = 0; i < readings.size(); ++i) {
    const Vector3<float> m = reading_of(readings[i]);
    EntryResult<float> r;
    invoke(e, [&] { r = run_entry<e>(correction, m); });
    emit(e, static_cast<int>(i), r);
  }
}

/// The result of a table's solve() on reading m, with the vector and sector of its first pass
/// (correction `first`).
[[nodiscard]] inline EntryResult<float> table_result(const Correction<float>& first,
                                                     const Vector3<float>& m,
                                                     const TableAttitude<float>& a) noexcept {
  EntryResult<float> r;
  r.sector = first.sector_of(m);
  r.corrected = first.apply(m);
  r.attitude = {a.inclination_deg, a.toolface_deg, a.status};
  r.passes = a.passes;
  r.range = static_cast<int>(a.range);
  r.converged = a.converged;
  return r;
}

template <Entry e, class Emit, class Invoke>
void run_on_readings(const CorrectionTable<float, table_set_count>& table,
                     std::span<const ReadingBits> readings, Emit& emit, Invoke& invoke) {
  // The first pass's correction, at the middle of the table: the same operations on both sides
  // (the later passes interpolate at an inclination from each side's atan2f).
  const Correction<float> first = table.at(table.mid_inclination_deg()).correction;
  for (std::size_t i = 0; i < readings.size(); ++i) {
    const Vector3<float> m = reading_of(readings[i]);
    TableAttitude<float> a{};
    invoke(e, [&] { a = run_table_entry<e>(table, m); });
    emit(e, static_cast<int>(i), table_result(first, m, a));
  }
}

template <Entry e, class Emit, class Invoke>
void run_on_readings(const FirmwareTemperatureTable& table, std::span<const ReadingBits> readings,
                     Emit& emit, Invoke& invoke) {
  for (std::size_t i = 0; i < readings.size(); ++i) {
    const Vector3<float> m = reading_of(readings[i]);
    for (int k = 0; k < temperature_cases; ++k) {
      const float t = solve_temperatures_c[static_cast<std::size_t>(k)];
      // The first pass's correction, at the middle inclination and the reading's temperature.
      const Correction<float> first = table.at(t, table.mid_inclination_deg()).correction;
      TemperatureTableAttitude<float> a{};
      invoke(e, [&] { a = run_temperature_table_entry<e>(table, m, t); });
      EntryResult<float> r = table_result(first, m, a);
      r.temperature_range = static_cast<int>(a.temperature_range);
      emit(e, static_cast<int>(i) * temperature_cases + k, r);
    }
  }
}

}  // namespace detail

/// The generated firmware headers, in the order of their results (run_generated_cases): the
/// tables over inclination of `--format cpp` and `c`, then those over temperature × inclination.
inline constexpr std::array<const char*, 4> generated_formats = {"cpp", "c", "temperature_cpp",
                                                                 "temperature_c"};

/// Runs the generated firmware headers' appliers on every reading (generated_applier.h), those
/// over temperature at every solve_temperatures_c; emit(format, case, balcal_generated_result)
/// for each result, in the order of generated_formats.
template <class Emit>
void run_generated_cases(std::span<const ReadingBits> readings, Emit&& emit) {
  for (std::size_t i = 0; i < readings.size(); ++i) {
    const Vector3<float> m = reading_of(readings[i]);
    emit(generated_formats[0], static_cast<int>(i), balcal_generated_cpp_run(m.data()));
    emit(generated_formats[1], static_cast<int>(i), balcal_generated_c_run(m.data()));
  }
  for (std::size_t i = 0; i < readings.size(); ++i) {
    const Vector3<float> m = reading_of(readings[i]);
    for (int k = 0; k < temperature_cases; ++k) {
      const float t = solve_temperatures_c[static_cast<std::size_t>(k)];
      const int index = static_cast<int>(i) * temperature_cases + k;
      emit(generated_formats[2], index, balcal_generated_temperature_cpp_run(m.data(), t));
      emit(generated_formats[3], index, balcal_generated_temperature_c_run(m.data(), t));
    }
  }
}

/// Calls f() directly: run_cases()'s default way of calling an entry point.
struct DirectCall {
  template <class F>
  void operator()(Entry, F&& f) const {
    f();
  }
};

/// Runs every entry point on every reading; emit(entry, reading index, EntryResult<float>) for
/// each result, emit_invalid(entry) for a stored correction or table that is refused.
/// `stored` holds the corrections in BALCAL_FIRMWARE_CORRECTIONS order, `tables` the tables in
/// BALCAL_FIRMWARE_TABLES order, `temperature_tables` those in
/// BALCAL_FIRMWARE_TEMPERATURE_TABLES order. invoke(entry, f) makes each call, f() (the target
/// measures the stack there).
template <class Emit, class EmitInvalid, class Invoke = DirectCall>
void run_cases(std::span<const StoredCorrection<float>, correction_count> stored,
               std::span<const StoredTable, table_count> tables,
               std::span<const StoredTemperatureTable, temperature_table_count> temperature_tables,
               std::span<const ReadingBits> readings, Emit&& emit, EmitInvalid&& emit_invalid,
               Invoke&& invoke = {}) {
  detail::run_on_readings<Entry::attitude>(Correction<float>{}, readings, emit, invoke);
  std::size_t index = 0;
#define BALCAL_FIRMWARE_RUN(name, design)                                          \
  if (const CalibrationResult<float> c = correction_of(stored[index++]); c.ok()) { \
    detail::run_on_readings<Entry::name>(*c.correction, readings, emit, invoke);   \
  } else {                                                                         \
    emit_invalid(Entry::name);                                                     \
  }
  BALCAL_FIRMWARE_CORRECTIONS(BALCAL_FIRMWARE_RUN)
#undef BALCAL_FIRMWARE_RUN
  using Table = CorrectionTable<float, table_set_count>;
#define BALCAL_FIRMWARE_RUN_TABLE_OF(name, TableType, make, stored_tables) \
  {                                                                        \
    TableType table;                                                       \
    if (make<float>(stored_tables[index++], table)) {                      \
      detail::run_on_readings<Entry::name>(table, readings, emit, invoke); \
    } else {                                                               \
      emit_invalid(Entry::name);                                           \
    }                                                                      \
  }
#define BALCAL_FIRMWARE_RUN_TABLE(name, design) \
  BALCAL_FIRMWARE_RUN_TABLE_OF(name, Table, make_table, tables)
#define BALCAL_FIRMWARE_RUN_TEMPERATURE_TABLE(name, design)                            \
  BALCAL_FIRMWARE_RUN_TABLE_OF(name, FirmwareTemperatureTable, make_temperature_table, \
                               temperature_tables)
  index = 0;
  BALCAL_FIRMWARE_TABLES(BALCAL_FIRMWARE_RUN_TABLE)
  index = 0;
  BALCAL_FIRMWARE_TEMPERATURE_TABLES(BALCAL_FIRMWARE_RUN_TEMPERATURE_TABLE)
#undef BALCAL_FIRMWARE_RUN_TEMPERATURE_TABLE
#undef BALCAL_FIRMWARE_RUN_TABLE
#undef BALCAL_FIRMWARE_RUN_TABLE_OF
}

}  // namespace balcal::firmware
