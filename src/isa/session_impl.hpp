// Included once per instruction set by session_<isa>.cpp (generated from session.cpp.in), which
// defines BALCAL_APP_SESSION_FN and BALCAL_APP_SWEEPS_FN (the kernels' names in
// balcal::app::detail) and is compiled with that set's flags and -ffp-contract=off
// (src/CMakeLists.txt): no multiply-add may be fused, or the lanes would not repeat the scalar
// simulator's roundings. Everything but the kernel itself has internal linkage, so no inline
// function of this file can stand in for another object's (batch_solver.hpp, "One-definition
// rule").
#include <algorithm>
#include <array>
#include <cfloat>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numbers>

#include <xsimd/xsimd.hpp>

#include "balcal/angles.hpp"
#include "balcal/detail/trig_kernel.hpp"
#include "sim/session_kernels.hpp"
#include "sim/turntable_geometry.hpp"

namespace balcal::app {

namespace detail {
std::size_t BALCAL_APP_SESSION_FN(const SessionModel& model, const SessionBlock& block) noexcept;
void BALCAL_APP_SWEEPS_FN(const SweepBlock& block) noexcept;
}  // namespace detail

namespace {

namespace trig_kernel = balcal::detail::trig_kernel;
using V = xsimd::batch<double>;
using M = xsimd::batch_bool<double>;
constexpr std::size_t lanes = V::size;

/// trunc(x), exact for |x| < 2^52 (the caller checks): |x| rounded to an integer by adding and
/// subtracting 2^52 (both exact there), one less where that rounded up, the sign of x back.
[[gnu::always_inline]] inline V trunc_v(const V& x) noexcept {
  const V ax = xsimd::abs(x);
  const V big(0x1p52);
  const V r = (ax + big) - big;
  return xsimd::copysign(xsimd::select(r > ax, r - V(1.0), r), x);
}

/// round_half_away() of simulate.cpp for |x| < 2^52; `bad` gets the other lanes.
[[gnu::always_inline]] inline V round_half_away_v(const V& x, M& bad) noexcept {
  bad = bad || !(xsimd::abs(x) < V(0x1p52));
  const V t = trunc_v(x);
  const V fraction = x - t;
  const V up = xsimd::select(fraction >= V(0.5), V(1.0), V(0.0));
  const V down = xsimd::select(fraction <= V(-0.5), V(1.0), V(0.0));
  return xsimd::copysign((t + up) - down, x);
}

/// fmod(deg, 360) for finite |deg| < 2^44 (the caller checks): deg − 360·k with k the truncated
/// quotient, exact (360·k is an integer below 2^53, a multiple of ulp(deg), and so is the
/// difference, below 360 in magnitude), with fmod's sign of zero. k is never off by one: the
/// quotient is at least n when deg ≥ 360n (rounding is monotonic and n representable), and the
/// double below 360n divided by 360 is at least 0.7 spacings below n, so it rounds below n.
[[gnu::always_inline]] inline V fmod_360_v(const V& deg) noexcept {
  const V k = trunc_v(deg / V(360.0));
  return xsimd::copysign(deg - V(360.0) * k, deg);
}

constexpr bool power_of_two(int n) noexcept { return n > 0 && (n & (n - 1)) == 0; }

/// balcal::sincos_deg_poly(), lane by lane; `bad` gets the lanes it does not cover (non-finite
/// or |deg| ≥ 2^44).
[[gnu::always_inline]] inline SinCos<V> sincos_deg_poly_v(const V& deg, M& bad) noexcept {
  bad = bad || !(xsimd::abs(deg) < V(0x1p44));  // NaN too
  // wrap_deg_360(): fmod only outside (−360, 360), then into [0, 360).
  const M inside = deg > V(-360.0) && deg < V(360.0);
  V a = xsimd::all(inside) ? deg : xsimd::select(inside, deg, fmod_360_v(deg));
  a = xsimd::select(a < V(0.0), a + V(360.0), a);
  a = xsimd::select(a >= V(360.0), V(0.0), a);
  // q = (int)((a + 45)/90) in 0..4, kept as a double, without the division: with h = a + 45
  // rounded, fl(h/90) ≥ k exactly when h ≥ 90·k, for k = 1..4 (h ≥ 90k gives h/90 ≥ k; the
  // double below 90k divided by 90 is k − ulp(90k)/90, which rounds to the double below k:
  // ulp(90k)/90 exceeds half the spacing below k but not 1.5 times it, for each k).
  const V h = a + V(45.0);
  const V q =
      (xsimd::select(h >= V(90.0), V(1.0), V(0.0)) + xsimd::select(h >= V(180.0), V(1.0), V(0.0))) +
      (xsimd::select(h >= V(270.0), V(1.0), V(0.0)) + xsimd::select(h >= V(360.0), V(1.0), V(0.0)));
  const V x = (a - V(90.0) * q) * V(std::numbers::pi / 180.0);  // balcal::deg_to_rad()
  // trig_kernel::sin_kernel and cos_kernel.
  const V z = x * x;
  const V s = xsimd::copysign(x + (z * x) * trig_kernel::sin_poly(z), x);
  const V c = trig_kernel::cos_kernel_of_square(z);
  // The quadrant: q & 1, q & 2, (q + 1) & 2 of sincos_deg_poly (q = 4 acts as 0).
  const M odd = (q == V(1.0)) || (q == V(3.0));
  const V sign_sin = xsimd::select((q == V(2.0)) || (q == V(3.0)), V(-1.0), V(1.0));
  const V sign_cos = xsimd::select((q == V(1.0)) || (q == V(2.0)), V(-1.0), V(1.0));
  return {sign_sin * xsimd::select(odd, c, s), sign_cos * xsimd::select(odd, s, c)};
}

/// turntable_gravity()'s sines and cosines in the lanes, TrigMethod::polynomial: `bad` gets the
/// lanes these do not cover (sincos_deg_poly_v()'s, and a tilt beyond θ = π/4, whose factors the
/// scalar code takes from the C library).
struct PolynomialLanes {
  M bad = M(false);

  [[gnu::always_inline]] SinCos<V> sincos_deg(const V& deg) noexcept {
    return sincos_deg_poly_v(deg, bad);
  }
  [[gnu::always_inline]] TiltFactors<V> tilt_factors(const V& z) noexcept {
    bad = bad || !(z <= V(polynomial_tilt_max_square));
    return polynomial_tilt_factors(z);
  }
};

/// Positions [p, p + lanes) of the block; false (nothing written) when a lane needs the scalar
/// code.
[[gnu::always_inline]] inline bool simulate_lanes(const SessionModel& m, const SessionBlock& b,
                                                  std::size_t p) noexcept {
  const auto normal = [&](std::size_t k) { return V::load_unaligned(b.normals + k * b.count + p); };
  PolynomialLanes trig;
  // draw_turntable_deviation() from the given deviates; axis_angles().
  const V inclination_error = V(m.inclination_noise_deg) * normal(0);
  const V toolface_error = V(m.toolface_noise_deg) * normal(1);
  const V play_x = V(m.axis_play_deg) * normal(2);
  const V play_y = V(m.axis_play_deg) * normal(3);
  const V axis_i = V::load_unaligned(b.encoder_inclination_deg + p) + inclination_error;
  const V axis_t = V::load_unaligned(b.encoder_toolface_deg + p) + toolface_error;

  const std::array<V, 3> g = turntable_gravity(m.turntable, axis_i, axis_t, play_x, play_y, trig);
  const std::array<V, 3> out = balcal::accelerometer_reading(m.accelerometer, g);  // volts

  // The readings: noise, rounding to the decimals, their mean.
  V sum[3] = {V(0.0), V(0.0), V(0.0)};
  const V noise(m.noise_v);
  const V scale(m.round_scale);
  M beyond_rounding(false);
  for (int r = 0; r < b.readings; ++r) {
    for (int i = 0; i < 3; ++i) {
      const V noisy = out[i] + noise * normal(static_cast<std::size_t>(4 + 3 * r + i));
      // round_to_scale(): + 0.0 turns −0 into +0.
      const V v = m.output_decimals < 0
                      ? noisy
                      : round_half_away_v(noisy * scale, beyond_rounding) / scale + V(0.0);
      sum[i] = sum[i] + v;
    }
  }
  if (xsimd::any(trig.bad || beyond_rounding)) return false;
  // sum/readings; a multiplication by 1/readings where that is a power of two (then both are
  // the correctly rounded x/readings: the same double).
  const V count(static_cast<double>(b.readings));
  for (int i = 0; i < 3; ++i) {
    double* const to = i == 0 ? b.mean_x : i == 1 ? b.mean_y : b.mean_z;
    const V mean = power_of_two(b.readings) ? sum[i] * V(1.0 / b.readings) : sum[i] / count;
    mean.store_unaligned(to + p);
  }
  return true;
}

// --- The sweeps' error statistics ----------------------------------------------------------

/// SeriesAccumulator<double>'s state in the lanes; add() where `m` is set.
struct SeriesLanes {
  // V(x) broadcasts; V{x} would be xsimd's initializer-list constructor.
  V count = V(0.0);
  V mean = V(0.0);
  V m2 = V(0.0);
  V sum_squares = V(0.0);
  V min = V(std::numeric_limits<double>::infinity());
  V max = V(-std::numeric_limits<double>::infinity());

  /// SeriesAccumulator::add(x), operation for operation.
  [[gnu::always_inline]] void add(const M& m, const V& x) noexcept {
    const V n = count + V(1.0);
    const V delta = x - mean;
    const V new_mean = mean + delta / n;
    count = xsimd::select(m, n, count);
    m2 = xsimd::select(m, m2 + delta * (x - new_mean), m2);
    mean = xsimd::select(m, new_mean, mean);
    sum_squares = xsimd::select(m, sum_squares + x * x, sum_squares);
    min = xsimd::select(m && x < min, x, min);  // std::min(min, x)
    max = xsimd::select(m && max < x, x, max);  // std::max(max, x)
  }

  /// The state of every lane.
  void store(SeriesMoments* out) const noexcept {
    alignas(64) double v[6][lanes];
    count.store_aligned(v[0]);
    mean.store_aligned(v[1]);
    m2.store_aligned(v[2]);
    sum_squares.store_aligned(v[3]);
    min.store_aligned(v[4]);
    max.store_aligned(v[5]);
    for (std::size_t i = 0; i < lanes; ++i)
      out[i] = {v[0][i], v[1][i], v[2][i], v[3][i], v[4][i], v[5][i]};
  }
};

/// wrap_deg_180() of every lane where `m` is set (the others: anything).
[[gnu::always_inline]] inline V wrap_deg_180_v(const V& deg, const M& m) noexcept {
  const M inside = deg > V(-360.0) && deg < V(360.0);
  V r = deg;
  if (!xsimd::all(inside || !m)) {
    // Outside (−360, 360), which a difference of two angles in [0°, 360°] never is: fmod lane
    // by lane, as the scalar function (non-finite lanes stay as they are).
    alignas(64) double lane[lanes];
    deg.store_aligned(lane);
    for (double& x : lane) {
      if (!(x > -360.0 && x < 360.0) && std::isfinite(x)) x = std::fmod(x, 360.0);
    }
    r = V::load_aligned(lane);
  }
  r = xsimd::select(r > V(180.0), r - V(360.0), r);
  return xsimd::select(r <= V(-180.0), r + V(360.0), r);
}

/// Cells [first_cell, first_cell + lanes) of the block, lane i the cell first_cell + i while
/// it is below `end` (the others repeat the last cell and are not written).
[[gnu::always_inline]] inline void accumulate_lanes(const SweepBlock& b, std::size_t first_cell,
                                                    std::size_t end) noexcept {
  std::size_t cell[lanes];
  alignas(64) double reference_inclination[lanes];
  for (std::size_t i = 0; i < lanes; ++i) {
    cell[i] = std::min(first_cell + i, end - 1);
    reference_inclination[i] = b.inclination_ref_deg[cell[i]];
  }
  const V inclination_ref = V::load_aligned(reference_inclination);
  // ErrorAccumulator::add()'s tests that do not depend on the point.
  const M inclination_ref_finite = xsimd::abs(inclination_ref) <= V(DBL_MAX);
  const M inclination_ref_positive = inclination_ref > V(0.0);
  SeriesLanes dI;
  SeriesLanes dT;
  V rejected(0.0);
  V toolface_undefined(0.0);
  // The lanes' points, a chunk at a time, transposed first (lane i of row t: cell i's point t):
  // the vector loop then loads whole rows, instead of waiting on rows just stored lane by lane.
  constexpr std::size_t chunk = 64;
  alignas(64) double solved_i[chunk][lanes];
  alignas(64) double solved_t[chunk][lanes];
  alignas(64) double inclination_valid[chunk][lanes];
  alignas(64) double toolface_valid[chunk][lanes];
  for (std::size_t t0 = 0; t0 < b.sweep; t0 += chunk) {
    const std::size_t n = std::min(chunk, b.sweep - t0);
    for (std::size_t i = 0; i < lanes; ++i) {
      const std::size_t at = b.first[cell[i]] + t0;
      for (std::size_t t = 0; t < n; ++t) {
        solved_i[t][i] = b.solved_inclination_deg[at + t];
        solved_t[t][i] = b.solved_toolface_deg[at + t];
        const balcal::AttitudeStatus status = b.solved_status[at + t];
        inclination_valid[t][i] = status == balcal::AttitudeStatus::ok ||
                                          status == balcal::AttitudeStatus::toolface_undefined
                                      ? 1.0
                                      : 0.0;
        toolface_valid[t][i] = status == balcal::AttitudeStatus::ok ? 1.0 : 0.0;
      }
    }
    for (std::size_t t = 0; t < n; ++t) {
      const double toolface_ref = b.toolface_ref_deg[t0 + t];
      const M counted = (V::load_aligned(inclination_valid[t]) != V(0.0)) && inclination_ref_finite;
      const M toolface = counted && (V::load_aligned(toolface_valid[t]) != V(0.0)) &&
                         inclination_ref_positive && M(std::isfinite(toolface_ref));
      rejected = rejected + xsimd::select(counted, V(0.0), V(1.0));
      toolface_undefined = toolface_undefined + xsimd::select(counted && !toolface, V(1.0), V(0.0));
      dI.add(counted, V::load_aligned(solved_i[t]) - inclination_ref);
      dT.add(toolface, wrap_deg_180_v(V::load_aligned(solved_t[t]) - V(toolface_ref), toolface));
    }
  }
  SeriesMoments inclination[lanes];
  SeriesMoments toolface[lanes];
  alignas(64) double rejected_count[lanes];
  alignas(64) double undefined_count[lanes];
  dI.store(inclination);
  dT.store(toolface);
  rejected.store_aligned(rejected_count);
  toolface_undefined.store_aligned(undefined_count);
  for (std::size_t i = 0; i < lanes && first_cell + i < end; ++i) {
    b.out[first_cell + i] = sweep_stats({inclination[i], toolface[i], static_cast<double>(b.sweep),
                                         undefined_count[i], rejected_count[i]});
  }
}

}  // namespace

void detail::BALCAL_APP_SWEEPS_FN(const SweepBlock& block) noexcept {
  for (std::size_t c = 0; c < block.cells; c += lanes) accumulate_lanes(block, c, block.cells);
}

std::size_t detail::BALCAL_APP_SESSION_FN(const SessionModel& model,
                                          const SessionBlock& block) noexcept {
  std::size_t scalar = 0;
  std::size_t p = 0;
  for (; p + lanes <= block.count; p += lanes) {
    if (!simulate_lanes(model, block, p)) {
      detail::simulate_means_scalar(model, block, p, p + lanes);
      scalar += lanes;
    }
  }
  if (p < block.count) {
    detail::simulate_means_scalar(model, block, p, block.count);
    scalar += block.count - p;
  }
  return scalar;
}

}  // namespace balcal::app
