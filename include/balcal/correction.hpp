#pragma once
/// \file correction.hpp
/// The generic N-point correction engine: from a Design and the averaged readings at its
/// positions to a Correction that maps a raw reading M to a corrected vector G = C·M.
///
/// Every matrix is checked before it is returned: readings finite, each triplet's relative
/// determinant and condition number within CalibrationLimits, the result finite. A failure is a
/// CalibrationStatus naming the group (or position) and the figure, never a NaN matrix.

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <span>
#include <type_traits>

#include <Eigen/Dense>

#include "balcal/angles.hpp"
#include "balcal/attitude.hpp"
#include "balcal/design.hpp"
#include "balcal/detail/condition_number.hpp"
#include "balcal/types.hpp"

namespace balcal {

/// Outcome of calibrate().
enum class CalibrationStatus {
  ok,
  invalid_design,          ///< no positions, a group index out of range, or too few positions
  reading_count_mismatch,  ///< readings.size() differs from the design's position_count
  missing_reading,         ///< ReadingAverager: a design position has no reading (see position)
  non_finite_reading,      ///< a reading has a NaN or infinite component (see position)
  singular_group,          ///< a triplet's relative determinant is below min_relative_det
  ill_conditioned_group,   ///< a triplet's (or LS's) condition number exceeds max_condition
  non_finite_matrix,       ///< the combined matrix is not finite (overflow)
};

[[nodiscard]] constexpr const char* to_string(CalibrationStatus s) noexcept {
  switch (s) {
    case CalibrationStatus::ok: return "ok";
    case CalibrationStatus::invalid_design: return "invalid design";
    case CalibrationStatus::reading_count_mismatch: return "reading count differs from design";
    case CalibrationStatus::missing_reading: return "missing reading";
    case CalibrationStatus::non_finite_reading: return "non-finite reading";
    case CalibrationStatus::singular_group: return "singular group";
    case CalibrationStatus::ill_conditioned_group: return "ill-conditioned group";
    case CalibrationStatus::non_finite_matrix: return "non-finite matrix";
  }
  return "unknown";
}

/// Thresholds applied by calibrate(). The defaults depend on the scalar's precision ε.
template <class Scalar>
struct CalibrationLimits {
  /// Largest accepted 2-norm condition number of a reading matrix S (3×3 for a triplet, 3×N for
  /// least squares). Default 0.01/ε (4.5e13 in double, 8.4e4 in float): a relative rounding
  /// error of the matrix up to about 1%. For reference, an EABC quadrant triplet at
  /// Ic = 0.612° has condition 1482, an ABC triplet 199. An infinite condition number (a
  /// singular matrix) is rejected even when max_condition is ∞ or NaN.
  Scalar max_condition = Scalar(0.01) / std::numeric_limits<Scalar>::epsilon();
  /// Smallest accepted relative determinant |det S|/(‖s₁‖·‖s₂‖·‖s₃‖) of a triplet (1 for
  /// orthogonal columns, 0 for dependent ones). Default ε. For reference: sin²Ic·cosIc times
  /// twice the triangle area on the unit circle, 1.53e-5 for an EABC quadrant at Ic = 0.612°.
  Scalar min_relative_det = std::numeric_limits<Scalar>::epsilon();
};

/// A design with what calibrate() derives from its nominal positions alone computed once: the
/// unit gravity vector g(p) of every position (paper eq. 1; the columns of each triplet's W, the
/// rows of least squares' Wᵀ). For calibrating one design from many sets of readings (many
/// tools on one turntable, or repeated sessions of one tool): calibrate(prepared, readings) is
/// calibrate(design, readings) bit for bit, without recomputing the sines and cosines. Fixed
/// size, no heap.
template <class Scalar>
class PreparedDesign {
 public:
  /// An empty design (no positions), which calibrate() rejects as invalid_design.
  PreparedDesign() noexcept = default;
  /// Copies `design` and computes g of its positions (degrees in, unit vectors out). An invalid
  /// design is kept as it is: calibrate() reports it.
  explicit PreparedDesign(const Design<Scalar>& design) noexcept : design_(design) {
    const int n = std::clamp(design.position_count, 0, max_design_positions);
    for (int i = 0; i < n; ++i) {
      gravity_[i] =
          gravity_vector_deg(design.positions[i].inclination_deg, design.positions[i].toolface_deg);
    }
  }
  [[nodiscard]] const Design<Scalar>& design() const noexcept { return design_; }
  /// g of position i, unit. Precondition: 0 ≤ i < min(design().position_count, max).
  [[nodiscard]] const Vector3<Scalar>& gravity(int i) const noexcept { return gravity_[i]; }

 private:
  Design<Scalar> design_;
  std::array<Vector3<Scalar>, max_design_positions> gravity_{};
};

namespace detail {
template <class S>
struct CorrectionBuilder;
template <class S>
struct CorrectionAssembler;
}  // namespace detail

/// Which group matrices correct a reading M, and with what weights (Correction::weights_of()).
template <class Scalar>
struct SectorWeights {
  /// Sector and blend rules: the sector of M, [0, group_count). −1 for the mean and
  /// least-squares rules, and when the toolface of matrix()·M is undefined (then matrix()
  /// corrects M).
  int group = -1;
  /// Blend rule, M within the band of an edge of its sector: the sector across that edge; else −1.
  int neighbour = -1;
  /// Weight ν of `neighbour` in [0, ½] (½ on the edge); `group` has 1 − ν. 0 without neighbour.
  Scalar neighbour_weight = 0;
  /// ∂ν/∂u, u = matrix()·M (the mean-corrected reading), per raw unit of u; zero without a
  /// neighbour. For the exact first-order error model (error_model.hpp).
  Vector3<Scalar> neighbour_weight_gradient = Vector3<Scalar>::Zero();
};

/// A correction ready to apply. Built only by calibrate(); fixed-size, trivially copyable.
///
/// Sectors (sector and blend rules): sector g is the toolface range [θ_g, θ_{g+1}),
/// θ_g = sector_origin_deg() + g·360°/group_count(), of u = matrix()·M — closed at its start
/// edge, open at its end. It is found without any angle: u lies in sector g exactly when
/// e_g × u ≥ 0 (u on or counter-clockwise of the unit edge direction e_g, within 180°) and
/// e_{g+1} × u < 0. For four sectors from 0° (EABC) the edges are the axes and this is the signs
/// of (u_x, u_y): quadrant 0 is u_x > 0, u_y ≥ 0; 1 is u_x ≤ 0, u_y > 0; 2 is u_x < 0, u_y ≤ 0;
/// 3 is u_x ≥ 0, u_y < 0 (a zero is +0 or −0 alike). This equals ⌊(T(u) − origin)/width⌋ of the
/// solved toolface everywhere but within rounding of an edge.
///
/// Blend rule: within the band |tan δ| < tan(blend_half_width_deg()), δ the angle from u to the
/// nearer edge of its sector (tan δ = (e × u)/(e·u): a ratio of u's components, no atan2), the
/// neighbour across the edge gets the weight ν = ½ − |tan δ|/(2·tan h) and G = (1 − ν)·C_g·M +
/// ν·C_n·M; ν reaches ½ from both sides at the edge and 0 at the band's border, so G is
/// continuous in M. The weight is linear in tan δ (not in δ: within 1 % of linear in δ for
/// h ≤ 10°).
template <class Scalar>
class Correction {
 public:
  /// The rule of the design this correction came from.
  [[nodiscard]] CombineRule rule() const noexcept { return rule_; }
  /// The combined matrix: the mean of the group matrices (mean, sector and blend rules) or the
  /// least squares matrix. In sector and blend mode it chooses the sector (see sector_of()).
  [[nodiscard]] const Matrix3<Scalar>& matrix() const noexcept { return matrix_; }
  /// Number of triplet groups (0 for least squares).
  [[nodiscard]] int group_count() const noexcept { return group_count_; }
  /// Paper eq. (3): C_g = W_g·S_g⁻¹ of group g. Precondition: 0 ≤ g < group_count().
  [[nodiscard]] const Matrix3<Scalar>& group_matrix(int g) const noexcept { return groups_[g]; }
  /// Condition number of S_g. Precondition: 0 ≤ g < group_count().
  [[nodiscard]] Scalar group_condition(int g) const noexcept { return group_condition_[g]; }
  /// Relative determinant |det S_g|/(‖s₁‖‖s₂‖‖s₃‖). Precondition: 0 ≤ g < group_count().
  [[nodiscard]] Scalar group_relative_det(int g) const noexcept { return group_relative_det_[g]; }
  /// Worst condition number over the groups, or cond(S) (3×N) for least squares.
  [[nodiscard]] Scalar condition() const noexcept { return condition_; }
  /// Sector and blend rules: the sector [0, group_count) of matrix()·M (see the class comment);
  /// −1 for the other rules, and when that toolface is undefined (M along the tool axis).
  [[nodiscard]] int sector_of(const Vector3<Scalar>& M) const noexcept {
    return weights_of(M).group;
  }
  /// The groups that correct M and their weights (sector_of() and the blend's neighbour).
  [[nodiscard]] SectorWeights<Scalar> weights_of(const Vector3<Scalar>& M) const noexcept;
  /// The matrix that corrects M: the sector's group matrix, the blend of two group matrices, or
  /// matrix().
  [[nodiscard]] Matrix3<Scalar> matrix_for(const Vector3<Scalar>& M) const noexcept;
  /// G = C·M with C = matrix_for(M); for the blend (1 − ν)·C_g·M + ν·C_n·M computed as
  /// C_g·M + ν·(C_n·M − C_g·M).
  [[nodiscard]] Vector3<Scalar> apply(const Vector3<Scalar>& M) const noexcept;
  /// Sector and blend rules: toolface where sector 0 starts, degrees; sector width
  /// 360°/group_count().
  [[nodiscard]] Scalar sector_origin_deg() const noexcept { return sector_origin_deg_; }
  /// Blend rule: half-width of the band around each sector edge, degrees (0 for other rules).
  [[nodiscard]] Scalar blend_half_width_deg() const noexcept { return blend_half_width_deg_; }
  /// Sector and blend rules: whether the sectors are the four quadrants from 0° (EABC), found
  /// from the signs of u_x, u_y alone.
  [[nodiscard]] bool quadrant_sectors() const noexcept { return quadrants_; }
  /// The correction of `twin` from the same readings: a design with this correction's
  /// positions and groups, whose rule may differ among mean, sector and blend (EABC-mean, EABC
  /// and EABC-blend). Group matrices, figures and their mean do not depend on the rule, so this
  /// is calibrate(twin, readings) bit for bit — without solving the triplets again. nullopt
  /// when either rule is least squares, the group counts differ or the twin's blend band is
  /// invalid. Precondition (not checked): the positions and groups are those of the design this
  /// came from.
  [[nodiscard]] std::optional<Correction> with_rule_of(const Design<Scalar>& twin) const noexcept {
    if (rule_ == CombineRule::least_squares || twin.rule == CombineRule::least_squares ||
        twin.group_count != group_count_) {
      return std::nullopt;
    }
    Correction c = *this;
    if (!c.set_layout(twin.rule, twin.sector_origin_deg, twin.blend_half_width_deg))
      return std::nullopt;
    return c;
  }

 private:
  template <class S>
  friend struct detail::CorrectionBuilder;
  template <class S>
  friend struct detail::CorrectionAssembler;

  /// Sets the rule and the sectors' edges (unit directions e_g) from the origin and, for the
  /// blend, the band. false when the blend's band is not in (0, half a sector).
  bool set_layout(CombineRule rule, Scalar origin_deg, Scalar blend_half_width_deg) noexcept;

  CombineRule rule_ = CombineRule::mean;
  Matrix3<Scalar> matrix_ = Matrix3<Scalar>::Identity();
  int group_count_ = 0;
  std::array<Matrix3<Scalar>, max_design_groups> groups_{};
  std::array<Scalar, max_design_groups> group_condition_{};
  std::array<Scalar, max_design_groups> group_relative_det_{};
  Scalar condition_ = 1;
  Scalar sector_origin_deg_ = 0;
  Scalar blend_half_width_deg_ = 0;
  /// ½/tan(blend_half_width_deg_): ν = ½ − |tan δ|·blend_slope_ (0 when not blending).
  Scalar blend_slope_ = 0;
  bool quadrants_ = false;
  /// Unit direction (cos θ_g, sin θ_g) of each sector's start edge.
  std::array<std::array<Scalar, 2>, max_design_groups> edges_{};
};

/// Result of calibrate(): a status the caller must look at, and the correction when ok.
template <class Scalar>
struct [[nodiscard]] CalibrationResult {
  CalibrationStatus status = CalibrationStatus::ok;
  int group = -1;     ///< failing group for singular/ill-conditioned, else −1
  int position = -1;  ///< failing position for missing/non-finite readings, else −1
  Scalar figure = 0;  ///< the failing figure: condition number or relative determinant
  std::optional<Correction<Scalar>> correction;  ///< set exactly when status == ok

  [[nodiscard]] bool ok() const noexcept { return status == CalibrationStatus::ok; }
};

/// Builds the correction of `design` from the averaged readings at its positions
/// (readings[i] at design.positions[i], raw units: volts, counts or g).
/// Paper eq. (3) per triplet, C_g = W_g·S_g⁻¹ with W_g = [g(p₁) g(p₂) g(p₃)] and S_g the readings;
/// combined by the design's rule; least squares C = W·Sᵀ(S·Sᵀ)⁻¹ solved by Householder QR of Sᵀ
/// (not the normal equations, which square the condition number). No heap, no exceptions.
template <class Scalar>
[[nodiscard]] CalibrationResult<Scalar> calibrate(
    const Design<Scalar>& design, std::span<const Vector3<Scalar>> readings,
    const CalibrationLimits<Scalar>& limits = {}) noexcept;

/// As above with the design's gravity vectors computed once (PreparedDesign): the same result,
/// bit for bit.
template <class Scalar>
[[nodiscard]] CalibrationResult<Scalar> calibrate(
    const PreparedDesign<Scalar>& design, std::span<const Vector3<Scalar>> readings,
    const CalibrationLimits<Scalar>& limits = {}) noexcept;

/// Averages repeated readings per design position (the paper averages 4 per position).
template <class Scalar>
class ReadingAverager {
 public:
  ReadingAverager() noexcept { sums_.fill(Vector3<Scalar>::Zero()); }
  /// Adds one reading at design position `position`. Returns false (and ignores it) when the
  /// position is out of [0, max_design_positions).
  bool add(int position, const Vector3<Scalar>& reading) noexcept;
  /// Number of readings added at `position`.
  [[nodiscard]] int count(int position) const noexcept { return counts_[position]; }
  /// Mean of the readings at `position`. Precondition: count(position) > 0.
  [[nodiscard]] Vector3<Scalar> mean(int position) const noexcept {
    return sums_[position] / static_cast<Scalar>(counts_[position]);
  }
  /// Calibrates `design` from the means; missing_reading names the first position without one.
  [[nodiscard]] CalibrationResult<Scalar> calibrate(
      const Design<Scalar>& design, const CalibrationLimits<Scalar>& limits = {}) const noexcept;

 private:
  std::array<Vector3<Scalar>, max_design_positions> sums_{};
  std::array<int, max_design_positions> counts_{};
};

// ---------------------------------------------------------------------------------------------

namespace detail {

/// |det m| / (‖m₀‖‖m₁‖‖m₂‖): Hadamard's ratio, scale-free, 0 for dependent columns.
/// Computed as |det| of the unit columns, each norm scaled (stableNorm), so that readings of any
/// magnitude give the same figure: the product of three norms under- or overflows in float
/// beyond about 1e∓13 (raw counts of a 24-bit converter reach 1e7).
template <class Scalar>
[[nodiscard]] Scalar relative_determinant(const Matrix3<Scalar>& m) noexcept {
  Matrix3<Scalar> unit;
  for (int k = 0; k < 3; ++k) {
    const Scalar norm = m.col(k).stableNorm();
    if (!(norm > Scalar(0))) return Scalar(0);
    unit.col(k) = m.col(k) / norm;
  }
  return std::abs(unit.determinant());
}

/// A singular matrix (infinite condition) is rejected whatever the limit says: a caller that
/// switches the check off with max_condition = ∞ or NaN still never gets a garbage matrix.
template <class S>
[[nodiscard]] bool accepted_condition(S cond, const CalibrationLimits<S>& limits) noexcept {
  return std::isfinite(cond) && cond <= limits.max_condition;
}

template <class S>
struct CorrectionBuilder {
  static CalibrationResult<S> build(const PreparedDesign<S>& prepared,
                                    std::span<const Vector3<S>> readings,
                                    const CalibrationLimits<S>& limits) noexcept {
    const Design<S>& design = prepared.design();
    CalibrationResult<S> result;
    const auto fail = [&result](CalibrationStatus status, int group, int position, S figure) {
      result.status = status;
      result.group = group;
      result.position = position;
      result.figure = figure;
      return result;
    };

    const int n = design.position_count;
    if (n < 3 || n > max_design_positions)
      return fail(CalibrationStatus::invalid_design, -1, -1, 0);
    if (design.rule != CombineRule::least_squares &&
        (design.group_count < 1 || design.group_count > max_design_groups)) {
      return fail(CalibrationStatus::invalid_design, -1, -1, 0);
    }
    if (design.rule == CombineRule::blend && design.group_count < 2)
      return fail(CalibrationStatus::invalid_design, -1, -1, 0);
    if (readings.size() != static_cast<std::size_t>(n)) {
      return fail(CalibrationStatus::reading_count_mismatch, -1, -1, 0);
    }
    for (int i = 0; i < n; ++i) {
      if (!readings[i].allFinite()) return fail(CalibrationStatus::non_finite_reading, -1, i, 0);
    }

    Correction<S> c;
    c.rule_ = design.rule;

    if (design.rule == CombineRule::least_squares) {
      // Sᵀ·Cᵀ = Wᵀ in the least-squares sense, N×3 with fixed maximum size: no heap.
      using Tall = Eigen::Matrix<S, Eigen::Dynamic, 3, Eigen::ColMajor, max_design_positions, 3>;
      Tall st(n, 3);
      Tall wt(n, 3);
      for (int i = 0; i < n; ++i) {
        st.row(i) = readings[i].transpose();
        wt.row(i) = prepared.gravity(i).transpose();
      }
      const Eigen::HouseholderQR<Tall> qr(st);
      const Matrix3<S> r =
          qr.matrixQR().template topRows<3>().template triangularView<Eigen::Upper>();
      const S cond = condition_number(r);
      if (!accepted_condition(cond, limits)) {
        return fail(CalibrationStatus::ill_conditioned_group, -1, -1, cond);
      }
      c.matrix_ = qr.solve(wt).transpose();
      c.condition_ = cond;
    } else {
      Matrix3<S> sum = Matrix3<S>::Zero();
      S worst = 0;
      for (int g = 0; g < design.group_count; ++g) {
        const Triplet& t = design.groups[g];
        Matrix3<S> w;
        Matrix3<S> s;
        for (int k = 0; k < 3; ++k) {
          if (t[k] < 0 || t[k] >= n) return fail(CalibrationStatus::invalid_design, g, -1, 0);
          w.col(k) = prepared.gravity(t[k]);
          s.col(k) = readings[t[k]];
        }
        const S rel_det = relative_determinant(s);
        if (!(rel_det >= limits.min_relative_det)) {
          return fail(CalibrationStatus::singular_group, g, -1, rel_det);
        }
        const S cond = condition_number(s);
        if (!accepted_condition(cond, limits)) {
          return fail(CalibrationStatus::ill_conditioned_group, g, -1, cond);
        }
        // C_g = W·S⁻¹  ⇔  Sᵀ·C_gᵀ = Wᵀ.
        c.groups_[g] = s.transpose().fullPivLu().solve(w.transpose()).transpose();
        c.group_condition_[g] = cond;
        c.group_relative_det_[g] = rel_det;
        sum += c.groups_[g];
        worst = std::max(worst, cond);
      }
      c.group_count_ = design.group_count;
      c.matrix_ = sum / static_cast<S>(design.group_count);
      if (!c.set_layout(design.rule, design.sector_origin_deg, design.blend_half_width_deg))
        return fail(CalibrationStatus::invalid_design, -1, -1, 0);
      c.condition_ = worst;
    }

    if (!c.matrix_.allFinite()) return fail(CalibrationStatus::non_finite_matrix, -1, -1, 0);
    for (int g = 0; g < c.group_count_; ++g) {
      if (!c.groups_[g].allFinite()) return fail(CalibrationStatus::non_finite_matrix, g, -1, 0);
    }
    result.correction = c;
    return result;
  }
};

}  // namespace detail

template <class Scalar>
bool Correction<Scalar>::set_layout(CombineRule rule, Scalar origin_deg,
                                    Scalar blend_half_width_deg) noexcept {
  rule_ = rule;
  sector_origin_deg_ = origin_deg;
  blend_half_width_deg_ = 0;
  blend_slope_ = 0;
  quadrants_ = false;
  if (rule != CombineRule::sector && rule != CombineRule::blend) return true;
  const int n = std::clamp(group_count_, 0, max_design_groups);
  const Scalar width = Scalar(360) / static_cast<Scalar>(std::max(n, 1));
  for (int g = 0; g < n; ++g) {
    const SinCos<Scalar> e = sincos_deg(origin_deg + static_cast<Scalar>(g) * width);
    edges_[g] = {e.cos, e.sin};
  }
  quadrants_ = n == 4 && edges_[0][0] == Scalar(1) && edges_[0][1] == Scalar(0) &&
               edges_[1][0] == Scalar(0) && edges_[1][1] == Scalar(1);
  if (rule == CombineRule::blend) {
    // Strictly inside half a sector, so that at most one edge's band holds a reading.
    if (!(blend_half_width_deg > Scalar(0) && blend_half_width_deg < width / Scalar(2)))
      return false;
    blend_half_width_deg_ = blend_half_width_deg;
    blend_slope_ = Scalar(0.5) / std::tan(deg_to_rad(blend_half_width_deg));
  }
  return true;
}

namespace detail {

/// Sector of u = (ux, uy) among n ≥ 1 sectors with start edges `edges` (unit directions,
/// counter-clockwise): the g with e_g × u ≥ 0 (e_g·u > 0 when the cross product is 0) and
/// e_{g+1} × u < 0 (e_{g+1}·u < 0 when 0). For n = 4 from 0° this is quadrant_of(). The tests
/// of one edge are the same expressions for both sectors it separates, so the sectors tile the
/// plane; should rounding leave no sector (edges 180° apart), the last is taken.
template <class Scalar>
[[nodiscard]] int sector_of_direction(Scalar ux, Scalar uy,
                                      std::span<const std::array<Scalar, 2>> edges) noexcept {
  const int n = static_cast<int>(edges.size());
  if (n <= 1) return 0;
  const auto on_or_after = [&](int k) {  // u on or counter-clockwise of edge k (within 180°)
    const auto& e = edges[static_cast<std::size_t>(k)];
    const Scalar cross = e[0] * uy - e[1] * ux;
    return cross > Scalar(0) || (cross == Scalar(0) && e[0] * ux + e[1] * uy > Scalar(0));
  };
  bool after_start = on_or_after(0);
  for (int g = 0; g < n; ++g) {
    const bool after_end = on_or_after(g + 1 < n ? g + 1 : 0);
    if (after_start && !after_end) return g;
    after_start = after_end;
  }
  return n - 1;
}

/// Quadrant of u = (ux, uy) from the signs alone: 0 for ux > 0, uy ≥ 0; 1 for ux ≤ 0, uy > 0;
/// 2 for ux < 0, uy ≤ 0; 3 for ux ≥ 0, uy < 0. Precondition: (ux, uy) ≠ (0, 0).
template <class Scalar>
[[nodiscard]] constexpr int quadrant_of(Scalar ux, Scalar uy) noexcept {
  if (uy > Scalar(0) || (uy == Scalar(0) && ux > Scalar(0))) return ux > Scalar(0) ? 0 : 1;
  return ux < Scalar(0) ? 2 : 3;
}

/// Whether the toolface of u is defined, as solve_attitude_deg() decides it (hypot(ux, uy) >
/// toolface_threshold()·|u|), without hypot: on u scaled by its largest component, squared.
/// Differs from solve_attitude_deg() only within rounding of the threshold.
template <class Scalar>
[[nodiscard]] bool toolface_defined(const Vector3<Scalar>& u) noexcept {
  if (!u.allFinite()) return false;
  const Scalar largest = u.cwiseAbs().maxCoeff();
  if (!(largest > Scalar(0))) return false;
  const Vector3<Scalar> v = u / largest;
  const Scalar h2 = v.x() * v.x() + v.y() * v.y();
  constexpr Scalar thr = toolface_threshold<Scalar>();
  return h2 > thr * thr * (h2 + v.z() * v.z());
}

}  // namespace detail

template <class Scalar>
SectorWeights<Scalar> Correction<Scalar>::weights_of(const Vector3<Scalar>& M) const noexcept {
  SectorWeights<Scalar> w;
  if ((rule_ != CombineRule::sector && rule_ != CombineRule::blend) || group_count_ < 1) return w;
  const Vector3<Scalar> u = matrix_ * M;
  if (!detail::toolface_defined(u)) return w;
  const int n = group_count_;
  w.group = quadrants_ ? detail::quadrant_of(u.x(), u.y())
                       : detail::sector_of_direction<Scalar>(
                             u.x(), u.y(), std::span(edges_.data(), static_cast<std::size_t>(n)));
  if (rule_ != CombineRule::blend) return w;
  // The start edge e_g, then the end edge e_{g+1}: tan δ = (e × u)/(e·u), ν = ½ − |tan δ|·slope.
  for (int side = 0; side < 2; ++side) {
    const int k = side == 0 ? w.group : (w.group + 1) % n;
    const Scalar ex = edges_[k][0];
    const Scalar ey = edges_[k][1];
    const Scalar cross = ex * u.y() - ey * u.x();
    const Scalar dot = ex * u.x() + ey * u.y();
    if (!(dot > Scalar(0))) continue;
    const Scalar tan_abs = std::abs(cross) / dot;
    const Scalar nu = Scalar(0.5) - tan_abs * blend_slope_;
    if (!(nu > Scalar(0))) continue;
    w.neighbour = side == 0 ? (w.group + n - 1) % n : k;
    w.neighbour_weight = nu;
    // ∂|tan δ|/∂u = sign(cross)·(dot·∇cross − cross·∇dot)/dot², ∇cross = (−ey, ex), ∇dot = (ex,
    // ey).
    const Scalar s = (cross < Scalar(0) ? Scalar(-1) : Scalar(1)) * blend_slope_ / (dot * dot);
    w.neighbour_weight_gradient =
        Vector3<Scalar>(-s * (dot * -ey - cross * ex), -s * (dot * ex - cross * ey), Scalar(0));
    break;
  }
  return w;
}

template <class Scalar>
Matrix3<Scalar> Correction<Scalar>::matrix_for(const Vector3<Scalar>& M) const noexcept {
  const SectorWeights<Scalar> w = weights_of(M);
  if (w.group < 0) return matrix_;
  if (w.neighbour < 0) return groups_[w.group];
  return groups_[w.group] + w.neighbour_weight * (groups_[w.neighbour] - groups_[w.group]);
}

template <class Scalar>
Vector3<Scalar> Correction<Scalar>::apply(const Vector3<Scalar>& M) const noexcept {
  const SectorWeights<Scalar> w = weights_of(M);
  if (w.group < 0) return matrix_ * M;
  const Vector3<Scalar> own = groups_[w.group] * M;
  if (w.neighbour < 0) return own;
  return own + w.neighbour_weight * (groups_[w.neighbour] * M - own);
}

template <class Scalar>
CalibrationResult<Scalar> calibrate(const Design<Scalar>& design,
                                    std::span<const Vector3<Scalar>> readings,
                                    const CalibrationLimits<Scalar>& limits) noexcept {
  return detail::CorrectionBuilder<Scalar>::build(PreparedDesign<Scalar>(design), readings, limits);
}

template <class Scalar>
CalibrationResult<Scalar> calibrate(const PreparedDesign<Scalar>& design,
                                    std::span<const Vector3<Scalar>> readings,
                                    const CalibrationLimits<Scalar>& limits) noexcept {
  return detail::CorrectionBuilder<Scalar>::build(design, readings, limits);
}

template <class Scalar>
bool ReadingAverager<Scalar>::add(int position, const Vector3<Scalar>& reading) noexcept {
  if (position < 0 || position >= max_design_positions) return false;
  sums_[position] += reading;
  ++counts_[position];
  return true;
}

template <class Scalar>
CalibrationResult<Scalar> ReadingAverager<Scalar>::calibrate(
    const Design<Scalar>& design, const CalibrationLimits<Scalar>& limits) const noexcept {
  std::array<Vector3<Scalar>, max_design_positions> means{};
  const int n = std::clamp(design.position_count, 0, max_design_positions);
  for (int i = 0; i < n; ++i) {
    if (counts_[i] == 0) {
      CalibrationResult<Scalar> r;
      r.status = CalibrationStatus::missing_reading;
      r.position = i;
      return r;
    }
    means[i] = mean(i);
  }
  return balcal::calibrate(design, std::span<const Vector3<Scalar>>(means.data(), n), limits);
}

}  // namespace balcal

namespace balcal {

/// Correction matrices read back from storage (a calibration file, a firmware's flash), for
/// correction_from_matrices(). Plain data, fixed size.
template <class Scalar>
struct StoredMatrices {
  CombineRule rule = CombineRule::mean;
  /// Triplet groups, 1 ≤ group_count ≤ max_design_groups; 0 for least squares.
  int group_count = 0;
  /// C_g of group g < group_count (paper eq. 3), in the rule's group order.
  std::array<Matrix3<Scalar>, max_design_groups> groups{};
  /// Least squares only: C. The other rules combine the groups (matrix() is their mean, summed
  /// in group order exactly as calibrate() sums them).
  Matrix3<Scalar> matrix = Matrix3<Scalar>::Identity();
  /// Sector and blend rules: toolface where group 0's sector starts, degrees.
  Scalar sector_origin_deg = 0;
  /// Blend rule: the band's half-width around each sector edge, degrees, in (0, half a sector).
  Scalar blend_half_width_deg = 0;
  /// True when the calibration's figures of the reading matrices S_g (and S for least squares)
  /// are stored below; they are then checked against the limits as calibrate() checked them.
  bool has_figures = false;
  std::array<Scalar, max_design_groups> group_condition{};  ///< cond(S_g)
  std::array<Scalar, max_design_groups> group_relative_det{};  ///< |det S_g|/(‖s₁‖‖s₂‖‖s₃‖)
  Scalar condition = 1;                                        ///< least squares: cond(S), 3×N
};

/// The Correction of stored matrices, checked as calibrate() checks what it returns, with the
/// same statuses (`group` names the failing group, `figure` the failing figure):
/// - invalid_design: group_count outside [1, max_design_groups] (0 is required for least squares);
/// - non_finite_matrix: a matrix has a NaN or infinite coefficient (also checked for the mean);
/// - with has_figures, the stored figures of S_g: relative determinant ≥ min_relative_det
///   (singular_group), condition number accepted by max_condition (ill_conditioned_group);
/// - every matrix that corrects readings (each C_g; C for least squares) itself: its relative
///   determinant ≥ min_relative_det (singular_group) and its condition number within
///   max_condition (ill_conditioned_group). A singular C would map readings onto a plane.
/// group_condition()/group_relative_det()/condition() of the result are the stored figures with
/// has_figures, else those of the matrices C_g (C) themselves. From calibrate()'s own matrices and
/// figures this gives back the same Correction bit for bit. No heap, no exceptions.
template <class Scalar>
[[nodiscard]] CalibrationResult<Scalar> correction_from_matrices(
    const StoredMatrices<Scalar>& stored, const CalibrationLimits<Scalar>& limits = {}) noexcept;

namespace detail {

/// Assembles a Correction from matrices without the conditioning checks (the caller has made
/// them, e.g. CorrectionTable on interpolated matrices of checked ones). Precondition:
/// 0 ≤ stored.group_count ≤ max_design_groups.
template <class S>
struct CorrectionAssembler {
  [[nodiscard]] static Correction<S> assemble(const StoredMatrices<S>& stored) noexcept {
    Correction<S> c;
    c.group_count_ = stored.group_count;
    // The caller has checked the blend band (correction_from_matrices: invalid_design).
    (void)c.set_layout(stored.rule, stored.sector_origin_deg, stored.blend_half_width_deg);
    if (stored.rule == CombineRule::least_squares) {
      c.matrix_ = stored.matrix;
      c.condition_ = stored.condition;
      return c;
    }
    Matrix3<S> sum = Matrix3<S>::Zero();
    S worst = 0;
    for (int g = 0; g < stored.group_count; ++g) {
      c.groups_[g] = stored.groups[g];
      c.group_condition_[g] = stored.group_condition[g];
      c.group_relative_det_[g] = stored.group_relative_det[g];
      sum += c.groups_[g];
      worst = std::max(worst, stored.group_condition[g]);
    }
    c.matrix_ = sum / static_cast<S>(stored.group_count);
    c.condition_ = worst;
    return c;
  }
};

}  // namespace detail

template <class Scalar>
CalibrationResult<Scalar> correction_from_matrices(
    const StoredMatrices<Scalar>& stored, const CalibrationLimits<Scalar>& limits) noexcept {
  CalibrationResult<Scalar> result;
  // Sets the failure into `result`; returns false so that the checks read `if (!ok) return`.
  const auto fail = [&result](CalibrationStatus status, int group, Scalar figure) {
    result.status = status;
    result.group = group;
    result.figure = figure;
    return false;
  };
  // The calibration's figures of one S, as calibrate() checks them.
  const auto figures_accepted = [&](Scalar cond, Scalar rel_det, int group) {
    if (!(rel_det >= limits.min_relative_det))
      return fail(CalibrationStatus::singular_group, group, rel_det);
    if (!detail::accepted_condition(cond, limits))
      return fail(CalibrationStatus::ill_conditioned_group, group, cond);
    return true;
  };
  // One matrix that corrects readings: finite, non-singular, conditioned as the limits say.
  const auto matrix_accepted = [&](const Matrix3<Scalar>& c, int group, Scalar& cond,
                                   Scalar& rel_det) {
    if (!c.allFinite()) return fail(CalibrationStatus::non_finite_matrix, group, 0);
    rel_det = detail::relative_determinant(c);
    cond = rel_det >= limits.min_relative_det ? detail::condition_number(c) : Scalar(0);
    return figures_accepted(cond, rel_det, group);
  };

  const bool ls = stored.rule == CombineRule::least_squares;
  if (ls ? stored.group_count != 0
         : (stored.group_count < 1 || stored.group_count > max_design_groups)) {
    fail(CalibrationStatus::invalid_design, -1, 0);
    return result;
  }
  // The blend's band lies strictly inside half a sector (as Correction::set_layout requires).
  if (stored.rule == CombineRule::blend &&
      !(stored.blend_half_width_deg > Scalar(0) &&
        stored.blend_half_width_deg < Scalar(180) / static_cast<Scalar>(stored.group_count))) {
    fail(CalibrationStatus::invalid_design, -1, stored.blend_half_width_deg);
    return result;
  }
  StoredMatrices<Scalar> checked = stored;
  Scalar cond = 0;
  Scalar rel_det = 0;
  if (ls) {
    if (!matrix_accepted(stored.matrix, -1, cond, rel_det)) return result;
    // calibrate() checks only the condition number of the 3×N S for least squares.
    if (stored.has_figures && !detail::accepted_condition(stored.condition, limits)) {
      fail(CalibrationStatus::ill_conditioned_group, -1, stored.condition);
      return result;
    }
    if (!stored.has_figures) checked.condition = cond;
  } else {
    for (int g = 0; g < stored.group_count; ++g) {
      if (!matrix_accepted(stored.groups[g], g, cond, rel_det)) return result;
      if (stored.has_figures) {
        if (!figures_accepted(stored.group_condition[g], stored.group_relative_det[g], g))
          return result;
      } else {
        checked.group_condition[g] = cond;
        checked.group_relative_det[g] = rel_det;
      }
    }
  }
  const Correction<Scalar> c = detail::CorrectionAssembler<Scalar>::assemble(checked);
  if (!c.matrix().allFinite()) {
    fail(CalibrationStatus::non_finite_matrix, -1, 0);
    return result;
  }
  result.correction = c;
  return result;
}

}  // namespace balcal

// balcal's own targets (tests, app, benchmarks) compile calibrate() once, in one translation unit
// of their own, instead of in each of theirs: that is most of their build time. The CMake target
// balcal_core_instances sets BALCAL_EXTERN_TEMPLATES for them; it is never exported, so a user of
// the headers needs nothing.
#ifdef BALCAL_EXTERN_TEMPLATES
namespace balcal {
extern template CalibrationResult<float> calibrate(const Design<float>&,
                                                   std::span<const Vector3<float>>,
                                                   const CalibrationLimits<float>&) noexcept;
extern template CalibrationResult<double> calibrate(const Design<double>&,
                                                    std::span<const Vector3<double>>,
                                                    const CalibrationLimits<double>&) noexcept;
extern template CalibrationResult<float> calibrate(const PreparedDesign<float>&,
                                                   std::span<const Vector3<float>>,
                                                   const CalibrationLimits<float>&) noexcept;
extern template CalibrationResult<double> calibrate(const PreparedDesign<double>&,
                                                    std::span<const Vector3<double>>,
                                                    const CalibrationLimits<double>&) noexcept;
}  // namespace balcal
#endif
