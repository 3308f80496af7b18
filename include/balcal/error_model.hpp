#pragma once
/// \file error_model.hpp
/// Exact first-order error model of a calibration design (docs/error-model.md).
///
/// A design (design.hpp) turns the calibration readings s_j at its positions into a correction C
/// (correction.hpp); an evaluation reading M is corrected to G = C·M and solved for I and T
/// (attitude.hpp). This header differentiates that whole chain exactly, to first order:
///
///   group matrix (paper eq. 3):  C_g = W_g·S_g⁻¹,  d(S⁻¹) = −S⁻¹·dS·S⁻¹  ⇒  dC_g = −C_g·dS_g·S_g⁻¹
///   mean rule:      C = (1/G)·Σ_g C_g
///   sector rule:    the sector's own C_g (the sector is piecewise constant)
///   blend rule:     C = (1 − ν)·C_g + ν·C_n, ν(u) of u = C̄·M (C̄ the mean), so that
///                   dG = (1 − ν)·dC_g·M + ν·dC_n·M + Δ·∇ν·(dC̄·M + C̄·dM),  Δ = (C_n − C_g)·M
///   least squares:  C = W·Sᵀ(S·Sᵀ)⁻¹  ⇒  dC = (W − C·S)·dSᵀ·P − C·dS·Sᵀ·P,  P = (S·Sᵀ)⁻¹
///   attitude:       I = atan2(hypot(gx, gy), gz),  T = atan2(gy, gx)
///
/// so that a reading perturbation ds_j of calibration position j moves G by
///   mean:   dG = −(1/G)·Σ_{g ∋ j} α_{g,k}·C_g·ds_j,   α_g = S_g⁻¹·M,  k = the column of j in S_g
///   LS:     dG = [r_j·(P·M)ᵀ − (s_jᵀ·P·M)·C]·ds_j,     r_j = w_j − C·s_j (the LS residual)
/// and an evaluation perturbation dM moves it by C·dM. Unlike the paper's closed forms (paper.hpp)
/// nothing is dropped: the variation of det S (inside −S⁻¹·dS·S⁻¹) and the change of |G| are
/// kept, and dI/dG, dT/dG hold at every toolface (no division by sin T or cos T alone).
///
/// Intended use: `linearize_design(design, sensor)` once per design (one calibrate() plus 3×3
/// inverses), then `attitude_sensitivity(M)` per evaluation reading — O(positions) flops, no heap,
/// no exceptions — with attitude_sigma() and first_order_error() for an error budget;
/// prediction.hpp binds them to a sensor, noise and systematic errors (ErrorPredictor).
///
/// Units: angles in degrees at the interface (radians inside the sensitivity rows, as named);
/// readings, reading perturbations and covariances in the raw unit of the readings (volts,
/// counts or g; covariances in that unit squared).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <span>
#include <type_traits>

#include <Eigen/Dense>

#include "balcal/angles.hpp"
#include "balcal/attitude.hpp"
#include "balcal/correction.hpp"
#include "balcal/design.hpp"
#include "balcal/sensor.hpp"
#include "balcal/types.hpp"

namespace balcal {

/// A row of three partial derivatives, e.g. ∂T/∂G.
template <class Scalar>
using GradientRow = Eigen::Matrix<Scalar, 1, 3>;

/// Partial derivatives of (I, T) with respect to a 3-vector: row 0 is ∂I/∂x, row 1 is ∂T/∂x,
/// radians per unit of x.
template <class Scalar>
using SensitivityRows = Eigen::Matrix<Scalar, 2, 3>;

// --- Attitude gradient -------------------------------------------------------------------------

/// ∂I/∂G and ∂T/∂G of the attitude solve (attitude.hpp), radians per unit of G.
template <class Scalar>
struct AttitudeGradient {
  /// ok: both rows valid. toolface_undefined / zero_vector / non_finite_input: both rows NaN
  /// (at hypot(gx, gy) = 0 the toolface is undefined and the inclination, ∝ |(gx, gy)|, is not
  /// differentiable).
  AttitudeStatus status = AttitudeStatus::ok;
  GradientRow<Scalar> inclination = GradientRow<Scalar>::Zero();  ///< ∂I/∂G
  GradientRow<Scalar> toolface = GradientRow<Scalar>::Zero();     ///< ∂T/∂G

  /// Both rows as one 2×3 matrix (row 0 ∂I/∂G, row 1 ∂T/∂G).
  [[nodiscard]] SensitivityRows<Scalar> rows() const noexcept {
    SensitivityRows<Scalar> r;
    r.row(0) = inclination;
    r.row(1) = toolface;
    return r;
  }
};

/// Exact gradient of I = atan2(h, gz), h = hypot(gx, gy), and T = atan2(gy, gx) for any |G|:
///   ∂I/∂G = [gx·gz/(h·|G|²), gy·gz/(h·|G|²), −h/|G|²],   ∂T/∂G = [−gy/h², gx/h², 0].
/// Valid at every toolface (the paper's eq. 6 divides by sin T or cos T and assumes dG ⟂ G).
/// Both are invariant to the scale of G: ∂I/∂G·G = ∂T/∂G·G = 0.
/// Precondition for status ok: the same as solve_attitude_deg() (h above toolface_threshold()·|G|).
template <class Scalar>
[[nodiscard]] AttitudeGradient<Scalar> attitude_gradient(const Vector3<Scalar>& G) noexcept;

// --- One triplet ---------------------------------------------------------------------------------

/// Exact first-order change of a triplet matrix C = W·S⁻¹ (paper eq. 3) for a change dS of its
/// readings (column k = the error of reading k): dC = W·d(S⁻¹) = −C·dS·S⁻¹.
/// Equivalently (W·d(adj S) − C·d|S|)/|S| with d|S| = |S|·tr(S⁻¹·dS): the paper's eq. (4)
/// keeps only the first term (see triplet_determinant_term()). Precondition: S invertible.
template <class Scalar>
[[nodiscard]] Matrix3<Scalar> triplet_matrix_differential(const Matrix3<Scalar>& W,
                                                          const Matrix3<Scalar>& S,
                                                          const Matrix3<Scalar>& dS) noexcept {
  const Eigen::FullPivLU<Matrix3<Scalar>> lu(S);
  const Matrix3<Scalar> s_inv = lu.inverse();
  return -(W * s_inv) * dS * s_inv;
}

/// The determinant-variation part of triplet_matrix_differential(): −C·tr(S⁻¹·dS) = −C·d|S|/|S|.
/// It changes G = C·M by −tr(S⁻¹·dS)·G, i.e. only |G|: I and T, solved by atan2, do not move.
template <class Scalar>
[[nodiscard]] Matrix3<Scalar> triplet_determinant_term(const Matrix3<Scalar>& W,
                                                       const Matrix3<Scalar>& S,
                                                       const Matrix3<Scalar>& dS) noexcept {
  const Eigen::FullPivLU<Matrix3<Scalar>> lu(S);
  const Matrix3<Scalar> s_inv = lu.inverse();
  return -(W * s_inv) * (s_inv * dS).trace();
}

// --- The design's readings of a sensor (sensor.hpp)
// -------------------------------------------------------

/// One 3-vector per design position (readings, or perturbations of them), fixed storage.
template <class Scalar>
struct PositionVectors {
  std::array<Vector3<Scalar>, max_design_positions> values{};
  int count = 0;

  [[nodiscard]] std::span<const Vector3<Scalar>> span() const noexcept {
    return {values.data(), static_cast<std::size_t>(count)};
  }
};

/// The readings of `sensor` at every position of `design`.
template <class Scalar>
[[nodiscard]] PositionVectors<Scalar> design_readings(
    const Design<Scalar>& design, const AffineSensorModel<Scalar>& sensor) noexcept;

// --- Sensitivity of one corrected reading -------------------------------------------------------

/// First-order sensitivity of the solved attitude of one evaluation reading M to every
/// calibration reading and to M itself, radians per raw unit.
template <class Scalar>
struct AttitudeSensitivity {
  /// Status of the unperturbed solve; the rows are valid only when ok (NaN otherwise).
  AttitudeStatus status = AttitudeStatus::ok;
  /// The unperturbed corrected attitude, solve_attitude_deg(C·M).
  AttitudeDeg<Scalar> solved{Scalar(0), Scalar(0), AttitudeStatus::ok};
  /// Sector and blend rules: the group whose matrix corrects M (Correction::sector_of()); −1
  /// otherwise.
  int sector = -1;
  /// Blend rule in a band: the neighbouring group blended in, and its weight ν; −1 and 0 else.
  int neighbour = -1;
  Scalar neighbour_weight = 0;
  /// Number of calibration rows in use (the design's position count).
  int position_count = 0;
  /// calibration[j] = ∂(I, T)/∂s_j, the reading of design position j.
  std::array<SensitivityRows<Scalar>, max_design_positions> calibration{};
  /// ∂(I, T)/∂M: the attitude gradient times the matrix that corrects M.
  SensitivityRows<Scalar> evaluation = SensitivityRows<Scalar>::Zero();

  /// Makes this the sensitivity of an evaluation reading that IS the calibration reading of
  /// position j (the paper's protocol: ReadingSharing::same_sweep, prediction.hpp): ∂/∂M is
  /// added to calibration[j] and set to 0. Precondition: 0 ≤ j < position_count.
  void share_evaluation_reading(int j) noexcept {
    calibration[j] += evaluation;
    evaluation.setZero();
  }
};

namespace detail {
template <class S>
struct SensitivityBuilder;
}  // namespace detail

/// The exact first-order model of one calibrated design: the correction of calibrate() and what
/// it needs to differentiate it (S_g⁻¹ per group; R⁻¹ of Sᵀ = Q·R and the residuals for LS).
/// Built only by linearize_design(); fixed size (about 10 kB in double), trivially copyable.
template <class Scalar>
class DesignSensitivity {
 public:
  [[nodiscard]] const Design<Scalar>& design() const noexcept { return design_; }
  /// The correction calibrate() built from the readings (the linearisation point).
  [[nodiscard]] const Correction<Scalar>& correction() const noexcept { return correction_; }
  [[nodiscard]] int position_count() const noexcept { return readings_.count; }
  /// The reading of position j. Precondition: 0 ≤ j < position_count().
  [[nodiscard]] const Vector3<Scalar>& reading(int j) const noexcept { return readings_.values[j]; }

  /// ∂C_g/∂s_j[axis]: derivative of group matrix g (paper eq. 3) with respect to component `axis`
  /// of the reading of position j, dC_g = −C_g·e_axis·(row k of S_g⁻¹) when j is column k of S_g,
  /// else 0. Preconditions: 0 ≤ g < correction().group_count(), 0 ≤ j < position_count(),
  /// 0 ≤ axis < 3.
  [[nodiscard]] Matrix3<Scalar> group_matrix_derivative(int g, int j, int axis) const noexcept;

  /// ∂C/∂s_j[axis] of the combined matrix correction().matrix(): the mean of the group
  /// derivatives (mean and sector rules; in sector mode that matrix only chooses the sector) or
  /// the least-squares derivative r_j·(row axis of P) − C·e_axis·(P·s_j)ᵀ.
  /// Preconditions as group_matrix_derivative().
  [[nodiscard]] Matrix3<Scalar> matrix_derivative(int j, int axis) const noexcept;

  /// ∂G/∂s_j for the corrected evaluation reading G = correction().apply(M): a 3×3 matrix whose
  /// column a is ∂G/∂s_j[a]. Precondition: 0 ≤ j < position_count().
  [[nodiscard]] Matrix3<Scalar> corrected_jacobian(const Vector3<Scalar>& M, int j) const noexcept;

  /// ∂(I, T)/∂s_j for every j and ∂(I, T)/∂M at evaluation reading M, in one pass
  /// (O(groups + positions) 3×3 products).
  [[nodiscard]] AttitudeSensitivity<Scalar> attitude_sensitivity(
      const Vector3<Scalar>& M) const noexcept;

 private:
  template <class S>
  friend struct detail::SensitivityBuilder;

  Design<Scalar> design_{};
  Correction<Scalar> correction_{};
  PositionVectors<Scalar> readings_{};
  std::array<Matrix3<Scalar>, max_design_groups> group_inverse_{};   ///< S_g⁻¹
  Matrix3<Scalar> ls_r_inverse_ = Matrix3<Scalar>::Identity();       ///< R⁻¹, Sᵀ = Q·R (LS)
  std::array<Vector3<Scalar>, max_design_positions> ls_residual_{};  ///< w_j − C·s_j (LS)
};

/// Result of linearize_design(): the calibration's status and, when ok, the model.
template <class Scalar>
struct [[nodiscard]] SensitivityResult {
  CalibrationStatus status = CalibrationStatus::ok;
  int group = -1;                                        ///< as CalibrationResult::group
  int position = -1;                                     ///< as CalibrationResult::position
  Scalar figure = 0;                                     ///< as CalibrationResult::figure
  std::optional<DesignSensitivity<Scalar>> sensitivity;  ///< set exactly when status == ok

  [[nodiscard]] bool ok() const noexcept { return status == CalibrationStatus::ok; }
};

/// Calibrates `design` from `readings` (calibrate(), with its checks and limits) and prepares
/// the derivatives at those readings. The readings are the linearisation point: for a
/// prediction, the noise-free readings of the true sensor.
template <class Scalar>
[[nodiscard]] SensitivityResult<Scalar> linearize_design(
    const Design<Scalar>& design, std::span<const Vector3<Scalar>> readings,
    const CalibrationLimits<Scalar>& limits = {}) noexcept;

/// As above at the noise-free readings of `sensor` (design_readings()).
template <class Scalar>
[[nodiscard]] SensitivityResult<Scalar> linearize_design(
    const Design<Scalar>& design, const AffineSensorModel<Scalar>& sensor,
    const CalibrationLimits<Scalar>& limits = {}) noexcept;

// --- Random reading errors -----------------------------------------------------------------------

/// Covariances of the reading errors, raw units squared. Errors of different positions and of
/// different evaluation readings are independent; the axes of one reading may be correlated.
template <class Scalar>
struct ReadingNoise {
  /// Covariance of each calibration reading as used by calibrate(): for the mean of n readings
  /// of per-reading covariance Σ, this is Σ/n.
  Matrix3<Scalar> calibration = Matrix3<Scalar>::Zero();
  /// Covariance of each evaluation reading (likewise Σ/n for a mean of n).
  Matrix3<Scalar> evaluation = Matrix3<Scalar>::Zero();
  /// Random turntable errors, independent from position to position and common to all readings
  /// of one position (so not reduced by averaging), σ in degrees — the turntable terms of
  /// docs/simulator.md: positioning error of the inclination axis, of the toolface axis, and
  /// bearing play (a random tilt of the toolface axis, σ per horizontal component). They act on
  /// calibration and evaluation positions alike, through K (see position_noise_covariance()).
  Scalar inclination_positioning_deg = 0;
  Scalar toolface_positioning_deg = 0;
  Scalar axis_play_deg = 0;

  /// Independent axes with standard deviations (raw units) per axis.
  [[nodiscard]] static ReadingNoise per_axis(const Vector3<Scalar>& calibration_sigma,
                                             const Vector3<Scalar>& evaluation_sigma) noexcept {
    ReadingNoise n;
    n.calibration = calibration_sigma.cwiseAbs2().asDiagonal();
    n.evaluation = evaluation_sigma.cwiseAbs2().asDiagonal();
    return n;
  }
  /// The same standard deviation on every axis.
  [[nodiscard]] static ReadingNoise isotropic(Scalar calibration_sigma,
                                              Scalar evaluation_sigma) noexcept {
    return per_axis(Vector3<Scalar>::Constant(calibration_sigma),
                    Vector3<Scalar>::Constant(evaluation_sigma));
  }
};

/// First-order standard deviations of dI and dT at one evaluation reading, degrees.
template <class Scalar>
struct AttitudeSigma {
  AttitudeStatus status = AttitudeStatus::ok;  ///< not ok: every figure NaN
  Scalar inclination_deg = 0;                  ///< σ_I, both sources
  Scalar toolface_deg = 0;                     ///< σ_T, both sources
  Scalar inclination_calibration_deg = 0;      ///< σ_I from the calibration readings alone
  Scalar toolface_calibration_deg = 0;         ///< σ_T from the calibration readings alone
  Scalar inclination_evaluation_deg = 0;       ///< σ_I from the evaluation reading alone
  Scalar toolface_evaluation_deg = 0;          ///< σ_T from the evaluation reading alone
  Scalar correlation = 0;                      ///< correlation of dI and dT (0 when a σ is 0)
};

/// Propagates the reading covariances through the sensitivity:
///   Var(I, T) = Σ_j A_j·Σ_cal·A_jᵀ + A_M·Σ_eval·A_Mᵀ,   A_j = ∂(I, T)/∂s_j,  A_M = ∂(I, T)/∂M.
/// Valid while the errors are small against the smallest singular value of each S_g (the
/// linearisation; see docs/error-model.md for the size of the second-order term).
template <class Scalar>
[[nodiscard]] AttitudeSigma<Scalar> attitude_sigma(const AttitudeSensitivity<Scalar>& s,
                                                   const ReadingNoise<Scalar>& noise) noexcept;

/// As above with a covariance per calibration position (calibration_cov[j], raw units²; the
/// span must hold s.position_count entries) and one for the evaluation reading.
template <class Scalar>
[[nodiscard]] AttitudeSigma<Scalar> attitude_sigma(const AttitudeSensitivity<Scalar>& s,
                                                   std::span<const Matrix3<Scalar>> calibration_cov,
                                                   const Matrix3<Scalar>& evaluation_cov) noexcept;

// --- Deterministic reading errors
// ------------------------------------------------------------------

/// First-order change of (I, T), degrees.
template <class Scalar>
struct AttitudeError {
  AttitudeStatus status = AttitudeStatus::ok;  ///< not ok: both NaN
  Scalar inclination_deg = 0;
  Scalar toolface_deg = 0;
};

/// dI = Σ_j ∂I/∂s_j·ds_j + ∂I/∂M·dM and likewise dT, degrees, for perturbations ds_j of the
/// calibration readings (one per position, raw units; fewer than position_count are taken as
/// zero beyond the span) and dM of the evaluation reading.
template <class Scalar>
[[nodiscard]] AttitudeError<Scalar> first_order_error(
    const AttitudeSensitivity<Scalar>& s, std::span<const Vector3<Scalar>> calibration_perturbation,
    const std::type_identity_t<Vector3<Scalar>>& evaluation_perturbation) noexcept;

/// ∂g/∂I and ∂g/∂T of paper eq. (1) as the two columns, per radian:
///   ∂g/∂I = [cos I·cos T, cos I·sin T, −sin I],   ∂g/∂T = [−sin I·sin T, sin I·cos T, 0].
template <class Scalar>
[[nodiscard]] Eigen::Matrix<Scalar, 3, 2> gravity_jacobian(Scalar inclination_deg,
                                                           Scalar toolface_deg) noexcept;

/// First-order change of the gravity vector in the tool frame when the toolface axis is tilted
/// by the small rotation vector θ = (tilt_x, tilt_y, 0) radians in the frame of the inclination
/// axis — the turntable geometry of docs/simulator.md (g = R_z(T)·tilt·R_y(I)·e_z):
///   dg = R_z(T)·(θ × [sin I, 0, cos I]).
template <class Scalar>
[[nodiscard]] Vector3<Scalar> axis_tilt_gravity_change(Scalar inclination_deg, Scalar toolface_deg,
                                                       Scalar tilt_x_rad,
                                                       Scalar tilt_y_rad) noexcept;

/// Deterministic (systematic) errors of the sensor and the stand. Each is applied to first order
/// through the true sensor's K (a change dg of the true gravity vector changes the reading by
/// K·dg); W always holds the nominal positions.
template <class Scalar>
struct SystematicErrors {
  /// Added to every calibration reading, raw units (e.g. bias at calibration minus the bias of
  /// the sensor model).
  Vector3<Scalar> calibration_bias_change = Vector3<Scalar>::Zero();
  /// Added to every evaluation reading, raw units: a bias change (drift) after calibration.
  Vector3<Scalar> evaluation_bias_change = Vector3<Scalar>::Zero();
  /// Turntable: true minus nominal inclination at every calibration position, degrees.
  Scalar calibration_inclination_offset_deg = 0;
  /// Turntable: true minus nominal toolface at every calibration position, degrees.
  Scalar calibration_toolface_offset_deg = 0;
  /// Wobble of the toolface axis (as docs/simulator.md defines it): a tilt of amplitude wobble_deg
  /// whose direction turns wobble_harmonic times per revolution, θ = wobble·(cos φ, sin φ),
  /// φ = wobble_harmonic·T + wobble_phase_deg (0 = a fixed tilt; −1 = fixed in the tool).
  Scalar wobble_deg = 0;
  int wobble_harmonic = 2;
  Scalar wobble_phase_deg = 0;
  bool wobble_at_calibration = true;  ///< the wobble moves the calibration positions
  bool wobble_at_evaluation = true;   ///< the wobble moves the evaluation positions
};

/// The first-order perturbations ds_j of every calibration reading of `design` under `errors`:
/// calibration_bias_change + K·(∂g/∂I·dI + ∂g/∂T·dT) + K·dg_wobble(I_j, T_j).
template <class Scalar>
[[nodiscard]] PositionVectors<Scalar> calibration_perturbation(
    const Design<Scalar>& design, const AffineSensorModel<Scalar>& sensor,
    const SystematicErrors<Scalar>& errors) noexcept;

/// The first-order perturbation dM of the evaluation reading at nominal (I, T), degrees:
/// evaluation_bias_change + K·dg_wobble(I, T).
template <class Scalar>
[[nodiscard]] Vector3<Scalar> evaluation_perturbation(
    const AffineSensorModel<Scalar>& sensor, Scalar inclination_deg, Scalar toolface_deg,
    const SystematicErrors<Scalar>& errors) noexcept;

/// Reading covariance, raw units², of the random turntable errors of `noise` at nominal (I, T):
///   K·[J_g·diag(σ_I², σ_T²)·J_gᵀ + σ_play²·J_tilt·J_tiltᵀ]·Kᵀ,
/// J_g = gravity_jacobian(I, T), J_tilt = ∂dg/∂(tilt_x, tilt_y) (axis_tilt_gravity_change()).
template <class Scalar>
[[nodiscard]] Matrix3<Scalar> position_noise_covariance(const AffineSensorModel<Scalar>& sensor,
                                                        Scalar inclination_deg, Scalar toolface_deg,
                                                        const ReadingNoise<Scalar>& noise) noexcept;

// ---------------------------------------------------------------------------------------------
// Implementation.

template <class Scalar>
AttitudeGradient<Scalar> attitude_gradient(const Vector3<Scalar>& G) noexcept {
  AttitudeGradient<Scalar> a;
  const auto undefined = [&a](AttitudeStatus s) {
    constexpr Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
    a.status = s;
    a.inclination.setConstant(nan);
    a.toolface.setConstant(nan);
    return a;
  };
  if (!G.allFinite()) return undefined(AttitudeStatus::non_finite_input);
  const Scalar h = std::hypot(G.x(), G.y());
  const Scalar norm = std::hypot(h, G.z());
  if (norm == Scalar(0)) return undefined(AttitudeStatus::zero_vector);
  if (h <= toolface_threshold<Scalar>() * norm)
    return undefined(AttitudeStatus::toolface_undefined);
  // Unit components (no overflow for large raw units), then scale back by 1/|G|.
  const Scalar ux = G.x() / h;  // cos T
  const Scalar uy = G.y() / h;  // sin T
  const Scalar sin_i = h / norm;
  const Scalar cos_i = G.z() / norm;
  a.inclination << ux * cos_i / norm, uy * cos_i / norm, -sin_i / norm;
  a.toolface << -uy / h, ux / h, Scalar(0);
  return a;
}

template <class Scalar>
PositionVectors<Scalar> design_readings(const Design<Scalar>& design,
                                        const AffineSensorModel<Scalar>& sensor) noexcept {
  PositionVectors<Scalar> r;
  r.count = std::clamp(design.position_count, 0, max_design_positions);
  for (int i = 0; i < r.count; ++i) {
    r.values[i] =
        sensor.reading_deg(design.positions[i].inclination_deg, design.positions[i].toolface_deg);
  }
  return r;
}

namespace detail {

template <class S>
struct SensitivityBuilder {
  static SensitivityResult<S> build(const Design<S>& design, std::span<const Vector3<S>> readings,
                                    const CalibrationLimits<S>& limits) noexcept {
    SensitivityResult<S> out;
    CalibrationResult<S> cal = calibrate(design, readings, limits);
    out.status = cal.status;
    out.group = cal.group;
    out.position = cal.position;
    out.figure = cal.figure;
    if (!cal.ok()) return out;

    DesignSensitivity<S> m;
    m.design_ = design;
    m.correction_ = *cal.correction;
    m.readings_.count = design.position_count;
    for (int i = 0; i < design.position_count; ++i) m.readings_.values[i] = readings[i];

    if (design.rule == CombineRule::least_squares) {
      using Tall = Eigen::Matrix<S, Eigen::Dynamic, 3, Eigen::ColMajor, max_design_positions, 3>;
      const int n = design.position_count;
      Tall st(n, 3);
      for (int i = 0; i < n; ++i) st.row(i) = readings[i].transpose();
      const Eigen::HouseholderQR<Tall> qr(st);
      const Matrix3<S> r =
          qr.matrixQR().template topRows<3>().template triangularView<Eigen::Upper>();
      m.ls_r_inverse_ = r.template triangularView<Eigen::Upper>().solve(Matrix3<S>::Identity());
      const Matrix3<S>& c = m.correction_.matrix();
      for (int i = 0; i < n; ++i) {
        const Position<S>& p = design.positions[i];
        m.ls_residual_[i] = gravity_vector_deg(p.inclination_deg, p.toolface_deg) - c * readings[i];
      }
    } else {
      for (int g = 0; g < design.group_count; ++g) {
        Matrix3<S> s;
        for (int k = 0; k < 3; ++k) s.col(k) = readings[design.groups[g][k]];
        m.group_inverse_[g] = s.fullPivLu().inverse();
      }
    }
    out.sensitivity = m;
    return out;
  }
};

}  // namespace detail

template <class Scalar>
SensitivityResult<Scalar> linearize_design(const Design<Scalar>& design,
                                           std::span<const Vector3<Scalar>> readings,
                                           const CalibrationLimits<Scalar>& limits) noexcept {
  return detail::SensitivityBuilder<Scalar>::build(design, readings, limits);
}

template <class Scalar>
SensitivityResult<Scalar> linearize_design(const Design<Scalar>& design,
                                           const AffineSensorModel<Scalar>& sensor,
                                           const CalibrationLimits<Scalar>& limits) noexcept {
  const PositionVectors<Scalar> r = design_readings(design, sensor);
  return linearize_design(design, r.span(), limits);
}

template <class Scalar>
Matrix3<Scalar> DesignSensitivity<Scalar>::group_matrix_derivative(int g, int j,
                                                                   int axis) const noexcept {
  Matrix3<Scalar> d = Matrix3<Scalar>::Zero();
  const Matrix3<Scalar>& cg = correction_.group_matrix(g);
  for (int k = 0; k < 3; ++k) {
    if (design_.groups[g][k] == j) d -= cg.col(axis) * group_inverse_[g].row(k);
  }
  return d;
}

template <class Scalar>
Matrix3<Scalar> DesignSensitivity<Scalar>::matrix_derivative(int j, int axis) const noexcept {
  if (design_.rule == CombineRule::least_squares) {
    const Matrix3<Scalar> p = ls_r_inverse_ * ls_r_inverse_.transpose();  // (S·Sᵀ)⁻¹
    const Matrix3<Scalar>& c = correction_.matrix();
    return ls_residual_[j] * p.row(axis) - c.col(axis) * (p * readings_.values[j]).transpose();
  }
  Matrix3<Scalar> d = Matrix3<Scalar>::Zero();
  for (int g = 0; g < correction_.group_count(); ++g) d += group_matrix_derivative(g, j, axis);
  return d / static_cast<Scalar>(correction_.group_count());
}

namespace detail {

/// The groups that correct M with their weights, for the differentiation: (group, weight) pairs
/// — all groups at 1/G (mean rule, or the sector undefined), the sector's at 1, or the blend's
/// two at 1 − ν and ν — and the vector Δ = (C_n − C_g)·M that ν multiplies (zero but in a band).
template <class Scalar>
struct UsedGroups {
  std::array<int, max_design_groups> group{};
  std::array<Scalar, max_design_groups> weight{};
  int count = 0;
  SectorWeights<Scalar> sector{};
  Vector3<Scalar> delta = Vector3<Scalar>::Zero();
};

template <class Scalar>
[[nodiscard]] UsedGroups<Scalar> used_groups(const Correction<Scalar>& c,
                                             const Vector3<Scalar>& M) noexcept {
  UsedGroups<Scalar> u;
  u.sector = c.weights_of(M);
  if (u.sector.group < 0) {
    u.count = c.group_count();
    for (int g = 0; g < u.count; ++g) {
      u.group[g] = g;
      u.weight[g] = Scalar(1) / static_cast<Scalar>(c.group_count());
    }
  } else if (u.sector.neighbour < 0) {
    u.count = 1;
    u.group[0] = u.sector.group;
    u.weight[0] = 1;
  } else {
    u.count = 2;
    u.group[0] = u.sector.group;
    u.weight[0] = Scalar(1) - u.sector.neighbour_weight;
    u.group[1] = u.sector.neighbour;
    u.weight[1] = u.sector.neighbour_weight;
    u.delta = (c.group_matrix(u.sector.neighbour) - c.group_matrix(u.sector.group)) * M;
  }
  return u;
}

}  // namespace detail

template <class Scalar>
Matrix3<Scalar> DesignSensitivity<Scalar>::corrected_jacobian(const Vector3<Scalar>& M,
                                                              int j) const noexcept {
  Matrix3<Scalar> jac = Matrix3<Scalar>::Zero();
  if (design_.rule == CombineRule::least_squares) {
    const Vector3<Scalar> pm = ls_r_inverse_ * (ls_r_inverse_.transpose() * M);  // P·M
    return ls_residual_[j] * pm.transpose() - readings_.values[j].dot(pm) * correction_.matrix();
  }
  const detail::UsedGroups<Scalar> used = detail::used_groups(correction_, M);
  for (int i = 0; i < used.count; ++i) {
    const int g = used.group[i];
    const Vector3<Scalar> alpha = group_inverse_[g] * M;  // S_g⁻¹·M
    for (int k = 0; k < 3; ++k) {
      if (design_.groups[g][k] == j)
        jac -= (used.weight[i] * alpha(k)) * correction_.group_matrix(g);
    }
  }
  if (used.sector.neighbour >= 0) {
    // The blend weight moves with u = C̄·M: Δ·∇ν·(∂C̄/∂s_j[a]·M) per column a.
    const Scalar inv_groups = Scalar(1) / static_cast<Scalar>(correction_.group_count());
    for (int g = 0; g < correction_.group_count(); ++g) {
      const Vector3<Scalar> alpha = group_inverse_[g] * M;
      const GradientRow<Scalar> v =
          used.sector.neighbour_weight_gradient.transpose() * correction_.group_matrix(g);
      for (int k = 0; k < 3; ++k) {
        if (design_.groups[g][k] == j) jac -= (inv_groups * alpha(k)) * (used.delta * v);
      }
    }
  }
  return jac;
}

template <class Scalar>
AttitudeSensitivity<Scalar> DesignSensitivity<Scalar>::attitude_sensitivity(
    const Vector3<Scalar>& M) const noexcept {
  AttitudeSensitivity<Scalar> s;
  s.position_count = readings_.count;
  const bool grouped = design_.rule != CombineRule::least_squares;
  const detail::UsedGroups<Scalar> used =
      grouped ? detail::used_groups(correction_, M) : detail::UsedGroups<Scalar>{};
  s.sector = used.sector.group;
  s.neighbour = used.sector.neighbour;
  s.neighbour_weight = used.sector.neighbour_weight;
  const Matrix3<Scalar> c_used = correction_.matrix_for(M);
  const Vector3<Scalar> G = correction_.apply(M);
  s.solved = solve_attitude_deg<Scalar>(G);
  const AttitudeGradient<Scalar> grad = attitude_gradient<Scalar>(G);
  s.status = grad.status;
  const SensitivityRows<Scalar> a = grad.rows();  // NaN when not ok
  for (int j = 0; j < s.position_count; ++j) s.calibration[j].setZero();
  s.evaluation = a * c_used;

  if (!grouped) {
    const Vector3<Scalar> pm = ls_r_inverse_ * (ls_r_inverse_.transpose() * M);  // P·M
    const SensitivityRows<Scalar> ac = a * correction_.matrix();
    for (int j = 0; j < s.position_count; ++j) {
      s.calibration[j] = (a * ls_residual_[j]) * pm.transpose() - readings_.values[j].dot(pm) * ac;
    }
    return s;
  }
  for (int i = 0; i < used.count; ++i) {
    const int g = used.group[i];
    const Vector3<Scalar> alpha = group_inverse_[g] * M;
    const SensitivityRows<Scalar> u = a * correction_.group_matrix(g);
    for (int k = 0; k < 3; ++k)
      s.calibration[design_.groups[g][k]] -= (used.weight[i] * alpha(k)) * u;
  }
  if (used.sector.neighbour >= 0) {
    // Blend: ν(u), u = C̄·M, moves with every group matrix (C̄ is their mean) and with M:
    // dG = Δ·∇ν·dC̄·M + Δ·∇ν·C̄·dM on top of the weighted group terms.
    const Eigen::Matrix<Scalar, 2, 1> ad = a * used.delta;
    const GradientRow<Scalar> grad_nu = used.sector.neighbour_weight_gradient.transpose();
    const Scalar inv_groups = Scalar(1) / static_cast<Scalar>(correction_.group_count());
    for (int g = 0; g < correction_.group_count(); ++g) {
      const Vector3<Scalar> alpha = group_inverse_[g] * M;
      const SensitivityRows<Scalar> u = ad * (grad_nu * correction_.group_matrix(g));
      for (int k = 0; k < 3; ++k)
        s.calibration[design_.groups[g][k]] -= (inv_groups * alpha(k)) * u;
    }
    s.evaluation += ad * (grad_nu * correction_.matrix());
  }
  return s;
}

namespace detail {

template <class Scalar>
[[nodiscard]] Eigen::Matrix<Scalar, 2, 2> row_covariance(const SensitivityRows<Scalar>& a,
                                                         const Matrix3<Scalar>& cov) noexcept {
  return a * cov * a.transpose();
}

template <class Scalar>
[[nodiscard]] Scalar sqrt_rad_to_deg(Scalar variance_rad2) noexcept {
  return rad_to_deg(std::sqrt(std::max(variance_rad2, Scalar(0))));
}

}  // namespace detail

template <class Scalar>
AttitudeSigma<Scalar> attitude_sigma(const AttitudeSensitivity<Scalar>& s,
                                     const ReadingNoise<Scalar>& noise) noexcept {
  std::array<Matrix3<Scalar>, max_design_positions> cov;
  const int n = std::clamp(s.position_count, 0, max_design_positions);
  for (int j = 0; j < n; ++j) cov[j] = noise.calibration;
  return attitude_sigma(s,
                        std::span<const Matrix3<Scalar>>(cov.data(), static_cast<std::size_t>(n)),
                        noise.evaluation);
}

template <class Scalar>
AttitudeSigma<Scalar> attitude_sigma(const AttitudeSensitivity<Scalar>& s,
                                     std::span<const Matrix3<Scalar>> calibration_cov,
                                     const Matrix3<Scalar>& evaluation_cov) noexcept {
  constexpr Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
  AttitudeSigma<Scalar> out;
  out.status = s.status;
  if (s.status != AttitudeStatus::ok) {
    out.inclination_deg = out.toolface_deg = out.inclination_calibration_deg =
        out.toolface_calibration_deg = out.inclination_evaluation_deg =
            out.toolface_evaluation_deg = out.correlation = nan;
    return out;
  }
  Eigen::Matrix<Scalar, 2, 2> cal = Eigen::Matrix<Scalar, 2, 2>::Zero();
  const int n = std::min(s.position_count, static_cast<int>(calibration_cov.size()));
  for (int j = 0; j < n; ++j) cal += detail::row_covariance(s.calibration[j], calibration_cov[j]);
  const Eigen::Matrix<Scalar, 2, 2> ev = detail::row_covariance(s.evaluation, evaluation_cov);
  const Eigen::Matrix<Scalar, 2, 2> total = cal + ev;
  out.inclination_deg = detail::sqrt_rad_to_deg(total(0, 0));
  out.toolface_deg = detail::sqrt_rad_to_deg(total(1, 1));
  out.inclination_calibration_deg = detail::sqrt_rad_to_deg(cal(0, 0));
  out.toolface_calibration_deg = detail::sqrt_rad_to_deg(cal(1, 1));
  out.inclination_evaluation_deg = detail::sqrt_rad_to_deg(ev(0, 0));
  out.toolface_evaluation_deg = detail::sqrt_rad_to_deg(ev(1, 1));
  const Scalar denom = std::sqrt(total(0, 0) * total(1, 1));
  out.correlation = denom > Scalar(0) ? total(0, 1) / denom : Scalar(0);
  return out;
}

template <class Scalar>
AttitudeError<Scalar> first_order_error(
    const AttitudeSensitivity<Scalar>& s, std::span<const Vector3<Scalar>> calibration_perturbation,
    const std::type_identity_t<Vector3<Scalar>>& evaluation_perturbation) noexcept {
  constexpr Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
  AttitudeError<Scalar> e;
  e.status = s.status;
  if (s.status != AttitudeStatus::ok) {
    e.inclination_deg = e.toolface_deg = nan;
    return e;
  }
  Eigen::Matrix<Scalar, 2, 1> d = s.evaluation * evaluation_perturbation;
  const int n = std::min(s.position_count, static_cast<int>(calibration_perturbation.size()));
  for (int j = 0; j < n; ++j) d += s.calibration[j] * calibration_perturbation[j];
  e.inclination_deg = rad_to_deg(d(0));
  e.toolface_deg = rad_to_deg(d(1));
  return e;
}

template <class Scalar>
Eigen::Matrix<Scalar, 3, 2> gravity_jacobian(Scalar inclination_deg, Scalar toolface_deg) noexcept {
  const SinCos<Scalar> i = sincos_deg(inclination_deg);
  const SinCos<Scalar> t = sincos_deg(toolface_deg);
  Eigen::Matrix<Scalar, 3, 2> j;
  j << i.cos * t.cos, -i.sin * t.sin,  //
      i.cos * t.sin, i.sin * t.cos,    //
      -i.sin, Scalar(0);
  return j;
}

template <class Scalar>
Vector3<Scalar> axis_tilt_gravity_change(Scalar inclination_deg, Scalar toolface_deg,
                                         Scalar tilt_x_rad, Scalar tilt_y_rad) noexcept {
  const SinCos<Scalar> i = sincos_deg(inclination_deg);
  const SinCos<Scalar> t = sincos_deg(toolface_deg);
  // θ × u with θ = (tx, ty, 0), u = (sin I, 0, cos I).
  const Vector3<Scalar> v(tilt_y_rad * i.cos, -tilt_x_rad * i.cos, -tilt_y_rad * i.sin);
  return Vector3<Scalar>(t.cos * v.x() - t.sin * v.y(), t.sin * v.x() + t.cos * v.y(), v.z());
}

namespace detail {

template <class Scalar>
[[nodiscard]] Vector3<Scalar> wobble_gravity_change(const SystematicErrors<Scalar>& e,
                                                    Scalar inclination_deg,
                                                    Scalar toolface_deg) noexcept {
  if (e.wobble_deg == Scalar(0)) return Vector3<Scalar>::Zero();
  const SinCos<Scalar> w =
      sincos_deg(static_cast<Scalar>(e.wobble_harmonic) * toolface_deg + e.wobble_phase_deg);
  const Scalar amplitude = deg_to_rad(e.wobble_deg);
  return axis_tilt_gravity_change(inclination_deg, toolface_deg, amplitude * w.cos,
                                  amplitude * w.sin);
}

}  // namespace detail

template <class Scalar>
PositionVectors<Scalar> calibration_perturbation(const Design<Scalar>& design,
                                                 const AffineSensorModel<Scalar>& sensor,
                                                 const SystematicErrors<Scalar>& errors) noexcept {
  PositionVectors<Scalar> p;
  p.count = std::clamp(design.position_count, 0, max_design_positions);
  const Eigen::Matrix<Scalar, 2, 1> offset(deg_to_rad(errors.calibration_inclination_offset_deg),
                                           deg_to_rad(errors.calibration_toolface_offset_deg));
  for (int j = 0; j < p.count; ++j) {
    const Position<Scalar>& q = design.positions[j];
    Vector3<Scalar> dg = gravity_jacobian(q.inclination_deg, q.toolface_deg) * offset;
    if (errors.wobble_at_calibration)
      dg += detail::wobble_gravity_change(errors, q.inclination_deg, q.toolface_deg);
    p.values[j] = errors.calibration_bias_change + sensor.K * dg;
  }
  return p;
}

template <class Scalar>
Vector3<Scalar> evaluation_perturbation(const AffineSensorModel<Scalar>& sensor,
                                        Scalar inclination_deg, Scalar toolface_deg,
                                        const SystematicErrors<Scalar>& errors) noexcept {
  Vector3<Scalar> dm = errors.evaluation_bias_change;
  if (errors.wobble_at_evaluation) {
    dm += sensor.K * detail::wobble_gravity_change(errors, inclination_deg, toolface_deg);
  }
  return dm;
}

template <class Scalar>
Matrix3<Scalar> position_noise_covariance(const AffineSensorModel<Scalar>& sensor,
                                          Scalar inclination_deg, Scalar toolface_deg,
                                          const ReadingNoise<Scalar>& noise) noexcept {
  const Scalar si = deg_to_rad(noise.inclination_positioning_deg);
  const Scalar st = deg_to_rad(noise.toolface_positioning_deg);
  const Scalar sp = deg_to_rad(noise.axis_play_deg);
  if (si == Scalar(0) && st == Scalar(0) && sp == Scalar(0)) return Matrix3<Scalar>::Zero();
  Eigen::Matrix<Scalar, 3, 4> j;  // reading change per radian of δI, δT, tilt_x, tilt_y
  j.template leftCols<2>() = gravity_jacobian(inclination_deg, toolface_deg);
  j.col(2) = axis_tilt_gravity_change(inclination_deg, toolface_deg, Scalar(1), Scalar(0));
  j.col(3) = axis_tilt_gravity_change(inclination_deg, toolface_deg, Scalar(0), Scalar(1));
  j = sensor.K * j;
  const Eigen::Matrix<Scalar, 4, 1> var(si * si, st * st, sp * sp, sp * sp);
  return j * var.asDiagonal() * j.transpose();
}

}  // namespace balcal

// Compiled once for balcal's own targets, as calibrate() in correction.hpp.
#ifdef BALCAL_EXTERN_TEMPLATES
namespace balcal {
extern template SensitivityResult<float> linearize_design(const Design<float>&,
                                                          std::span<const Vector3<float>>,
                                                          const CalibrationLimits<float>&) noexcept;
extern template SensitivityResult<double> linearize_design(
    const Design<double>&, std::span<const Vector3<double>>,
    const CalibrationLimits<double>&) noexcept;
extern template SensitivityResult<float> linearize_design(const Design<float>&,
                                                          const AffineSensorModel<float>&,
                                                          const CalibrationLimits<float>&) noexcept;
extern template SensitivityResult<double> linearize_design(
    const Design<double>&, const AffineSensorModel<double>&,
    const CalibrationLimits<double>&) noexcept;
}  // namespace balcal
#endif
