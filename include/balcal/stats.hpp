#pragma once
/// \file stats.hpp
/// Error statistics of one inclination set, as in the paper's Tables 1–3:
/// dI = I_solved − I_ref, dT = wrap(T_solved − T_ref) into (−180°, 180°]; per series the mean
/// (aver), peak-to-peak (p-p = max − min), sample standard deviation σ (N − 1), RMS, max |·|.
/// Streaming (Welford), fixed size, no heap.

#include <algorithm>
#include <cmath>
#include <limits>

#include "balcal/angles.hpp"
#include "balcal/attitude.hpp"

namespace balcal {

/// Summary of one error series, degrees. With count == 0 every figure is NaN; with count == 1
/// std_dev is NaN (a sample deviation needs two points). Check count before printing.
template <class Scalar>
struct SeriesStats {
  int count = 0;
  Scalar mean = std::numeric_limits<Scalar>::quiet_NaN();          ///< aver
  Scalar peak_to_peak = std::numeric_limits<Scalar>::quiet_NaN();  ///< p-p = max − min
  Scalar std_dev = std::numeric_limits<Scalar>::quiet_NaN();       ///< σ, N − 1 in the divisor
  Scalar rms = std::numeric_limits<Scalar>::quiet_NaN();           ///< sqrt(mean of squares)
  Scalar max_abs = std::numeric_limits<Scalar>::quiet_NaN();       ///< max |error|
  Scalar min = std::numeric_limits<Scalar>::quiet_NaN();
  Scalar max = std::numeric_limits<Scalar>::quiet_NaN();
};

/// Accumulates one series of values (Welford's update for the mean and variance).
template <class Scalar>
class SeriesAccumulator {
 public:
  void add(Scalar x) noexcept;
  [[nodiscard]] int count() const noexcept { return count_; }
  [[nodiscard]] SeriesStats<Scalar> result() const noexcept;

  /// The accumulator that add() calls leave in this state, for moments accumulated elsewhere by
  /// the same updates (another processor, several series at once in vector lanes) whose
  /// statistics result() is to give. The arguments, in the series' unit (degrees for errors):
  /// the number of values, their running mean, the sum of squared deviations from it (Welford's
  /// M2: m2 += δ·(x − mean) after mean += δ/count, δ = x − old mean), the sum of squares x², the
  /// minimum and the maximum. Precondition: count ≥ 0; with count == 0 mean, m2 and sum_squares
  /// 0, min +∞ and max −∞ (the state before the first add()).
  [[nodiscard]] static SeriesAccumulator from_state(int count, Scalar mean, Scalar m2,
                                                    Scalar sum_squares, Scalar min,
                                                    Scalar max) noexcept {
    SeriesAccumulator a;
    a.count_ = count;
    a.mean_ = mean;
    a.m2_ = m2;
    a.sum_squares_ = sum_squares;
    a.min_ = min;
    a.max_ = max;
    return a;
  }

 private:
  int count_ = 0;
  Scalar mean_ = 0;
  Scalar m2_ = 0;  // sum of squared deviations from the running mean
  Scalar sum_squares_ = 0;
  Scalar min_ = std::numeric_limits<Scalar>::infinity();
  Scalar max_ = -std::numeric_limits<Scalar>::infinity();
};

/// Statistics of one set: inclination errors over every point whose inclination is valid,
/// toolface errors over the points whose toolface is defined (solved status ok and reference
/// inclination > 0). Points with a non-finite or zero vector are counted as rejected.
template <class Scalar>
struct ErrorStats {
  SeriesStats<Scalar> inclination_error_deg;  ///< dI
  SeriesStats<Scalar> toolface_error_deg;     ///< dT, wrapped into (−180°, 180°]
  int point_count = 0;                        ///< points added
  int toolface_undefined_count = 0;           ///< excluded from dT: toolface undefined
  int rejected_count = 0;                     ///< excluded from both: non-finite or zero vector
};

/// Accumulates the errors of one set, point by point.
template <class Scalar>
class ErrorAccumulator {
 public:
  /// Adds a point: the turntable's reference attitude (degrees) and the solved one.
  void add(Scalar inclination_ref_deg, Scalar toolface_ref_deg,
           const AttitudeDeg<Scalar>& solved) noexcept;
  [[nodiscard]] ErrorStats<Scalar> result() const noexcept;

 private:
  SeriesAccumulator<Scalar> inclination_;
  SeriesAccumulator<Scalar> toolface_;
  int points_ = 0;
  int toolface_undefined_ = 0;
  int rejected_ = 0;
};

/// Toolface error T_solved − T_ref wrapped into (−180°, 180°], degrees.
template <class Scalar>
[[nodiscard]] Scalar toolface_error_deg(Scalar toolface_solved_deg,
                                        Scalar toolface_ref_deg) noexcept {
  return wrap_deg_180(toolface_solved_deg - toolface_ref_deg);
}

// ---------------------------------------------------------------------------------------------

template <class Scalar>
void SeriesAccumulator<Scalar>::add(Scalar x) noexcept {
  ++count_;
  const Scalar delta = x - mean_;
  mean_ += delta / static_cast<Scalar>(count_);
  m2_ += delta * (x - mean_);
  sum_squares_ += x * x;
  min_ = std::min(min_, x);
  max_ = std::max(max_, x);
}

template <class Scalar>
SeriesStats<Scalar> SeriesAccumulator<Scalar>::result() const noexcept {
  SeriesStats<Scalar> s;
  s.count = count_;
  if (count_ == 0) return s;
  s.mean = mean_;
  s.min = min_;
  s.max = max_;
  s.peak_to_peak = max_ - min_;
  s.rms = std::sqrt(sum_squares_ / static_cast<Scalar>(count_));
  s.max_abs = std::max(std::abs(min_), std::abs(max_));
  if (count_ >= 2) s.std_dev = std::sqrt(m2_ / static_cast<Scalar>(count_ - 1));
  return s;
}

template <class Scalar>
void ErrorAccumulator<Scalar>::add(Scalar inclination_ref_deg, Scalar toolface_ref_deg,
                                   const AttitudeDeg<Scalar>& solved) noexcept {
  ++points_;
  if (!solved.inclination_valid() || !std::isfinite(inclination_ref_deg)) {
    ++rejected_;
    return;
  }
  inclination_.add(solved.inclination_deg - inclination_ref_deg);
  if (solved.toolface_valid() && inclination_ref_deg > Scalar(0) &&
      std::isfinite(toolface_ref_deg)) {
    toolface_.add(toolface_error_deg(solved.toolface_deg, toolface_ref_deg));
  } else {
    ++toolface_undefined_;
  }
}

template <class Scalar>
ErrorStats<Scalar> ErrorAccumulator<Scalar>::result() const noexcept {
  return {inclination_.result(), toolface_.result(), points_, toolface_undefined_, rejected_};
}

}  // namespace balcal
