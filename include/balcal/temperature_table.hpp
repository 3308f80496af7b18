#pragma once
/// \file temperature_table.hpp
/// Corrections over temperature × inclination: at each calibration temperature T₁ < … < T_m a
/// CorrectionTable over inclination, each group matrix interpolated in temperature —
/// piecewise-linearly (the default) or by a least-squares polynomial over all rows — and in
/// inclination (as the CorrectionTable does), and the one call a firmware makes per reading:
/// solve(table, M, temperature_c) → {I, T, status, inclination range, temperature range}.
///
/// At a temperature t between T_j and T_{j+1}, w = (t − T_j)/(T_{j+1} − T_j), the correction at
/// inclination J is C(t, J) = (1 − w)·C_j(J) + w·C_{j+1}(J), C_j(J) the inclination table of T_j
/// interpolated at J (the rows may hold different inclinations). solve() then iterates in
/// inclination as solve(CorrectionTable, M) does, the temperature fixed.
///
/// Interpolation error in temperature (docs/correction-table.md): for a sensor whose K(t), b(t)
/// are smooth in t, the exact correction C*(t, J) is smooth too, and its linear interpolant
/// between two grid temperatures a spacing h apart misses it by
/// δC(t) = ½·(t − T_j)(T_{j+1} − t)·∂²C*/∂t² + O(h³), at most h²/8·|∂²C*/∂t²| in the middle;
/// the corrected reading is off by δC·M. At every grid temperature the correction is the grid's
/// own bit for bit.
///
/// Polynomial fit (use_polynomial(d), d = 1…3): every element of every group matrix (and every
/// figure) is fitted over the m rows by least squares with one polynomial of degree d < m in
/// x = (t − T_c)/T_s, T_c = (T₁ + T_m)/2, T_s = (T_m − T₁)/2. All elements share the Vandermonde
/// matrix V (m × (d+1), V_jk = x_j^k), so the fit at t is a fixed linear combination of the rows,
/// C(t, J) = Σ_j ℓ_j(t)·C_j(J) with ℓ(t)ᵀ = v(t)ᵀ·(VᵀV)⁻¹Vᵀ, v(t) = (1, x, …, x^d): the same as
/// fitting each element apart, and each row keeps its own inclinations. The fit smooths the
/// calibration noise of the rows and follows a curved C*(t) between them; with m > d + 1 rows it
/// does not pass through them (docs/temperature.md).
///
/// Outside [T₁, T_m] the end row is used (clamped) and the result says so; a non-finite
/// temperature gives no attitude (status non_finite_input, range non_finite). Fixed size, no
/// heap, no exceptions, float and double.

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "balcal/attitude.hpp"
#include "balcal/correction.hpp"
#include "balcal/correction_table.hpp"
#include "balcal/types.hpp"

namespace balcal {

/// Outcome of TemperatureTable::add().
enum class TemperatureTableStatus {
  ok,
  temperatures_full,       ///< a new temperature, and the table already holds MaxTemperatures
  inclinations_full,       ///< this temperature's row already holds MaxSets inclinations
  non_finite_temperature,  ///< the calibration temperature is NaN or infinite
  non_finite_inclination,  ///< the calibration inclination is NaN or infinite
  duplicate_calibration,   ///< a calibration at this exact (temperature, inclination) exists
  mismatched_correction,   ///< rule, group count, sector origin or blend band differ
};

[[nodiscard]] constexpr const char* to_string(TemperatureTableStatus s) noexcept {
  switch (s) {
    case TemperatureTableStatus::ok: return "ok";
    case TemperatureTableStatus::temperatures_full: return "temperatures full";
    case TemperatureTableStatus::inclinations_full: return "inclinations full";
    case TemperatureTableStatus::non_finite_temperature: return "non-finite temperature";
    case TemperatureTableStatus::non_finite_inclination: return "non-finite inclination";
    case TemperatureTableStatus::duplicate_calibration:
      return "duplicate temperature and inclination";
    case TemperatureTableStatus::mismatched_correction:
      return "rule, groups or sector origin differ";
  }
  return "unknown";
}

/// The highest polynomial degree TemperatureTable::use_polynomial() takes (PX4 and ArduPilot
/// fit third-order polynomials; higher orders oscillate between few soak temperatures).
inline constexpr int max_temperature_polynomial_degree = 3;

/// Outcome of TemperatureTable::use_polynomial().
enum class TemperatureFitStatus {
  ok,
  degree_out_of_range,   ///< the degree is not in [1, max_temperature_polynomial_degree]
  too_few_temperatures,  ///< the table holds no more rows than the degree (m ≤ d)
};

[[nodiscard]] constexpr const char* to_string(TemperatureFitStatus s) noexcept {
  switch (s) {
    case TemperatureFitStatus::ok: return "ok";
    case TemperatureFitStatus::degree_out_of_range: return "polynomial degree not 1 to 3";
    case TemperatureFitStatus::too_few_temperatures:
      return "a polynomial of degree d needs at least d + 1 calibration temperatures";
  }
  return "unknown";
}

/// Where a temperature lies relative to the table's calibration temperatures.
enum class TemperatureRange {
  inside,         ///< T₁ ≤ t ≤ T_m: interpolated between the neighbouring rows
  clamped_below,  ///< t < T₁: the coldest row's matrices
  clamped_above,  ///< t > T_m: the hottest row's matrices
  non_finite,     ///< t is NaN or infinite: nothing interpolated, no attitude
  empty,          ///< the table has no row: identity, nothing interpolated
};

[[nodiscard]] constexpr const char* to_string(TemperatureRange r) noexcept {
  switch (r) {
    case TemperatureRange::inside: return "inside";
    case TemperatureRange::clamped_below: return "clamped below";
    case TemperatureRange::clamped_above: return "clamped above";
    case TemperatureRange::non_finite: return "non-finite temperature";
    case TemperatureRange::empty: return "empty table";
  }
  return "unknown";
}

/// Where a temperature lies in a table: the rows to interpolate and their weight.
template <class Scalar>
struct TemperatureLocation {
  TemperatureRange range = TemperatureRange::empty;
  int lower = -1;     ///< index of the lower neighbouring row (the end row when clamped)
  Scalar weight = 0;  ///< w = (t − T_lower)/(T_lower+1 − T_lower) in [0, 1); 0 when clamped
  /// The temperature the matrices are interpolated at, °C: t, or the end row's when clamped.
  Scalar used_c = 0;
};

/// The correction a temperature table gives at one (temperature, inclination).
template <class Scalar>
struct TemperatureInterpolatedCorrection {
  /// (1 − w)·C_lower(J) + w·C_lower+1(J), group by group; with a polynomial fit Σ_j ℓ_j·C_j(J).
  Correction<Scalar> correction;
  /// Of the inclination interpolation: inside when every row used is inside; else the first
  /// clamping row's (rows with different inclination spans may clamp at different J).
  TableRange range = TableRange::empty;
  TemperatureRange temperature_range = TemperatureRange::empty;
  int lower = -1;     ///< index of the lower neighbouring row (the end row when clamped)
  Scalar weight = 0;  ///< w in [0, 1]; 0 when clamped
  /// The temperature the matrices were interpolated at, °C: t, or the end row's when clamped.
  Scalar temperature_used_c = 0;
};

/// The attitude of one reading solved through a temperature table: solve(CorrectionTable)'s
/// fields, and where the temperature lay.
template <class Scalar>
struct TemperatureTableAttitude : TableAttitude<Scalar> {
  TemperatureRange temperature_range;  ///< clamped: outside the calibrated temperatures
  Scalar temperature_used_c;           ///< the recorded t, or the end row's when clamped, °C
};

/// The least-squares polynomial of degree d over m temperatures T₁ < … < T_m as weights of the
/// values: p(t) = Σ_j ℓ_j(t)·y_j is the polynomial fitted to (T_j, y_j), whatever the y_j (a
/// matrix element, a figure). ℓ(t)ᵀ = v(t)ᵀ·H, v(t) = (1, x, …, x^d), x = (t − T_c)/T_s,
/// T_c = T₁ + (T_m − T₁)/2, T_s = (T_m − T₁)/2, and H = (VᵀV)⁻¹Vᵀ the hat matrix of the
/// Vandermonde matrix V_jk = x_j^k, solved by modified Gram–Schmidt. Fixed size, no heap.
template <class Scalar, int MaxTemperatures>
struct TemperaturePolynomial {
  int degree = 0;
  int count = 0;  ///< m
  /// H_kj, k ≤ degree, j < count.
  std::array<std::array<Scalar, MaxTemperatures>, max_temperature_polynomial_degree + 1> hat{};
  Scalar first_c = 0;      ///< T₁, °C
  Scalar last_c = 0;       ///< T_m, °C
  Scalar centre_c = 0;     ///< T_c, °C
  Scalar half_span_c = 1;  ///< T_s, °C

  /// Fits degree `d` over temperatures_c[0, m), °C, strictly increasing. Preconditions:
  /// 1 ≤ d ≤ max_temperature_polynomial_degree, d < m ≤ MaxTemperatures.
  void fit(const std::array<Scalar, MaxTemperatures>& temperatures_c, int m, int d) noexcept {
    constexpr int max_columns = max_temperature_polynomial_degree + 1;
    degree = d;
    count = m;
    const int n = d + 1;
    first_c = temperatures_c[0];
    last_c = temperatures_c[m - 1];
    centre_c = first_c + (last_c - first_c) / Scalar(2);
    half_span_c = (last_c - first_c) / Scalar(2);
    // V = Q·R (x in [−1, 1] and d ≤ 3: V is well conditioned), then H = R⁻¹·Qᵀ.
    std::array<std::array<Scalar, MaxTemperatures>, max_columns> q{};  // q[k][j]: column k of Q
    std::array<std::array<Scalar, max_columns>, max_columns> r{};
    for (int j = 0; j < m; ++j) {
      const Scalar x = (temperatures_c[j] - centre_c) / half_span_c;
      Scalar power = 1;
      for (int k = 0; k < n; ++k, power *= x) q[k][j] = power;
    }
    for (int k = 0; k < n; ++k) {
      for (int i = 0; i < k; ++i) {
        Scalar dot = 0;
        for (int j = 0; j < m; ++j) dot += q[i][j] * q[k][j];
        r[i][k] = dot;
        for (int j = 0; j < m; ++j) q[k][j] -= dot * q[i][j];
      }
      Scalar norm2 = 0;
      for (int j = 0; j < m; ++j) norm2 += q[k][j] * q[k][j];
      r[k][k] = std::sqrt(norm2);  // > 0: distinct temperatures and d < m
      for (int j = 0; j < m; ++j) q[k][j] /= r[k][k];
    }
    for (int j = 0; j < m; ++j) {
      for (int k = n - 1; k >= 0; --k) {  // R·h = Qᵀe_j: column j of H
        Scalar v = q[k][j];
        for (int i = k + 1; i < n; ++i) v -= r[k][i] * hat[i][j];
        hat[k][j] = v / r[k][k];
      }
    }
  }

  /// ℓ_j(t), j < count, at `temperature_c` (°C) clamped to [T₁, T_m]: Σ_k x^k·H_kj by Horner.
  /// They sum to 1 (the fit reproduces constants) up to rounding.
  void weights(Scalar temperature_c, std::array<Scalar, MaxTemperatures>& out) const noexcept {
    const Scalar t = std::clamp(temperature_c, first_c, last_c);
    const Scalar x = (t - centre_c) / half_span_c;
    for (int j = 0; j < count; ++j) {
      Scalar w = 0;
      for (int k = degree; k >= 0; --k) w = w * x + hat[k][j];
      out[j] = w;
    }
  }
};

/// Corrections at up to MaxTemperatures calibration temperatures, each with up to MaxSets
/// calibration inclinations, rows kept in increasing temperature. All calibrations share the
/// rule, group count, sector origin and blend band of the first one added.
template <class Scalar, int MaxTemperatures, int MaxSets>
class TemperatureTable {
  static_assert(MaxTemperatures >= 1, "a temperature table holds at least one temperature");

 public:
  using Row = CorrectionTable<Scalar, MaxSets>;

  /// Adds the correction calibrated at `temperature_c` (°C, the sensor temperature during its
  /// positions) and `inclination_deg` (degrees, the inclination of its positions), in any order.
  /// With a polynomial fit in use, a new temperature refits it over all rows.
  TemperatureTableStatus add(Scalar temperature_c, Scalar inclination_deg,
                             const Correction<Scalar>& c) noexcept;

  /// Interpolates in temperature by the least-squares polynomial of `degree` (1 to
  /// max_temperature_polynomial_degree) over all rows (see the file comment) instead of
  /// piecewise-linearly. Needs more rows than the degree; otherwise the table is left as it was.
  TemperatureFitStatus use_polynomial(int degree) noexcept;
  /// Back to piecewise-linear interpolation in temperature (the default).
  void use_piecewise_linear() noexcept { polynomial_degree_ = 0; }
  /// The degree of the polynomial fit in temperature; 0: piecewise linear.
  [[nodiscard]] int polynomial_degree() const noexcept { return polynomial_degree_; }
  /// The polynomial fit over the rows' temperatures. Precondition: polynomial_degree() > 0.
  [[nodiscard]] const TemperaturePolynomial<Scalar, MaxTemperatures>& polynomial() const noexcept {
    return polynomial_;
  }

  /// Number of calibration temperatures (rows).
  [[nodiscard]] int size() const noexcept { return size_; }
  [[nodiscard]] bool empty() const noexcept { return size_ == 0; }
  /// Calibration temperature of row k, °C. Precondition: 0 ≤ k < size().
  [[nodiscard]] Scalar temperature_c(int k) const noexcept { return temperature_[k]; }
  /// The inclination table of row k. Precondition: 0 ≤ k < size().
  [[nodiscard]] const Row& row(int k) const noexcept { return rows_[k]; }

  /// Where `temperature_c` (°C) lies: the neighbouring rows T_j ≤ t < T_{j+1} and
  /// w = (t − T_j)/(T_{j+1} − T_j); at or beyond the hottest row that row with w = 0; below the
  /// coldest the coldest (clamped_below); a non-finite t: range non_finite, lower −1.
  [[nodiscard]] TemperatureLocation<Scalar> locate(Scalar temperature_c) const noexcept;

  /// The correction at (temperature_c, inclination_deg): each row's at(inclination_deg), then
  /// each group matrix and figure interpolated linearly between the neighbouring rows (at a
  /// row's own temperature that row's at() bit for bit), or with a polynomial fit the sum of
  /// every row's weighted by polynomial().weights() (`lower` and `weight` then still name the
  /// bracketing rows). Clamped to the end temperatures outside [T₁, T_m]; a non-finite
  /// temperature gives range non_finite and the identity.
  [[nodiscard]] TemperatureInterpolatedCorrection<Scalar> at(
      Scalar temperature_c, Scalar inclination_deg) const noexcept {
    return at(locate(temperature_c), inclination_deg);
  }
  /// at() with the temperature located once (solve() locates it once for all its passes).
  [[nodiscard]] TemperatureInterpolatedCorrection<Scalar> at(
      const TemperatureLocation<Scalar>& location, Scalar inclination_deg) const noexcept;

  /// The inclination solve() starts from: the middle of all rows' inclination spans.
  [[nodiscard]] Scalar mid_inclination_deg() const noexcept;

  /// Whether no row's matrices depend on the inclination (every row holds one set).
  [[nodiscard]] bool independent_of_inclination() const noexcept {
    for (int k = 0; k < size_; ++k) {
      if (rows_[k].size() > 1) return false;
    }
    return true;
  }

 private:
  std::array<Scalar, MaxTemperatures> temperature_{};
  std::array<Row, MaxTemperatures> rows_{};
  int size_ = 0;
  int polynomial_degree_ = 0;
  TemperaturePolynomial<Scalar, MaxTemperatures> polynomial_;
};

/// Reading and temperature to attitude (the firmware's one call): the temperature located once
/// (clamped to [T₁, T_m] and reported so), then the passes of solve(CorrectionTable, M) with
/// table.at(temperature_c, J). M in the calibration's raw unit, temperature in °C. A non-finite
/// temperature: no pass, status non_finite_input, NaN angles, temperature_range non_finite. An
/// empty table corrects with the identity (range and temperature_range empty).
template <class Scalar, int MaxTemperatures, int MaxSets>
[[nodiscard]] TemperatureTableAttitude<Scalar> solve(
    const TemperatureTable<Scalar, MaxTemperatures, MaxSets>& table, const Vector3<Scalar>& M,
    Scalar temperature_c, int max_passes = default_table_max_passes) noexcept;

// ---------------------------------------------------------------------------------------------

namespace detail {

/// sum += w·c over every group matrix and figure (least squares: the matrix and its condition);
/// `first` starts the sum with c's rule and sectors. The mean is recomputed when the sum is
/// assembled. Precondition: same_layout(c, the first correction).
template <class Scalar>
void add_weighted(StoredMatrices<Scalar>& sum, const Correction<Scalar>& c, Scalar w,
                  bool first) noexcept {
  if (first) {
    sum = stored_matrices_of(c);
    sum.matrix *= w;
    sum.condition *= w;
    for (int g = 0; g < sum.group_count; ++g) {
      sum.groups[g] *= w;
      sum.group_condition[g] *= w;
      sum.group_relative_det[g] *= w;
    }
    return;
  }
  if (c.rule() == CombineRule::least_squares) {
    sum.matrix += w * c.matrix();
    sum.condition += w * c.condition();
  }
  for (int g = 0; g < sum.group_count; ++g) {
    sum.groups[g] += w * c.group_matrix(g);
    sum.group_condition[g] += w * c.group_condition(g);
    sum.group_relative_det[g] += w * c.group_relative_det(g);
  }
}

}  // namespace detail

template <class Scalar, int MaxTemperatures, int MaxSets>
TemperatureTableStatus TemperatureTable<Scalar, MaxTemperatures, MaxSets>::add(
    Scalar temperature_c, Scalar inclination_deg, const Correction<Scalar>& c) noexcept {
  if (!std::isfinite(temperature_c)) return TemperatureTableStatus::non_finite_temperature;
  if (!std::isfinite(inclination_deg)) return TemperatureTableStatus::non_finite_inclination;
  if (size_ > 0 && !detail::same_layout(c, rows_[0].correction(0)))
    return TemperatureTableStatus::mismatched_correction;
  int k = 0;
  while (k < size_ && temperature_[k] < temperature_c) ++k;
  if (k == size_ || !(temperature_[k] == temperature_c)) {  // a new row at k
    if (size_ == MaxTemperatures) return TemperatureTableStatus::temperatures_full;
    for (int j = size_; j > k; --j) {
      temperature_[j] = temperature_[j - 1];
      rows_[j] = rows_[j - 1];
    }
    temperature_[k] = temperature_c;
    rows_[k] = Row{};
    ++size_;
    if (polynomial_degree_ > 0) polynomial_.fit(temperature_, size_, polynomial_degree_);
  }
  for (int i = 0; i < rows_[k].size(); ++i) {
    if (rows_[k].inclination_deg(i) == inclination_deg)
      return TemperatureTableStatus::duplicate_calibration;
  }
  switch (rows_[k].add(inclination_deg, c)) {
    case TableStatus::ok: return TemperatureTableStatus::ok;
    case TableStatus::full: return TemperatureTableStatus::inclinations_full;
    case TableStatus::duplicate_inclination: return TemperatureTableStatus::duplicate_calibration;
    case TableStatus::non_finite_inclination: return TemperatureTableStatus::non_finite_inclination;
    case TableStatus::mismatched_correction: return TemperatureTableStatus::mismatched_correction;
  }
  return TemperatureTableStatus::mismatched_correction;
}

template <class Scalar, int MaxTemperatures, int MaxSets>
TemperatureFitStatus TemperatureTable<Scalar, MaxTemperatures, MaxSets>::use_polynomial(
    int degree) noexcept {
  if (degree < 1 || degree > max_temperature_polynomial_degree)
    return TemperatureFitStatus::degree_out_of_range;
  if (size_ <= degree) return TemperatureFitStatus::too_few_temperatures;
  polynomial_degree_ = degree;
  polynomial_.fit(temperature_, size_, degree);
  return TemperatureFitStatus::ok;
}

template <class Scalar, int MaxTemperatures, int MaxSets>
Scalar TemperatureTable<Scalar, MaxTemperatures, MaxSets>::mid_inclination_deg() const noexcept {
  if (size_ == 0) return Scalar(0);
  Scalar lo = rows_[0].inclination_deg(0);
  Scalar hi = rows_[0].inclination_deg(rows_[0].size() - 1);
  for (int k = 1; k < size_; ++k) {
    lo = std::min(lo, rows_[k].inclination_deg(0));
    hi = std::max(hi, rows_[k].inclination_deg(rows_[k].size() - 1));
  }
  return lo + (hi - lo) / Scalar(2);
}

template <class Scalar, int MaxTemperatures, int MaxSets>
TemperatureLocation<Scalar> TemperatureTable<Scalar, MaxTemperatures, MaxSets>::locate(
    Scalar temperature_c) const noexcept {
  TemperatureLocation<Scalar> l;
  if (size_ == 0) return l;
  l.used_c = temperature_c;
  if (!std::isfinite(temperature_c)) {
    l.range = TemperatureRange::non_finite;
    return l;
  }
  l.range = TemperatureRange::inside;
  if (temperature_c < temperature_[0]) {
    l.range = TemperatureRange::clamped_below;
    l.lower = 0;
    l.used_c = temperature_[0];
    return l;
  }
  if (temperature_c >= temperature_[size_ - 1]) {
    if (temperature_c > temperature_[size_ - 1]) l.range = TemperatureRange::clamped_above;
    l.lower = size_ - 1;
    l.used_c = temperature_[size_ - 1];
    return l;
  }
  int j = 0;
  while (temperature_[j + 1] <= temperature_c) ++j;  // T_j ≤ t < T_{j+1}
  l.lower = j;
  l.weight = (temperature_c - temperature_[j]) / (temperature_[j + 1] - temperature_[j]);
  return l;
}

template <class Scalar, int MaxTemperatures, int MaxSets>
TemperatureInterpolatedCorrection<Scalar> TemperatureTable<Scalar, MaxTemperatures, MaxSets>::at(
    const TemperatureLocation<Scalar>& location, Scalar inclination_deg) const noexcept {
  TemperatureInterpolatedCorrection<Scalar> r;
  r.temperature_range = location.range;
  r.lower = location.lower;
  r.weight = location.weight;
  r.temperature_used_c = location.used_c;
  if (location.lower < 0) return r;  // empty table or non-finite temperature: the identity
  if (polynomial_degree_ > 0) {
    std::array<Scalar, MaxTemperatures> weights{};
    polynomial_.weights(location.used_c, weights);
    StoredMatrices<Scalar> sum;
    r.range = TableRange::inside;
    for (int j = 0; j < size_; ++j) {
      const InterpolatedCorrection<Scalar> c = rows_[j].at(inclination_deg);
      detail::add_weighted(sum, c.correction, weights[j], j == 0);
      if (r.range == TableRange::inside) r.range = c.range;
    }
    r.correction = detail::CorrectionAssembler<Scalar>::assemble(sum);
    return r;
  }
  const InterpolatedCorrection<Scalar> a = rows_[location.lower].at(inclination_deg);
  r.range = a.range;
  if (location.weight == Scalar(0)) {  // at a row's temperature, or clamped: that row's own
    r.correction = a.correction;
    return r;
  }
  const InterpolatedCorrection<Scalar> b = rows_[location.lower + 1].at(inclination_deg);
  r.correction = detail::interpolated(a.correction, b.correction, location.weight);
  if (r.range == TableRange::inside) r.range = b.range;
  return r;
}

template <class Scalar, int MaxTemperatures, int MaxSets>
TemperatureTableAttitude<Scalar> solve(
    const TemperatureTable<Scalar, MaxTemperatures, MaxSets>& table, const Vector3<Scalar>& M,
    Scalar temperature_c, int max_passes) noexcept {
  TemperatureTableAttitude<Scalar> out{};
  if (!std::isfinite(temperature_c)) {
    out.inclination_deg = std::numeric_limits<Scalar>::quiet_NaN();
    out.toolface_deg = std::numeric_limits<Scalar>::quiet_NaN();
    out.status = AttitudeStatus::non_finite_input;
    out.range = TableRange::empty;
    out.interpolated_at_deg = std::numeric_limits<Scalar>::quiet_NaN();
    out.temperature_range = TemperatureRange::non_finite;
    out.temperature_used_c = temperature_c;
    return out;
  }
  const TemperatureLocation<Scalar> location = table.locate(temperature_c);
  static_cast<TableAttitude<Scalar>&>(out) = detail::solve_by_passes(
      [&](Scalar at_deg) { return table.at(location, at_deg); }, table.mid_inclination_deg(),
      table.independent_of_inclination(), M, max_passes);
  out.temperature_range = location.range;
  out.temperature_used_c = location.used_c;
  return out;
}

}  // namespace balcal
