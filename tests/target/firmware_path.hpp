#pragma once
/// \file firmware_path.hpp
/// The firmware path the Cortex-M4F build compiles and runs (docs/firmware.md): a correction
/// rebuilt from matrices stored in flash, applied to a raw reading, the attitude solved, in
/// float. Compiled for the target (tests/target/CMakeLists.txt) and for the host
/// (tests/target/host_cases.cpp), which checks the target's results against its own.
///
/// Adding an entry point for a combine rule is one line in BALCAL_FIRMWARE_CORRECTIONS below. A
/// new kind of object (e.g. a correction table) needs its own branch in run_entry() as well.

#include <array>
#include <cmath>
#include <optional>

#include "balcal/attitude.hpp"
#include "balcal/correction.hpp"
#include "balcal/design.hpp"

/// The corrections of the firmware path, one entry point each: X(name, design), `design` the
/// design (double, calibration inclination `ic`) the host calibrates for it, whose rule the
/// correction has. The designs are the generic equiangular ones, EABC's twelve
/// positions: four triplets averaged (mean) or one per quadrant (sector), all twelve by least
/// squares.
#define BALCAL_FIRMWARE_CORRECTIONS(X)                                                           \
  X(mean, ::balcal::equiangular_design<double>(ic, 12, 0.5, 3, ::balcal::CombineRule::mean))     \
  X(sector, ::balcal::equiangular_design<double>(ic, 12, 0.5, 3, ::balcal::CombineRule::sector)) \
  X(least_squares,                                                                               \
    ::balcal::equiangular_design<double>(ic, 12, 0.5, 12, ::balcal::CombineRule::least_squares))

namespace balcal::firmware {

/// The entry points: `attitude` solves the raw reading itself, the others correct it first.
enum class Entry {
  attitude,
#define BALCAL_FIRMWARE_ENUM(name, design) name,
  BALCAL_FIRMWARE_CORRECTIONS(BALCAL_FIRMWARE_ENUM)
#undef BALCAL_FIRMWARE_ENUM
};

inline constexpr const char* entry_names[] = {"attitude",
#define BALCAL_FIRMWARE_NAME(name, design) #name,
                                              BALCAL_FIRMWARE_CORRECTIONS(BALCAL_FIRMWARE_NAME)
#undef BALCAL_FIRMWARE_NAME
};

inline constexpr int entry_count = static_cast<int>(sizeof(entry_names) / sizeof(entry_names[0]));

/// What a firmware keeps in flash for one correction: the rule, the sector geometry and the
/// matrices, row-major (matrix[3·row + column]), in the scalar it computes with.
template <class Scalar>
struct StoredCorrection {
  CombineRule rule = CombineRule::mean;
  int group_count = 0;  ///< 0 for least squares
  Scalar sector_origin_deg = 0;
  std::array<Scalar, 9> matrix{};
  std::array<std::array<Scalar, 9>, max_design_groups> group_matrices{};
};

struct FromStoredMatrices {};

}  // namespace balcal::firmware

namespace balcal::detail {

/// Stand-in for the library's Correction-from-stored-matrices factory (issue 14), which this
/// branch does not have yet: Correction befriends every CorrectionBuilder, so this one may set
/// its fields. When the factory exists, firmware::make_correction() calls it instead.
template <>
struct CorrectionBuilder<firmware::FromStoredMatrices> {
  template <class Scalar>
  [[nodiscard]] static std::optional<Correction<Scalar>> build(
      const firmware::StoredCorrection<Scalar>& s) noexcept {
    const auto to_matrix = [](const std::array<Scalar, 9>& a) {
      Matrix3<Scalar> m;
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) m(r, c) = a[static_cast<std::size_t>(3 * r + c)];
      }
      return m;
    };
    const bool grouped = s.rule != CombineRule::least_squares;
    if (grouped ? (s.group_count < 1 || s.group_count > max_design_groups) : s.group_count != 0)
      return std::nullopt;
    Correction<Scalar> c;
    c.rule_ = s.rule;
    c.group_count_ = s.group_count;
    c.sector_origin_deg_ = s.sector_origin_deg;
    c.matrix_ = to_matrix(s.matrix);
    if (!c.matrix_.allFinite()) return std::nullopt;
    for (int g = 0; g < s.group_count; ++g) {
      c.groups_[static_cast<std::size_t>(g)] =
          to_matrix(s.group_matrices[static_cast<std::size_t>(g)]);
      if (!c.groups_[static_cast<std::size_t>(g)].allFinite()) return std::nullopt;
    }
    return c;
  }
};

}  // namespace balcal::detail

namespace balcal::firmware {

/// The correction of stored matrices, or nullopt when they are not finite or the group count
/// does not fit the rule.
template <class Scalar>
[[nodiscard]] std::optional<Correction<Scalar>> make_correction(
    const StoredCorrection<Scalar>& stored) noexcept {
  return detail::CorrectionBuilder<FromStoredMatrices>::build(stored);
}

/// The result of one entry point on one reading: the corrected vector, the matrix chosen
/// (sector index, −1 for the combined matrix) and the attitude.
template <class Scalar>
struct EntryResult {
  Vector3<Scalar> corrected;
  int sector = -1;
  AttitudeDeg<Scalar> attitude;
};

/// Entry point `e` on raw reading M: the attitude of M itself (attitude) or of correction·M.
/// Not inlined, so that its code and stack are its own in the image.
template <Entry e, class Scalar>
[[gnu::noinline]] EntryResult<Scalar> run_entry(const Correction<Scalar>& correction,
                                                const Vector3<Scalar>& M) noexcept {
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

}  // namespace balcal::firmware
