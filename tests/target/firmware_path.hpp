#pragma once
/// \file firmware_path.hpp
/// The firmware path the Cortex-M4F build compiles and runs (docs/firmware.md): corrections
/// rebuilt from matrices stored in flash (balcal::correction_from_matrices), applied to a raw
/// reading with every combine rule, a correction table over inclination solved
/// (balcal::solve(table, M)), a table over temperature × inclination solved
/// (balcal::solve(table, M, temperature_c)), the attitude solved, in float. Compiled for the target
/// (tests/target/CMakeLists.txt) and for the host (tests/target/host_cases.cpp), which checks
/// the target's results against its own.
///
/// Adding an entry point for a combine rule is one line in BALCAL_FIRMWARE_CORRECTIONS, for a
/// correction table one line in BALCAL_FIRMWARE_TABLES, for a temperature table one line in
/// BALCAL_FIRMWARE_TEMPERATURE_TABLES: the cases, the host comparison, the
/// size images and the table of docs/firmware.md follow.

#include <array>
#include <cmath>
#include <span>

#include "balcal/attitude.hpp"
#include "balcal/correction.hpp"
#include "balcal/correction_table.hpp"
#include "balcal/design.hpp"
#include "balcal/temperature_table.hpp"

/// The corrections of the firmware path, one entry point each: X(name, design), `design` the
/// design (double, calibration inclination `ic`) the host calibrates for it, whose rule the
/// correction has. The designs are the generic equiangular ones of EABC's twelve positions:
/// four triplets averaged (mean), one per quadrant (sector), one per quadrant blended within 8°
/// of the quadrant edges (blend), all twelve by least squares.
#define BALCAL_FIRMWARE_CORRECTIONS(X)                                                           \
  X(mean, ::balcal::equiangular_design<double>(ic, 12, 0.5, 3, ::balcal::CombineRule::mean))     \
  X(sector, ::balcal::equiangular_design<double>(ic, 12, 0.5, 3, ::balcal::CombineRule::sector)) \
  X(blend, ::balcal::equiangular_design<double>(ic, 12, 0.5, 3, ::balcal::CombineRule::blend))   \
  X(least_squares,                                                                               \
    ::balcal::equiangular_design<double>(ic, 12, 0.5, 12, ::balcal::CombineRule::least_squares))

/// The correction tables of the firmware path, one entry point each: X(name, design), the design
/// calibrated at each of the table's table_set_count inclinations (host_cases.cpp), solved with
/// balcal::solve(table, M). The blend rule: its path holds the sector choice and the blend.
#define BALCAL_FIRMWARE_TABLES(X) \
  X(table_blend, ::balcal::equiangular_design<double>(ic, 12, 0.5, 3, ::balcal::CombineRule::blend))

/// The temperature tables of the firmware path, one entry point each: X(name, design), the design
/// calibrated at each of the table's temperature_count temperatures × temperature_set_count
/// inclinations (host_cases.cpp), solved with balcal::solve(table, M, temperature_c), with the
/// interpolation in temperature and inclination: EABC-blend (the sector choice and the blend) and
/// EABC (each quadrant's matrix in its quadrant, the paper's rule).
#define BALCAL_FIRMWARE_TEMPERATURE_TABLES(X)                         \
  X(temperature_table_blend, ::balcal::eabc_blend_design<double>(ic)) \
  X(temperature_table_sector, ::balcal::eabc_design<double>(ic))

namespace balcal::firmware {

/// The entry points: `attitude` solves the raw reading itself, the corrections correct it
/// first, the tables solve it through a correction table.
enum class Entry {
  attitude,
#define BALCAL_FIRMWARE_ENUM(name, design) name,
  BALCAL_FIRMWARE_CORRECTIONS(BALCAL_FIRMWARE_ENUM) BALCAL_FIRMWARE_TABLES(BALCAL_FIRMWARE_ENUM)
      BALCAL_FIRMWARE_TEMPERATURE_TABLES(BALCAL_FIRMWARE_ENUM)
#undef BALCAL_FIRMWARE_ENUM
};

inline constexpr const char* entry_names[] = {
    "attitude",
#define BALCAL_FIRMWARE_NAME(name, design) #name,
    BALCAL_FIRMWARE_CORRECTIONS(BALCAL_FIRMWARE_NAME) BALCAL_FIRMWARE_TABLES(BALCAL_FIRMWARE_NAME)
        BALCAL_FIRMWARE_TEMPERATURE_TABLES(BALCAL_FIRMWARE_NAME)
#undef BALCAL_FIRMWARE_NAME
};

inline constexpr int entry_count = static_cast<int>(sizeof(entry_names) / sizeof(entry_names[0]));

#define BALCAL_FIRMWARE_COUNT(name, design) +1
/// The number of stored corrections (one per BALCAL_FIRMWARE_CORRECTIONS entry), of tables and
/// of temperature tables.
inline constexpr int correction_count = 0 BALCAL_FIRMWARE_CORRECTIONS(BALCAL_FIRMWARE_COUNT);
inline constexpr int table_count = 0 BALCAL_FIRMWARE_TABLES(BALCAL_FIRMWARE_COUNT);
inline constexpr int temperature_table_count =
    0 BALCAL_FIRMWARE_TEMPERATURE_TABLES(BALCAL_FIRMWARE_COUNT);
#undef BALCAL_FIRMWARE_COUNT

/// The calibration sets of each table.
inline constexpr int table_set_count = 4;

/// The calibration temperatures of each temperature table, and the inclinations at each.
inline constexpr int temperature_count = 3;
inline constexpr int temperature_set_count = 2;

/// The temperature table of the firmware path.
using FirmwareTemperatureTable = TemperatureTable<float, temperature_count, temperature_set_count>;

/// Whether entry point e solves through a table over inclination (else through a temperature
/// table, one correction, or none).
[[nodiscard]] constexpr bool is_table(Entry e) noexcept {
  return static_cast<int>(e) > correction_count &&
         static_cast<int>(e) <= correction_count + table_count;
}

/// Whether entry point e solves through a table over temperature × inclination.
[[nodiscard]] constexpr bool is_temperature_table(Entry e) noexcept {
  return static_cast<int>(e) > correction_count + table_count;
}

/// What a firmware keeps in flash for one correction: the rule, the sector geometry and the
/// matrices, row-major (matrix[3·row + column]), in the scalar it computes with; plain data, so
/// that it is a constant in flash (Eigen's matrices are not constexpr).
template <class Scalar>
struct StoredCorrection {
  CombineRule rule = CombineRule::mean;
  int group_count = 0;  ///< 0 for least squares
  Scalar sector_origin_deg = 0;
  Scalar blend_half_width_deg = 0;  ///< blend rule only
  std::array<Scalar, 9> matrix{};   ///< least squares only
  std::array<std::array<Scalar, 9>, max_design_groups> group_matrices{};
};

/// One set of a stored table: a correction and the inclination it was calibrated at, degrees.
template <class Scalar>
struct StoredTableSet {
  Scalar calibration_inclination_deg = 0;
  StoredCorrection<Scalar> correction;
};

/// One set of a stored temperature table: a correction and the temperature (°C) and inclination
/// (degrees) it was calibrated at.
template <class Scalar>
struct StoredTemperatureSet {
  Scalar calibration_temperature_c = 0;
  Scalar calibration_inclination_deg = 0;
  StoredCorrection<Scalar> correction;
};

/// The library's StoredMatrices of a stored correction (no figures stored: the library computes
/// those of the matrices themselves).
template <class Scalar>
[[nodiscard]] StoredMatrices<Scalar> matrices_of(const StoredCorrection<Scalar>& s) noexcept {
  const auto to_matrix = [](const std::array<Scalar, 9>& a) {
    Matrix3<Scalar> m;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) m(r, c) = a[static_cast<std::size_t>(3 * r + c)];
    }
    return m;
  };
  StoredMatrices<Scalar> m;
  m.rule = s.rule;
  m.group_count = s.group_count;
  m.sector_origin_deg = s.sector_origin_deg;
  m.blend_half_width_deg = s.blend_half_width_deg;
  m.matrix = to_matrix(s.matrix);
  for (std::size_t g = 0; g < s.group_matrices.size(); ++g) {
    m.groups[g] = to_matrix(s.group_matrices[g]);
  }
  return m;
}

/// The correction of a stored correction: balcal::correction_from_matrices, checked as
/// calibrate() checks (a status, no correction, when the matrices are refused).
template <class Scalar>
[[nodiscard]] CalibrationResult<Scalar> correction_of(const StoredCorrection<Scalar>& s) noexcept {
  return correction_from_matrices(matrices_of(s));
}

/// Fills `table` (empty) with the corrections of the stored sets; false when one is refused
/// (correction_from_matrices) or the table does not take it (CorrectionTable::add).
template <class Scalar, int MaxSets>
[[nodiscard]] bool make_table(std::span<const StoredTableSet<Scalar>> sets,
                              CorrectionTable<Scalar, MaxSets>& table) noexcept {
  for (const StoredTableSet<Scalar>& set : sets) {
    const CalibrationResult<Scalar> r = correction_of(set.correction);
    if (!r.ok() || table.add(set.calibration_inclination_deg, *r.correction) != TableStatus::ok)
      return false;
  }
  return true;
}

/// Fills `table` (empty) with the corrections of the stored sets; false when one is refused
/// (correction_from_matrices) or the table does not take it (TemperatureTable::add).
template <class Scalar, int MaxTemperatures, int MaxSets>
[[nodiscard]] bool make_temperature_table(
    std::span<const StoredTemperatureSet<Scalar>> sets,
    TemperatureTable<Scalar, MaxTemperatures, MaxSets>& table) noexcept {
  for (const StoredTemperatureSet<Scalar>& set : sets) {
    const CalibrationResult<Scalar> r = correction_of(set.correction);
    if (!r.ok() || table.add(set.calibration_temperature_c, set.calibration_inclination_deg,
                             *r.correction) != TemperatureTableStatus::ok)
      return false;
  }
  return true;
}

/// The result of one entry point on one reading: the corrected vector, the matrix chosen
/// (sector index, −1 for the combined matrix) and the attitude; for a table, the iteration's
/// passes, range (TableRange) and convergence, with the vector and sector of its first pass
/// (the correction at the table's middle inclination; for a temperature table at the reading's
/// temperature), and for a temperature table where the temperature lay (TemperatureRange).
template <class Scalar>
struct EntryResult {
  Vector3<Scalar> corrected;
  int sector = -1;
  AttitudeDeg<Scalar> attitude;
  int passes = 0;  ///< 0 for an entry point without a table
  int range = 0;
  bool converged = false;
  int temperature_range = 0;  ///< TemperatureRange value; 0 for an entry point without one
};

/// Entry point `e` on raw reading M: the attitude of M itself (attitude) or of correction·M.
/// Not inlined, so that its code and stack are its own in the image.
template <Entry e, class Scalar>
[[gnu::noinline]] EntryResult<Scalar> run_entry(const Correction<Scalar>& correction,
                                                const Vector3<Scalar>& M) noexcept {
  static_assert(!is_table(e));
  EntryResult<Scalar> r;
  if constexpr (e == Entry::attitude) {
    (void)correction;
    r.corrected = M;
  } else {
    r.sector = correction.sector_of(M);
    r.corrected = correction.apply(M);
  }
  r.attitude = solve_attitude_deg(r.corrected);
  return r;
}

/// Table entry point `e` on raw reading M: balcal::solve(table, M) and nothing else. Not
/// inlined, so that its code and stack are its own in the image.
template <Entry e, class Scalar, int MaxSets>
[[gnu::noinline]] TableAttitude<Scalar> run_table_entry(
    const CorrectionTable<Scalar, MaxSets>& table, const Vector3<Scalar>& M) noexcept {
  static_assert(is_table(e));
  return solve(table, M);
}

/// Temperature table entry point `e` on raw reading M at `temperature_c` (°C):
/// balcal::solve(table, M, temperature_c) and nothing else. Not inlined, so that its code and
/// stack are its own in the image.
template <Entry e, class Scalar, int MaxTemperatures, int MaxSets>
[[gnu::noinline]] TemperatureTableAttitude<Scalar> run_temperature_table_entry(
    const TemperatureTable<Scalar, MaxTemperatures, MaxSets>& table, const Vector3<Scalar>& M,
    Scalar temperature_c) noexcept {
  static_assert(is_temperature_table(e));
  return solve(table, M, temperature_c);
}

}  // namespace balcal::firmware
