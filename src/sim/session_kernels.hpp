#pragma once
/// \file session_kernels.hpp
/// Two stages of a Monte Carlo trial, vectorised and compiled once per instruction set
/// (src/isa/session_dispatch.hpp; session_<isa>.cpp generated from src/isa/session.cpp.in, built
/// with -ffp-contract=off).
/// Every lane runs the scalar code's operations in the same order, so the results are the scalar
/// ones bit for bit on every set (tests/test_session_kernels.cpp):
///
/// - the simulation of a turntable session, lanes across positions: the scalar simulator's means
///   (simulate.cpp, TrigMethod::polynomial). Lanes the vector code does not cover (a non-finite
///   value, an angle beyond 2^44°, a tilt beyond 45°, a rounding beyond 2^52) are handed to the
///   scalar code, a vector at a time. The normal deviates are drawn first, by the scalar
///   generator in the scalar simulator's order (draw_position_normals()), one row per deviate;
/// - the error statistics of the sweeps, lanes across cells: balcal::ErrorAccumulator's.

#include <cstddef>

#include "balcal/attitude.hpp"
#include "balcal/stats.hpp"
#include "sim/simulate.hpp"

namespace balcal::app {

/// The model's constants as plain doubles, for TrigMethod::polynomial: copies of the prepared
/// model's terms (the kernels broadcast them; no Eigen call in a per-instruction-set unit).
struct SessionModel {
  const PreparedModel* prepared = nullptr;           ///< for the scalar fall-back
  double inclination_noise_deg = 0;                  ///< σ of the inclination positioning error
  double toolface_noise_deg = 0;                     ///< σ of the toolface positioning error
  double axis_play_deg = 0;                          ///< σ of each bearing play component
  TurntableTerms turntable;                          ///< PreparedModel::turntable
  balcal::AccelerometerTerms<double> accelerometer;  ///< PreparedModel::accelerometer
  double noise_v = 0;                                ///< PreparedModel::noise_v
  double round_scale = 1;                            ///< PreparedModel::round_scale
  int output_decimals = 5;                           ///< < 0: no rounding
};

/// The SessionModel of `prepared` (which must outlive it).
[[nodiscard]] SessionModel session_model(const PreparedModel& prepared) noexcept;

/// Deviates of one position: 4 for the turntable (inclination, toolface, play x, play y), then 3
/// per reading (x, y, z).
[[nodiscard]] constexpr std::size_t normals_per_position(int readings) noexcept {
  return 4 + 3 * static_cast<std::size_t>(readings);
}

/// A block of positions for SimulateMeansFn: inputs and outputs, `count` each.
struct SessionBlock {
  std::size_t count = 0;
  /// The nominal positions as the encoders reach them, encoder_angle_deg() of each (the same
  /// for every trial: computed once).
  const double* encoder_inclination_deg = nullptr;
  const double* encoder_toolface_deg = nullptr;
  int readings = 1;  ///< readings per position, ≥ 1
  /// normals_per_position(readings) rows of `count`: deviate k of position p at [k·count + p].
  const double* normals = nullptr;
  double* mean_x = nullptr;  ///< the mean reading, volts
  double* mean_y = nullptr;
  double* mean_z = nullptr;
};

/// Draws the deviates of `positions` positions, position after position, each
/// normals_per_position(readings) in the order the scalar simulator draws them, into
/// out[k·positions + p].
void draw_position_normals(Rng& rng, int readings, std::size_t positions, double* out) noexcept;

/// The mean reading of every position of a block: simulate_position_mean_v() with the deviates
/// given instead of drawn (TrigMethod::polynomial). Returns how many positions the scalar code
/// computed (a partial last vector, and the vectors with a lane the vector code does not cover).
using SimulateMeansFn = std::size_t (*)(const SessionModel&, const SessionBlock&) noexcept;

// --- The error statistics of many sweeps ------------------------------------------------------

/// One SeriesAccumulator's state (balcal::SeriesAccumulator::from_state()).
struct SeriesMoments {
  double count = 0;
  double mean = 0;
  double m2 = 0;
  double sum_squares = 0;
  double min = 0;
  double max = 0;
};

/// One ErrorAccumulator's state.
struct SweepMoments {
  SeriesMoments inclination;
  SeriesMoments toolface;
  double points = 0;
  double toolface_undefined = 0;
  double rejected = 0;
};

/// The ErrorStats of an accumulator in that state.
[[nodiscard]] balcal::ErrorStats<double> sweep_stats(const SweepMoments& m) noexcept;

/// Sweeps (cells) for AccumulateSweepsFn: each cell's solved points against the references.
struct SweepBlock {
  std::size_t cells = 0;
  std::size_t sweep = 0;                        ///< points per cell
  const std::size_t* first = nullptr;           ///< [cells]: the index of cell c's point 0 below
  const double* inclination_ref_deg = nullptr;  ///< [cells]: cell c's reference inclination
  const double* toolface_ref_deg = nullptr;     ///< [sweep]: the reference toolfaces
  const double* solved_inclination_deg = nullptr;
  const double* solved_toolface_deg = nullptr;
  const balcal::AttitudeStatus* solved_status = nullptr;
  balcal::ErrorStats<double>* out = nullptr;  ///< [cells]
};

/// For each cell c: ErrorAccumulator::add(inclination_ref_deg[c], toolface_ref_deg[t], solved
/// point first[c] + t) for t = 0, 1, ... in turn, then result(), into out[c]: the same bits, the
/// vector kernels running several cells' accumulators in their lanes.
using AccumulateSweepsFn = void (*)(const SweepBlock&) noexcept;

namespace detail {
/// The "scalar" set's AccumulateSweepsFn: ErrorAccumulator itself (session_kernels.cpp).
void accumulate_sweeps_scalar_set(const SweepBlock& block) noexcept;

/// The scalar reference, positions [begin, end) of the block (simulate.cpp: the app's own flags
/// with -ffp-contract=off, never those of a wider instruction set).
void simulate_means_scalar(const SessionModel& model, const SessionBlock& block, std::size_t begin,
                           std::size_t end) noexcept;
/// The whole block by the scalar reference: the "scalar" set's kernel.
std::size_t simulate_means_scalar_set(const SessionModel& model,
                                      const SessionBlock& block) noexcept;
// The SIMD sets' kernels, simulate_means_<isa> and accumulate_sweeps_<isa>, are declared where
// they are defined and used: src/isa/session_impl.hpp and session_dispatch.cpp.
}  // namespace detail

}  // namespace balcal::app
