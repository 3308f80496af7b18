#pragma once
/// \file design.hpp
/// Calibration designs: the turntable positions (I, T) a method calibrates from, how they are
/// grouped into triplets, and how the triplet matrices are combined (docs/methods.md).
///
/// | method      | positions                        | groups                     | combine       |
/// |-------------|----------------------------------|----------------------------|---------------|
/// | TC          | (90°,0°) x-up, (90°,90°) y-up, (0°,0°) z-up | 1               | mean (of one) |
/// | BC(Ic)      | Ic at T = 45°, 135°, 225°        | 1                          | mean (of one) |
/// | ABC(Ic)     | Ic at T = 45° + 90°n, n = 0..3   | the 4 triplets of 4 points | mean          |
/// | EABC(Ic)    | Ic at T = 15° + 30°n, n = 0..11  | 4 quadrants of 3 points    | sector        |
/// | EABC-blend  | as EABC                          | as EABC                    | blend         |
/// | EABC-mean   | as EABC                          | as EABC                    | mean          |
/// | LS          | any N ≥ 3 positions              | —                          | least squares |

#include <array>
#include <cstddef>
#include <span>

namespace balcal {

/// Most positions a design holds (fixed storage, no heap).
inline constexpr int max_design_positions = 72;
/// Most triplet groups a design holds.
inline constexpr int max_design_groups = 24;

/// EABC-blend's band: ±8° around each quadrant edge, 7° clear of the nearest calibration
/// toolfaces (15° from the edge). Chosen by Monte Carlo on the default error model
/// (docs/methods.md, "Blend"): σ_T within 0.0002° of the best band at every inclination.
inline constexpr double eabc_blend_half_width_deg = 8.0;
/// The blend rule's default band for any equiangular design: its half-width as a fraction of the
/// distance from a sector edge to the nearest calibration position (half a position interval),
/// EABC-blend's 8° of 15°.
inline constexpr double blend_band_fraction = eabc_blend_half_width_deg / 15.0;

/// How a design turns its calibration readings into one correction.
enum class CombineRule {
  mean,    ///< C = mean of the group matrices C_g = W_g·S_g⁻¹ (paper eq. 3)
  sector,  ///< group g corrects the readings whose toolface falls in its sector (paper eq. 17)
  /// As sector, but within blend_half_width_deg of a sector edge the two neighbouring group
  /// matrices are blended (weights linear in the tangent of the distance to the edge), so that
  /// the corrected toolface is continuous in the reading
  blend,
  least_squares,  ///< C = W·Sᵀ(S·Sᵀ)⁻¹ over all positions; no groups
};

[[nodiscard]] constexpr const char* to_string(CombineRule r) noexcept {
  switch (r) {
    case CombineRule::mean: return "mean";
    case CombineRule::sector: return "sector";
    case CombineRule::blend: return "blend";
    case CombineRule::least_squares: return "least squares";
  }
  return "unknown";
}

/// A turntable position: reference inclination and toolface, degrees.
template <class Scalar>
struct Position {
  Scalar inclination_deg;
  Scalar toolface_deg;
};

/// Three indices into a design's positions: the columns of one W and one S (paper eq. 3).
using Triplet = std::array<int, 3>;

/// A calibration design. Plain data, fixed size; build one with the factories below.
template <class Scalar>
struct Design {
  const char* name = "";  ///< "TC", "BC", "ABC", "EABC", "EABC-blend", "EABC-mean", "LS", ...
  std::array<Position<Scalar>, max_design_positions> positions{};
  int position_count = 0;
  std::array<Triplet, max_design_groups> groups{};
  int group_count = 0;  ///< 0 for least squares
  CombineRule rule = CombineRule::mean;
  /// Sector and blend rules: group g corrects toolfaces in
  /// [sector_origin_deg + g·360°/group_count, sector_origin_deg + (g+1)·360°/group_count).
  Scalar sector_origin_deg = 0;
  /// Blend rule only: half-width of the band around each sector edge in which the two
  /// neighbouring group matrices are blended, degrees. calibrate() requires
  /// 0 < blend_half_width_deg < 180°/group_count (half a sector).
  Scalar blend_half_width_deg = 0;

  [[nodiscard]] std::span<const Position<Scalar>> position_span() const noexcept {
    return {positions.data(), static_cast<std::size_t>(position_count)};
  }
  [[nodiscard]] std::span<const Triplet> group_span() const noexcept {
    return {groups.data(), static_cast<std::size_t>(group_count)};
  }
};

/// Traditional correction: x-up (I=90°, T=0°), y-up (90°, 90°), z-up (0°, 0°); W = identity.
template <class Scalar>
[[nodiscard]] Design<Scalar> tc_design() noexcept;

/// Balance correction at calibration inclination Ic (degrees): T = 45°, 135°, 225°.
template <class Scalar>
[[nodiscard]] Design<Scalar> bc_design(Scalar ic_deg) noexcept;

/// Average balance correction: T = 45° + 90°n (n = 0..3) at Ic, the mean of the four matrices of
/// the cyclic triplets {0,1,2}, {1,2,3}, {2,3,0}, {3,0,1}.
template <class Scalar>
[[nodiscard]] Design<Scalar> abc_design(Scalar ic_deg) noexcept;

/// Equiangular interval balance correction (the paper's EABC, eqs. 17–19): T = 15° + 30°n
/// (n = 0..11) at Ic, one triplet per quadrant, each quadrant's matrix applied to the readings
/// in its own quadrant [90°q, 90°q + 90°), the quadrant chosen from the signs of the
/// mean-corrected g_x, g_y (Correction::sector_of()). equiangular_design(Ic, 12, 0.5, 3, sector).
template <class Scalar>
[[nodiscard]] Design<Scalar> eabc_design(Scalar ic_deg) noexcept;

/// EABC with the quadrant matrices blended within ±eabc_blend_half_width_deg of each quadrant
/// edge (CombineRule::blend): the corrected toolface is continuous, and every calibration
/// position (15° from the nearest edge) is still corrected by its own quadrant's matrix alone.
template <class Scalar>
[[nodiscard]] Design<Scalar> eabc_blend_design(Scalar ic_deg) noexcept;

/// EABC's positions and quadrant matrices, combined by their mean (CombineRule::mean): a reading
/// the paper does not use, kept for comparison (docs/methods.md).
template <class Scalar>
[[nodiscard]] Design<Scalar> eabc_mean_design(Scalar ic_deg) noexcept;

/// Least squares over the given positions (at least 3, at most max_design_positions; more are
/// ignored and position_count tells how many were kept).
template <class Scalar>
[[nodiscard]] Design<Scalar> ls_design(std::span<const Position<Scalar>> positions) noexcept;

/// Least squares over EABC's twelve positions at Ic.
template <class Scalar>
[[nodiscard]] Design<Scalar> ls_design(Scalar ic_deg) noexcept;

/// The generic equiangular design: N positions at Ic with toolfaces T_n = (n + phase)·360°/N,
/// grouped into N/group_size consecutive groups; only group_size 3 forms triplet matrices, other
/// sizes give a design without groups (for least squares). Preconditions: 3 ≤ N ≤
/// max_design_positions, N a multiple of group_size, N/group_size ≤ max_design_groups.
/// A violated precondition returns a design with position_count = 0, which calibrate() rejects.
/// The sector origin is phase − 0.5 intervals, so group g covers its own positions' span; the
/// blend rule's half-width is blend_band_fraction of half an interval (the distance from an
/// edge to the nearest position).
template <class Scalar>
[[nodiscard]] Design<Scalar> equiangular_design(Scalar ic_deg, int n, Scalar phase, int group_size,
                                                CombineRule rule = CombineRule::mean) noexcept;

// ---------------------------------------------------------------------------------------------

template <class Scalar>
Design<Scalar> tc_design() noexcept {
  Design<Scalar> d;
  d.name = "TC";
  d.positions[0] = {Scalar(90), Scalar(0)};
  d.positions[1] = {Scalar(90), Scalar(90)};
  d.positions[2] = {Scalar(0), Scalar(0)};
  d.position_count = 3;
  d.groups[0] = {0, 1, 2};
  d.group_count = 1;
  return d;
}

template <class Scalar>
Design<Scalar> bc_design(Scalar ic_deg) noexcept {
  Design<Scalar> d;
  d.name = "BC";
  d.positions[0] = {ic_deg, Scalar(45)};
  d.positions[1] = {ic_deg, Scalar(135)};
  d.positions[2] = {ic_deg, Scalar(225)};
  d.position_count = 3;
  d.groups[0] = {0, 1, 2};
  d.group_count = 1;
  return d;
}

namespace detail {

/// Writes n positions at Ic with T_i = (i + phase)·360°/n. Precondition: 0 < n ≤ max.
template <class Scalar>
void fill_equiangular_positions(Design<Scalar>& d, Scalar ic_deg, int n, Scalar phase) noexcept {
  const Scalar interval_deg = Scalar(360) / static_cast<Scalar>(n);
  for (int i = 0; i < n; ++i) {
    d.positions[i] = {ic_deg, (static_cast<Scalar>(i) + phase) * interval_deg};
  }
  d.position_count = n;
}

}  // namespace detail

template <class Scalar>
Design<Scalar> abc_design(Scalar ic_deg) noexcept {
  Design<Scalar> d;
  detail::fill_equiangular_positions(d, ic_deg, 4, Scalar(0.5));  // 45°, 135°, 225°, 315°
  d.name = "ABC";
  d.groups[0] = {0, 1, 2};
  d.groups[1] = {1, 2, 3};
  d.groups[2] = {2, 3, 0};
  d.groups[3] = {3, 0, 1};
  d.group_count = 4;
  return d;
}

template <class Scalar>
Design<Scalar> eabc_design(Scalar ic_deg) noexcept {
  Design<Scalar> d = equiangular_design<Scalar>(ic_deg, 12, Scalar(0.5), 3, CombineRule::sector);
  d.name = "EABC";
  return d;
}

template <class Scalar>
Design<Scalar> eabc_blend_design(Scalar ic_deg) noexcept {
  Design<Scalar> d = equiangular_design<Scalar>(ic_deg, 12, Scalar(0.5), 3, CombineRule::blend);
  d.name = "EABC-blend";
  d.blend_half_width_deg = static_cast<Scalar>(eabc_blend_half_width_deg);
  return d;
}

template <class Scalar>
Design<Scalar> eabc_mean_design(Scalar ic_deg) noexcept {
  Design<Scalar> d = equiangular_design<Scalar>(ic_deg, 12, Scalar(0.5), 3, CombineRule::mean);
  d.name = "EABC-mean";
  return d;
}

template <class Scalar>
Design<Scalar> ls_design(std::span<const Position<Scalar>> positions) noexcept {
  Design<Scalar> d;
  d.name = "LS";
  d.rule = CombineRule::least_squares;
  const std::size_t n = positions.size() < std::size_t(max_design_positions)
                            ? positions.size()
                            : std::size_t(max_design_positions);
  for (std::size_t i = 0; i < n; ++i) d.positions[i] = positions[i];
  d.position_count = static_cast<int>(n);
  return d;
}

template <class Scalar>
Design<Scalar> ls_design(Scalar ic_deg) noexcept {
  Design<Scalar> d =
      equiangular_design<Scalar>(ic_deg, 12, Scalar(0.5), 12, CombineRule::least_squares);
  d.name = "LS";
  return d;
}

template <class Scalar>
Design<Scalar> equiangular_design(Scalar ic_deg, int n, Scalar phase, int group_size,
                                  CombineRule rule) noexcept {
  Design<Scalar> d;
  d.name = "equiangular";
  d.rule = rule;
  if (n < 3 || n > max_design_positions || group_size < 1 || n % group_size != 0) return d;
  const int group_count = n / group_size;
  const bool triplets = group_size == 3 && rule != CombineRule::least_squares;
  if (triplets && group_count > max_design_groups) return d;
  if (!triplets && rule != CombineRule::least_squares) return d;  // mean/sector/blend: triplets

  detail::fill_equiangular_positions(d, ic_deg, n, phase);
  if (triplets) {
    for (int g = 0; g < group_count; ++g) d.groups[g] = {3 * g, 3 * g + 1, 3 * g + 2};
    d.group_count = group_count;
    d.sector_origin_deg = (phase - Scalar(0.5)) * Scalar(360) / static_cast<Scalar>(n);
    if (rule == CombineRule::blend) {
      d.blend_half_width_deg =
          static_cast<Scalar>(blend_band_fraction) * Scalar(180) / static_cast<Scalar>(n);
    }
  }
  return d;
}

}  // namespace balcal
