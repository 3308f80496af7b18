#include "sim/simulate.hpp"

#include <algorithm>
#include <cmath>
#include <ostream>

#include <fmt/format.h>

#include "balcal/angles.hpp"
#include "balcal/attitude.hpp"
#include "sim/model_file.hpp"
#include "sim/session_kernels.hpp"

namespace balcal::app {

const char* to_string(TrigMethod method) noexcept {
  return method == TrigMethod::polynomial ? "polynomial" : "libm";
}

// --- Models and plans ----------------------------------------------------------------------------

SensorModel default_sensor_model() {
  // docs/simulator.md explains each value and shows what the paper's evaluation gives with them.
  SensorModel m;
  m.sensitivity_v_per_g = 5.0;
  m.scale_error_ppm = {420, -310, 150};
  m.bias_mg = {1.2, 2.4, -1.2};
  m.misalignment_mrad = {{{0, 0.35, -0.6}, {-0.25, 0, 0.45}, {0.3, -0.4, 0}}};
  m.quadratic_ug_per_g2 = {40, -30, 25};
  m.cross_axis_ug_per_g2 = {{{0, 15, -20}, {10, 0, 25}, {-15, 20, 0}}};
  m.noise_uv_rms = 130;
  m.output_decimals = 5;
  m.encoder_resolution_deg = 0.018;
  m.inclination_positioning_noise_deg = 0.0008;
  m.toolface_positioning_noise_deg = 0.002;
  m.axis_play_deg = 0.0002;
  m.base_tilt_inclination_deg = 0.012;
  m.base_tilt_cross_deg = 0.011;
  m.wobble_deg = 0.0017;
  m.wobble_harmonic = 2;
  m.wobble_phase_deg = 30;
  // Temperature: of the order of a navigation-grade quartz-flexure accelerometer's raw
  // coefficients (docs/simulator.md, "Temperature").
  m.reference_temperature_c = 25;
  m.scale_tc_ppm = {{{120, -90, 150}, {0.25, -0.2, 0.3}, {-2.0e-4, 1.5e-4, 2.5e-4}}};
  m.bias_tc_ug = {{{20, -15, 25}, {0.06, 0.05, -0.08}, {-2.0e-4, 1.5e-4, 2.5e-4}}};
  m.misalignment_tc_urad_per_c = {{{0, 1.5, -1.0}, {-1.2, 0, 2.0}, {0.8, -1.5, 0}}};
  m.temperature_lag_positions = 0;
  return m;
}

SensorModel model_at_temperature(const SensorModel& model, double temperature_c) {
  SensorModel m = model;
  const double d = temperature_c - model.reference_temperature_c;
  if (d == 0) return m;
  const std::array<double, 3> powers{d, d * d, d * d * d};
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) {
      m.scale_error_ppm[i] += model.scale_tc_ppm[k][i] * powers[k];
      m.bias_mg[i] += 1e-3 * model.bias_tc_ug[k][i] * powers[k];
    }
    for (int j = 0; j < 3; ++j) {
      if (i != j) m.misalignment_mrad[i][j] += 1e-3 * model.misalignment_tc_urad_per_c[i][j] * d;
    }
  }
  return m;
}

balcal::AccelerometerModel<double> accelerometer_model(const SensorModel& model) {
  balcal::AccelerometerModel<double> a;
  Eigen::Matrix3d misalignment_mrad;
  for (int i = 0; i < 3; ++i) {
    const auto k = static_cast<std::size_t>(i);
    a.scale_error_ppm(i) = model.scale_error_ppm[k];
    a.bias_mg(i) = model.bias_mg[k];
    a.quadratic_ug_per_g2(i) = model.quadratic_ug_per_g2[k];
    for (int j = 0; j < 3; ++j) {
      misalignment_mrad(i, j) = model.misalignment_mrad[k][static_cast<std::size_t>(j)];
      a.cross_axis_ug_per_g2(i, j) = model.cross_axis_ug_per_g2[k][static_cast<std::size_t>(j)];
    }
  }
  a.sensitivity = model.sensitivity_v_per_g;
  a.axes = balcal::misaligned_axes(misalignment_mrad);
  return a;
}

SensorModel ideal_sensor_model() {
  SensorModel m;
  m.encoder_resolution_deg = 0;
  m.wobble_harmonic = 0;
  return m;
}

SimulationPlan default_simulation_plan() { return SimulationPlan{}; }

long toolface_count(const SimulationPlan& plan) noexcept {
  if (!(plan.toolface_step_deg > 0) || !(plan.toolface_stop_deg >= plan.toolface_start_deg))
    return 0;
  const double n = std::floor(
      (plan.toolface_stop_deg - plan.toolface_start_deg) / plan.toolface_step_deg + 1e-9);
  if (!(n < 1e7)) return 10'000'000;
  return static_cast<long>(n) + 1;
}

namespace {

/// Calls each(position) for every position of plan_positions(), in order, without the list.
template <class Each>
void for_each_plan_position(const SimulationPlan& plan, Each&& each) {
  if (plan.tc_positions) {
    each(NominalPosition{90, 0});
    each(NominalPosition{90, 90});
    each(NominalPosition{0, 0});
  }
  const long n = toolface_count(plan);
  for (const double inclination : plan.set_inclinations_deg) {
    for (long k = 0; k < n; ++k) {
      each(NominalPosition{
          inclination, plan.toolface_start_deg + static_cast<double>(k) * plan.toolface_step_deg});
    }
  }
}

}  // namespace

std::vector<NominalPosition> plan_positions(const SimulationPlan& plan) {
  std::vector<NominalPosition> out;
  for_each_plan_position(plan, [&out](const NominalPosition& p) { out.push_back(p); });
  return out;
}

// --- The simulation ------------------------------------------------------------------------------

namespace {

/// std::round(x) (halves away from zero) without the libm call, which was 8 % of the simulator:
/// the baseline x86-64 target has no rounding instruction. Exact: for |x| < 2^52 the truncation
/// and x − trunc(x) are exact; larger and non-finite x go to std::round.
double round_half_away(double x) noexcept {
  if (!(std::abs(x) < 0x1p52)) return std::round(x);
  const double t = static_cast<double>(static_cast<std::int64_t>(x));
  const double fraction = x - t;
  // Selects, not branches: the fraction's side of ±0.5 is a coin toss, a mispredicted branch.
  const double up = fraction >= 0.5 ? 1.0 : 0.0;
  const double down = fraction <= -0.5 ? 1.0 : 0.0;
  return std::copysign((t + up) - down, x);  // integers below 2^53: exact; round(−0.3) is −0
}

double quantise(double angle_deg, double resolution_deg) noexcept {
  if (!(resolution_deg > 0)) return angle_deg;
  return resolution_deg * round_half_away(angle_deg / resolution_deg);
}

}  // namespace

namespace {

/// The turntable deviation of one position from its four standard normal deviates.
TurntableDeviation deviation_from(const SensorModel& model, double z0, double z1, double z2,
                                  double z3) noexcept {
  TurntableDeviation d;
  d.inclination_error_deg = model.inclination_positioning_noise_deg * z0;
  d.toolface_error_deg = model.toolface_positioning_noise_deg * z1;
  d.play_x_deg = model.axis_play_deg * z2;
  d.play_y_deg = model.axis_play_deg * z3;
  return d;
}

}  // namespace

TurntableDeviation draw_turntable_deviation(const SensorModel& model, Rng& rng) noexcept {
  const double z0 = rng.normal();  // drawn in this order
  const double z1 = rng.normal();
  const double z2 = rng.normal();
  const double z3 = rng.normal();
  return deviation_from(model, z0, z1, z2, z3);
}

namespace {

/// The turntable's constant terms: the wobble's, and the up direction in the frame of the
/// (tilted) base.
TurntableTerms turntable_terms(const SensorModel& model) noexcept {
  const Eigen::Vector3d up = Eigen::Vector3d(std::tan(deg_to_rad(model.base_tilt_inclination_deg)),
                                             std::tan(deg_to_rad(model.base_tilt_cross_deg)), 1.0)
                                 .normalized();
  return {static_cast<double>(model.wobble_harmonic),
          model.wobble_phase_deg,
          model.wobble_deg,
          {up(0), up(1), up(2)}};
}

struct AxisAngles {
  double inclination_deg;
  double toolface_deg;
};

AxisAngles axis_angles(const SensorModel& model, double nominal_inclination_deg,
                       double nominal_toolface_deg, const TurntableDeviation& deviation) noexcept {
  return {
      quantise(nominal_inclination_deg, model.encoder_resolution_deg) +
          deviation.inclination_error_deg,
      quantise(nominal_toolface_deg, model.encoder_resolution_deg) + deviation.toolface_error_deg};
}

/// TiltFactors of θ² = z ≥ 0 by the C library: cos θ, sin θ/θ and (1 − cos θ)/θ² of θ = √z
/// (Eigen::AngleAxis's factors: its 1 − cos θ cancels for a tiny tilt, a few 1e-16 in g);
/// exactly 1, 1, ½ at z = 0.
TiltFactors<double> libm_tilt_factors(double z) noexcept {
  if (z == 0) return {1.0, 1.0, 0.5};
  const double angle = std::sqrt(z);
  const double c = std::cos(angle);
  return {c, std::sin(angle) / angle, (1.0 - c) / z};
}

/// turntable_gravity()'s sines and cosines for TrigMethod::libm: balcal::sincos_deg().
struct LibmTrig {
  static SinCos<double> sincos_deg(double deg) noexcept { return balcal::sincos_deg(deg); }
  static TiltFactors<double> tilt_factors(double z) noexcept { return libm_tilt_factors(z); }
};

/// turntable_gravity()'s sines and cosines for TrigMethod::polynomial: sincos_deg_poly(), the
/// tilt's polynomials up to θ = π/4 and the C library's beyond (a tilt of 45°, not a turntable).
struct PolynomialTrig {
  static SinCos<double> sincos_deg(double deg) noexcept { return sincos_deg_poly(deg); }
  static TiltFactors<double> tilt_factors(double z) noexcept {
    return z <= polynomial_tilt_max_square ? polynomial_tilt_factors(z) : libm_tilt_factors(z);
  }
};

/// The true g at the axis angles reached, by `trig`'s sines and cosines. Flattened: the sines
/// and cosines inlined, as the scalar Monte Carlo's inner loop wants them.
[[gnu::flatten]] Eigen::Vector3d gravity_at(const TurntableTerms& turntable, TrigMethod trig,
                                            const AxisAngles& axis,
                                            const TurntableDeviation& deviation) noexcept {
  const std::array<double, 3> g =
      trig == TrigMethod::polynomial
          ? turntable_gravity(turntable, axis.inclination_deg, axis.toolface_deg,
                              deviation.play_x_deg, deviation.play_y_deg, PolynomialTrig{})
          : turntable_gravity(turntable, axis.inclination_deg, axis.toolface_deg,
                              deviation.play_x_deg, deviation.play_y_deg, LibmTrig{});
  return {g[0], g[1], g[2]};
}

/// v rounded to the decimals whose scale is 10^decimals (scale computed once by the caller).
double round_to_scale(double v, double scale) noexcept {
  return round_half_away(v * scale) / scale + 0.0;  // + 0.0: no "-0.00000"
}

/// One axis of one reading: the noise-free output plus noise_v·z, rounded to the decimals of
/// `scale` (not rounded when decimals < 0).
double reading_axis_v(double output_v, double noise_v, double z, int decimals,
                      double scale) noexcept {
  const double noisy = output_v + noise_v * z;
  return decimals < 0 ? noisy : round_to_scale(noisy, scale);
}

}  // namespace

TrueAttitude true_attitude(const SensorModel& model, double nominal_inclination_deg,
                           double nominal_toolface_deg,
                           const TurntableDeviation& deviation) noexcept {
  TrueAttitude a;
  const AxisAngles axis =
      axis_angles(model, nominal_inclination_deg, nominal_toolface_deg, deviation);
  a.axis_inclination_deg = axis.inclination_deg;
  a.axis_toolface_deg = axis.toolface_deg;
  a.gravity_g = gravity_at(turntable_terms(model), TrigMethod::libm, axis, deviation);
  const AttitudeDeg<double> solved = solve_attitude_deg<double>(a.gravity_g);
  a.inclination_deg = solved.inclination_deg;
  a.toolface_deg = solved.toolface_valid() ? solved.toolface_deg : 0.0;
  return a;
}

TrueAttitude true_attitude(const SensorModel& model, double nominal_inclination_deg,
                           double nominal_toolface_deg, Rng& rng) noexcept {
  return true_attitude(model, nominal_inclination_deg, nominal_toolface_deg,
                       draw_turntable_deviation(model, rng));
}

Eigen::Vector3d sensor_output_v(const SensorModel& model,
                                const Eigen::Vector3d& gravity_g) noexcept {
  return accelerometer_model(model).reading(gravity_g);
}

namespace {

double round_scale_of(int decimals) noexcept {
  return decimals >= 0 ? std::pow(10.0, decimals) : 1.0;
}

/// The noise (noise_v·N(0, 1) per axis) and the rounding of one reading.
Eigen::Vector3d noisy_rounded(Eigen::Vector3d v, double noise_v, int decimals, double scale,
                              Rng& rng) noexcept {
  for (int i = 0; i < 3; ++i) v(i) = reading_axis_v(v(i), noise_v, rng.normal(), decimals, scale);
  return v;
}

}  // namespace

Eigen::Vector3d simulate_reading_v(const SensorModel& model, const Eigen::Vector3d& gravity_g,
                                   Rng& rng) noexcept {
  return noisy_rounded(sensor_output_v(model, gravity_g), 1e-6 * model.noise_uv_rms,
                       model.output_decimals, round_scale_of(model.output_decimals), rng);
}

PreparedModel::PreparedModel(const SensorModel& m, TrigMethod trig_method) noexcept
    : model(m),
      trig(trig_method),
      accelerometer(accelerometer_model(m).terms()),
      turntable(turntable_terms(m)),
      noise_v(1e-6 * m.noise_uv_rms),
      round_scale(round_scale_of(m.output_decimals)) {}

Eigen::Vector3d true_gravity_g(const PreparedModel& prepared, double nominal_inclination_deg,
                               double nominal_toolface_deg,
                               const TurntableDeviation& deviation) noexcept {
  return gravity_at(
      prepared.turntable, prepared.trig,
      axis_angles(prepared.model, nominal_inclination_deg, nominal_toolface_deg, deviation),
      deviation);
}

double encoder_angle_deg(const SensorModel& model, double nominal_deg) noexcept {
  return quantise(nominal_deg, model.encoder_resolution_deg);
}

[[gnu::flatten]] Eigen::Vector3d sensor_output_v(const PreparedModel& prepared,
                                                 const Eigen::Vector3d& gravity_g) noexcept {
  const std::array<double, 3> v = balcal::accelerometer_reading(
      prepared.accelerometer, std::array<double, 3>{gravity_g(0), gravity_g(1), gravity_g(2)});
  return {v[0], v[1], v[2]};
}

Eigen::Vector3d reading_from_output_v(const PreparedModel& prepared,
                                      const Eigen::Vector3d& output_v, Rng& rng) noexcept {
  return noisy_rounded(output_v, prepared.noise_v, prepared.model.output_decimals,
                       prepared.round_scale, rng);
}

Eigen::Vector3d simulate_position_mean_v(const PreparedModel& prepared,
                                         double nominal_inclination_deg,
                                         double nominal_toolface_deg, int readings,
                                         Rng& rng) noexcept {
  const TurntableDeviation d = draw_turntable_deviation(prepared.model, rng);
  const Eigen::Vector3d out = sensor_output_v(
      prepared, true_gravity_g(prepared, nominal_inclination_deg, nominal_toolface_deg, d));
  // The readings' normal deviates drawn first, a block at a time (the same sequence): the noise
  // and rounding arithmetic of a block, divisions included, then overlaps instead of waiting on
  // each deviate's log and square root in turn.
  constexpr int block = 8;
  std::array<double, 3 * block> z;
  const SensorModel& m = prepared.model;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int first = 0; first < readings; first += block) {
    const int n = std::min(block, readings - first);
    for (int k = 0; k < 3 * n; ++k) z[static_cast<std::size_t>(k)] = rng.normal();
    for (int r = 0; r < n; ++r) {
      Eigen::Vector3d v;
      for (int i = 0; i < 3; ++i) {
        v(i) = reading_axis_v(out(i), prepared.noise_v, z[static_cast<std::size_t>(3 * r + i)],
                              m.output_decimals, prepared.round_scale);
      }
      sum += v;
    }
  }
  return sum / static_cast<double>(readings);
}

namespace {

/// The temperatures of one position: the sensor's and the recorded one, °C (NaN without).
struct PositionTemperature {
  double sensor_c = std::numeric_limits<double>::quiet_NaN();
  double recorded_c = std::numeric_limits<double>::quiet_NaN();
};

/// Calls each(position, reading, temperature) for every reading of the plan, in file order: the
/// one sequence of draws simulate() and write_simulation_csv() share. The configuration is
/// validated first. With temperatures, the plan runs once per temperature (one generator for
/// the whole file); the sensor's temperature moves by temperature_rate_c_per_position per
/// position and the recorded one follows it with a first-order lag (r ← r + (t − r)·(1 − e^(−1/τ))
/// per position, r = t at the start of each session).
template <class Each>
void for_each_simulated_reading(const SensorModel& model, const SimulationPlan& plan,
                                std::uint64_t seed, const SimulationOptions& options, Each&& each) {
  validate(SimulationConfig{model, plan, seed}, "simulation");
  Rng rng(seed, options.normals);
  if (plan.temperatures_c.empty()) {
    const PreparedModel prepared(model, options.trig);
    for_each_plan_position(plan, [&](const NominalPosition& p) {
      const TurntableDeviation d = draw_turntable_deviation(model, rng);
      const Eigen::Vector3d output =
          sensor_output_v(prepared, true_gravity_g(prepared, p.inclination_deg, p.toolface_deg, d));
      for (int r = 0; r < plan.readings_per_position; ++r)
        each(p, reading_from_output_v(prepared, output, rng), PositionTemperature{});
    });
    return;
  }
  const double follow = model.temperature_lag_positions > 0
                            ? 1.0 - std::exp(-1.0 / model.temperature_lag_positions)
                            : 1.0;
  for (const double start_c : plan.temperatures_c) {
    PreparedModel prepared(model_at_temperature(model, start_c), options.trig);
    PositionTemperature t{start_c, start_c};
    long k = 0;
    for_each_plan_position(plan, [&](const NominalPosition& p) {
      if (k > 0 && plan.temperature_rate_c_per_position != 0) {
        t.sensor_c = start_c + plan.temperature_rate_c_per_position * static_cast<double>(k);
        t.recorded_c += (t.sensor_c - t.recorded_c) * follow;
        prepared = PreparedModel(model_at_temperature(model, t.sensor_c), options.trig);
      }
      ++k;
      const TurntableDeviation d = draw_turntable_deviation(prepared.model, rng);
      const Eigen::Vector3d output =
          sensor_output_v(prepared, true_gravity_g(prepared, p.inclination_deg, p.toolface_deg, d));
      for (int r = 0; r < plan.readings_per_position; ++r)
        each(p, reading_from_output_v(prepared, output, rng), t);
    });
  }
}

}  // namespace

std::vector<SimulatedReading> simulate(const SensorModel& model, const SimulationPlan& plan,
                                       std::uint64_t seed, const SimulationOptions& options) {
  std::vector<SimulatedReading> out;
  for_each_simulated_reading(
      model, plan, seed, options,
      [&out](const NominalPosition& p, const Eigen::Vector3d& v, const PositionTemperature& t) {
        out.push_back({p, v, t.sensor_c, t.recorded_c});
      });
  return out;
}

void write_simulation_csv(std::ostream& out, const SensorModel& model, const SimulationPlan& plan,
                          std::uint64_t seed) {
  const SimulationConfig config{model, plan, seed};
  validate(config, "simulation");

  fmt::memory_buffer buf;
  auto it = std::back_inserter(buf);
  fmt::format_to(
      it,
      "# Synthetic turntable data made by `balcal simulate`, not a measurement.\n"
      "# Error model and plan: docs/simulator.md. Readings ax, ay, az in volts at the nominal\n"
      "# sensitivity; inclination_deg and toolface_deg are the commanded (nominal) turntable\n"
      "# position, which the true attitude misses by the turntable errors below.\n"
      "# Regenerate byte for byte: balcal simulate --from THIS_FILE -o NEW_FILE\n");
  fmt::format_to(it, "{}", format_model(config, "# "));
  const bool temperatures = !plan.temperatures_c.empty();
  fmt::format_to(it, "inclination_deg,toolface_deg,ax,ay,az{}\n",
                 temperatures ? ",temperature_c" : "");
  const int d = model.output_decimals;
  // Streamed: the buffer goes to `out` every 256 KiB, so memory does not grow with the rows.
  constexpr std::size_t kChunk = std::size_t{1} << 18;
  const auto drain = [&] {
    out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
    buf.clear();
  };
  for_each_simulated_reading(
      model, plan, seed, SimulationOptions{},
      [&](const NominalPosition& p, const Eigen::Vector3d& v, const PositionTemperature& t) {
        auto row = std::back_inserter(buf);
        if (d >= 0) {
          fmt::format_to(row, "{},{},{:.{}f},{:.{}f},{:.{}f}", p.inclination_deg, p.toolface_deg,
                         v(0), d, v(1), d, v(2), d);
        } else {
          fmt::format_to(row, "{},{},{},{},{}", p.inclination_deg, p.toolface_deg, v(0), v(1),
                         v(2));
        }
        if (temperatures) fmt::format_to(row, ",{:.2f}", t.recorded_c);
        fmt::format_to(row, "\n");
        if (buf.size() >= kChunk) drain();
      });
  drain();
}

// --- The session kernels' scalar side (session_kernels.hpp) --------------------------------------

SessionModel session_model(const PreparedModel& prepared) noexcept {
  const SensorModel& m = prepared.model;
  SessionModel s;
  s.prepared = &prepared;
  s.inclination_noise_deg = m.inclination_positioning_noise_deg;
  s.toolface_noise_deg = m.toolface_positioning_noise_deg;
  s.axis_play_deg = m.axis_play_deg;
  s.turntable = prepared.turntable;
  s.accelerometer = prepared.accelerometer;
  s.noise_v = prepared.noise_v;
  s.round_scale = prepared.round_scale;
  s.output_decimals = m.output_decimals;
  return s;
}

void detail::simulate_means_scalar(const SessionModel& session, const SessionBlock& block,
                                   std::size_t begin, std::size_t end) noexcept {
  // simulate_position_mean_v(), operation for operation, with the deviates read from the block.
  const PreparedModel& prepared = *session.prepared;
  const SensorModel& m = prepared.model;
  for (std::size_t p = begin; p < end; ++p) {
    const auto z = [&](std::size_t k) { return block.normals[k * block.count + p]; };
    const TurntableDeviation d = deviation_from(m, z(0), z(1), z(2), z(3));
    // axis_angles() with the encoder's angles given.
    const AxisAngles axis{block.encoder_inclination_deg[p] + d.inclination_error_deg,
                          block.encoder_toolface_deg[p] + d.toolface_error_deg};
    const Eigen::Vector3d out =
        sensor_output_v(prepared, gravity_at(prepared.turntable, prepared.trig, axis, d));
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int r = 0; r < block.readings; ++r) {
      Eigen::Vector3d v;
      for (int i = 0; i < 3; ++i) {
        v(i) = reading_axis_v(out(i), prepared.noise_v, z(static_cast<std::size_t>(4 + 3 * r + i)),
                              m.output_decimals, prepared.round_scale);
      }
      sum += v;
    }
    const Eigen::Vector3d mean = sum / static_cast<double>(block.readings);
    block.mean_x[p] = mean(0);
    block.mean_y[p] = mean(1);
    block.mean_z[p] = mean(2);
  }
}

std::size_t detail::simulate_means_scalar_set(const SessionModel& session,
                                              const SessionBlock& block) noexcept {
  simulate_means_scalar(session, block, 0, block.count);
  return block.count;
}

}  // namespace balcal::app
