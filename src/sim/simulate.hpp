#pragma once
/// \file simulate.hpp
/// A realistic turntable simulator (docs/simulator.md): synthetic turntable CSV files
/// (docs/csv.md schema `inclination_deg,toolface_deg,ax,ay,az`) made from a documented error
/// model of a triaxial quartz-flexure accelerometer with analogue 5 V/g output and of a test
/// turntable (encoder quantisation, positioning noise, a tilted base and a wobbling toolface axis).
///
/// Everything is deterministic (the random numbers: random.hpp), so a file is regenerable byte for
/// byte from the model and seed written into its comment header (the model file: model_file.hpp).
///
/// Every position draws the same number of random deviates whatever the parameter values
/// (a term switched off is multiplied by zero, not skipped): two models run with one seed share
/// their random numbers, which keeps Monte Carlo comparisons of one term against another paired.

#include <array>
#include <cstdint>
#include <iosfwd>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "balcal/sensor.hpp"
#include "sim/random.hpp"
#include "sim/turntable_geometry.hpp"

namespace balcal::app {

// --- Turntable geometry -----------------------------------------------------------------------

/// How the simulator computes the sines and cosines of the turntable's rotations (the geometry
/// itself, turntable_gravity() of turntable_geometry.hpp, is the same for both).
enum class TrigMethod {
  /// balcal::sincos_deg() (the C library's sin and cos of the exactly reduced angle), the tilt's
  /// cos θ, sin θ/θ and (1 − cos θ)/θ² by the C library's sin and cos of θ = √(θ²) and θ/2: what
  /// `balcal simulate` and the bundled sample data use.
  libm,
  /// balcal::sincos_deg_poly() (the same reduction, fdlibm's minimax polynomials: within 2 ulp
  /// of sincos_deg), the tilt's three factors as polynomials in θ² (no square root, no division;
  /// the C library's beyond θ = 45°). g differs from libm's by a few 1e-16; a reading rounded to
  /// 5 decimals about once in 10⁹. About 2× faster geometry; the Monte Carlo's default
  /// (docs/design.md).
  polynomial,
};

/// "libm" or "polynomial".
[[nodiscard]] const char* to_string(TrigMethod method) noexcept;

// --- The error model --------------------------------------------------------------------------

/// Error model of the accelerometer triad and of the turntable (docs/simulator.md gives the
/// equations). Axis arrays are indexed x, y, z (0, 1, 2) in the tool (case) frame. Matrix entries
/// [i][j] with i = j are unused and must be 0. All defaults are those of default_sensor_model().
///
/// Sensor, per axis i with true specific force a = A·g (A: unit sensitive axes as rows):
///   V_i = sensitivity·[(1 + s_i)·a_i + b_i + q_i·a_i² + Σ_{j≠i} c_ij·a_i·a_j] + n_i,
/// rounded to output_decimals: balcal::AccelerometerModel (include/balcal/sensor.hpp, made by
/// accelerometer_model()) plus noise and rounding. Turntable: the true attitude is the nominal one
/// quantised to the encoder resolution, plus positioning noise, seen through the base tilt and the
/// axis wobble.
struct SensorModel {
  // Accelerometer triad.
  /// Nominal sensitivity of the analogue output, volts per g.
  double sensitivity_v_per_g = 5.0;
  /// Scale-factor error s_i of each axis, parts per million of the sensitivity.
  std::array<double, 3> scale_error_ppm{};
  /// Bias b_i of each axis, mg (1 mg = 1e-3 g; 5 mV at 5 V/g).
  std::array<double, 3> bias_mg{};
  /// Misalignment: [i][j] is the tilt of sensitive axis i towards case axis j, mrad; the
  /// sensitive axis is A_i = normalise(e_i + Σ_j m_ij·1e-3·e_j). The axes are not orthogonal.
  std::array<std::array<double, 3>, 3> misalignment_mrad{};
  /// Quadratic nonlinearity q_i (K2) of each axis, µg/g².
  std::array<double, 3> quadratic_ug_per_g2{};
  /// Cross-axis nonlinearity: [i][j] is the coefficient c_ij of a_i·a_j in axis i's output, µg/g².
  std::array<std::array<double, 3>, 3> cross_axis_ug_per_g2{};
  /// White noise added to every reading of every axis, µV rms at the analogue output.
  double noise_uv_rms = 0;
  /// Decimal places of the recorded volts (the paper keeps 5); −1: no rounding, shortest
  /// round-trip text in the CSV.
  int output_decimals = 5;

  // Turntable.
  /// Encoder resolution of both turntable axes, degrees: the table reaches the multiple of this
  /// nearest to the commanded angle; 0 = continuous.
  double encoder_resolution_deg = 0.018;
  /// Random positioning error (σ) of the inclination axis at each position, degrees.
  double inclination_positioning_noise_deg = 0;
  /// Random positioning error (σ) of the toolface axis at each position, degrees.
  double toolface_positioning_noise_deg = 0;
  /// Random tilt (σ per horizontal component) of the toolface axis in its bearings at each
  /// position (bearing play), degrees.
  double axis_play_deg = 0;
  /// Tilt of the turntable base from level, degrees: the component that adds to the inclination
  /// (about the inclination axis).
  double base_tilt_inclination_deg = 0;
  /// Tilt of the turntable base from level across the inclination plane, degrees: near vertical
  /// it turns the toolface by about atan(tilt/sin I).
  double base_tilt_cross_deg = 0;
  /// Wobble of the toolface axis: amplitude of its tilt, degrees ...
  double wobble_deg = 0;
  /// ... turning `wobble_harmonic` times per revolution of the toolface axis (in the frame of
  /// the inclination axis; 0 = a fixed tilt, −1 = a tilt fixed in the tool, which is a
  /// mounting misalignment) ...
  int wobble_harmonic = 2;
  /// ... with this phase at toolface 0, degrees.
  double wobble_phase_deg = 0;

  // Temperature (docs/simulator.md, "Temperature"). With Δ = t − reference_temperature_c, t the
  // sensor's temperature, axis i has the scale-factor error s_i + Σ_k scale_tc[k][i]·Δ^(k+1),
  // the bias b_i + 10⁻³·Σ_k bias_tc[k][i]·Δ^(k+1) and the misalignment
  // m_ij + 10⁻³·misalignment_tc[i][j]·Δ. At the reference temperature the model is the one
  // above, exactly.
  /// Temperature at which the terms above hold, °C.
  double reference_temperature_c = 25;
  /// Scale-factor temperature coefficients: [0] ppm/°C, [1] ppm/°C², [2] ppm/°C³, per axis.
  std::array<std::array<double, 3>, 3> scale_tc_ppm{};
  /// Bias temperature coefficients: [0] µg/°C, [1] µg/°C², [2] µg/°C³, per axis.
  std::array<std::array<double, 3>, 3> bias_tc_ug{};
  /// Misalignment drift: [i][j] of m_ij, µrad/°C (diagonal unused, 0).
  std::array<std::array<double, 3>, 3> misalignment_tc_urad_per_c{};
  /// Time constant of the recorded temperature behind the sensor's, positions (a first-order
  /// lag; 0: the recorded temperature is the sensor's).
  double temperature_lag_positions = 0;

  friend bool operator==(const SensorModel&, const SensorModel&) = default;
};

/// The accelerometer of `model` (its static terms, at the reference temperature) as the core's
/// sensor model: axes = balcal::misaligned_axes(misalignment_mrad), the other terms copied.
/// sensor_output_v() is its reading(); its affine() is what the error model predicts with.
[[nodiscard]] balcal::AccelerometerModel<double> accelerometer_model(const SensorModel& model);

/// The default model, chosen so that the paper's evaluation of its output gives figures of the
/// paper's order (docs/simulator.md has the table).
[[nodiscard]] SensorModel default_sensor_model();

/// The model's static terms at sensor temperature `temperature_c`: scale errors, biases and
/// misalignments moved by the temperature coefficients (the coefficients kept). At
/// reference_temperature_c it equals `model`.
[[nodiscard]] SensorModel model_at_temperature(const SensorModel& model, double temperature_c);

/// An ideal sensor and turntable: sensitivity 5 V/g, every error term 0, rounding to 5
/// decimals kept (set output_decimals = −1 to switch it off), encoder resolution 0.
[[nodiscard]] SensorModel ideal_sensor_model();

// --- The turntable plan -----------------------------------------------------------------------

/// A commanded (nominal) turntable position, degrees: what the CSV's reference columns hold.
struct NominalPosition {
  double inclination_deg = 0;
  double toolface_deg = 0;
};

/// What the simulated test runs: inclination sets swept in toolface, TC's three positions, and
/// the readings taken at each position.
struct SimulationPlan {
  /// Inclinations of the test sets, degrees (the paper's five by default).
  std::vector<double> set_inclinations_deg{5.004, 3.006, 1.998, 1.206, 0.612};
  /// Toolface sweep of every set, degrees: start, start + step, ... up to stop inclusive (both
  /// ends: 0° to 360° in 5° steps is 73 positions).
  double toolface_start_deg = 0;
  double toolface_stop_deg = 360;
  double toolface_step_deg = 5;
  /// Also record TC's positions first: x-up (I=90°, T=0°), y-up (90°, 90°), z-up (0°, 0°).
  bool tc_positions = true;
  /// Consecutive readings recorded at each position (the paper averages 4).
  int readings_per_position = 4;
  /// Sessions at these sensor temperatures, °C: the whole plan (TC's positions and every set)
  /// once per temperature, in this order, with a `temperature_c` column; empty: one session at
  /// the reference temperature and no temperature column.
  std::vector<double> temperatures_c{};
  /// Change of the sensor temperature per position within each session, °C (negative: a
  /// cooling sweep starting from the session's temperature); 0: soaked.
  double temperature_rate_c_per_position = 0;

  friend bool operator==(const SimulationPlan&, const SimulationPlan&) = default;
};

/// The default plan: the paper's five sets at 73 toolfaces each, TC's positions, 4 readings.
[[nodiscard]] SimulationPlan default_simulation_plan();

/// The positions of a plan in the order they are written: TC's three (when enabled), then each
/// set's toolface sweep in the order of set_inclinations_deg.
[[nodiscard]] std::vector<NominalPosition> plan_positions(const SimulationPlan& plan);

/// Number of toolfaces in the plan's sweep: start + k·step ≤ stop (with a tolerance of 1e-9
/// steps so that 360 is reached from 0 in 5° steps); 0 for an empty sweep, at most 10⁷ + 1.
[[nodiscard]] long toolface_count(const SimulationPlan& plan) noexcept;

/// The seed of the bundled data/sample_turntable.csv, and the default seed.
inline constexpr std::uint64_t sample_seed = 20240607;

/// Everything that makes a file: model, plan and seed. This is what the comment header of a
/// simulated file and a --model file hold.
struct SimulationConfig {
  SensorModel model = default_sensor_model();
  SimulationPlan plan = default_simulation_plan();
  std::uint64_t seed = sample_seed;

  friend bool operator==(const SimulationConfig&, const SimulationConfig&) = default;
};

// --- The simulation ---------------------------------------------------------------------------

/// The random part of one turntable position, drawn by draw_turntable_deviation().
struct TurntableDeviation {
  double inclination_error_deg = 0;  ///< positioning error of the inclination axis
  double toolface_error_deg = 0;     ///< positioning error of the toolface axis
  double play_x_deg = 0;             ///< bearing play tilt, about the inclination axis
  double play_y_deg = 0;             ///< bearing play tilt, across
};

/// Draws the positioning errors and bearing play of one position: always 4 normal deviates.
[[nodiscard]] TurntableDeviation draw_turntable_deviation(const SensorModel& model,
                                                          Rng& rng) noexcept;

/// The true attitude of the tool at a nominal position.
struct TrueAttitude {
  double inclination_deg = 0;  ///< true inclination of the tool axis, degrees
  double toolface_deg = 0;     ///< true gravity toolface, degrees in [0°, 360°) (0 when vertical)
  double axis_inclination_deg = 0;  ///< angle reached by the inclination axis (quantised + noise)
  double axis_toolface_deg = 0;     ///< angle reached by the toolface axis (quantised + noise)
  Eigen::Vector3d gravity_g = Eigen::Vector3d::UnitZ();  ///< true g in the tool frame, unit, g
};

/// The true attitude at a commanded (nominal) position, degrees, with a given random deviation:
/// g_tool = R_z(T_a)·W(T_a)·R_y(I_a)·u_base, with I_a, T_a the axis angles reached (quantised
/// to the encoder resolution, plus positioning errors), u_base the up direction in the tilted
/// base, W the toolface axis's wobble and play tilt (turntable_gravity(), TrigMethod::libm). With
/// every turntable term 0, g_tool equals balcal::gravity_vector_deg(I, T) (paper eq. 1).
[[nodiscard]] TrueAttitude true_attitude(const SensorModel& model, double nominal_inclination_deg,
                                         double nominal_toolface_deg,
                                         const TurntableDeviation& deviation) noexcept;

/// As above, drawing the deviation from `rng` (4 normal deviates).
[[nodiscard]] TrueAttitude true_attitude(const SensorModel& model, double nominal_inclination_deg,
                                         double nominal_toolface_deg, Rng& rng) noexcept;

/// The noise-free, unrounded sensor output, volts, for a true gravity vector in g (tool frame).
[[nodiscard]] Eigen::Vector3d sensor_output_v(const SensorModel& model,
                                              const Eigen::Vector3d& gravity_g) noexcept;

/// One raw reading, volts: sensor_output_v() plus white noise (always 3 normal deviates from
/// `rng`), rounded to model.output_decimals.
[[nodiscard]] Eigen::Vector3d simulate_reading_v(const SensorModel& model,
                                                 const Eigen::Vector3d& gravity_g,
                                                 Rng& rng) noexcept;

// --- The same, prepared for many positions (the Monte Carlo's inner loop) ----------------------

/// The model's constant terms, computed once: the accelerometer's (its normalised sensitive axes
/// among them), the turntable's (the base's up direction among them) and the rounding scale. The
/// functions that take it compute the same doubles, by the same operations in the same order, as
/// true_attitude(), sensor_output_v() and simulate_reading_v() (simulate() itself runs on them, so
/// the sample file checks it).
struct PreparedModel {
  explicit PreparedModel(const SensorModel& model, TrigMethod trig = TrigMethod::libm) noexcept;

  SensorModel model;
  TrigMethod trig = TrigMethod::libm;  ///< the geometry of true_gravity_g() (libm: as above)
  balcal::AccelerometerTerms<double> accelerometer;  ///< accelerometer_model(model).terms()
  TurntableTerms turntable;  ///< the wobble's terms and the up direction in the tilted base
  double noise_v = 0;        ///< 1e-6·noise_uv_rms, volts
  double round_scale = 1;    ///< 10^output_decimals (unused when output_decimals < 0)
};

/// true_attitude(...).gravity_g alone: the true g in the tool frame, unit, g (the attitude is
/// not solved).
[[nodiscard]] Eigen::Vector3d true_gravity_g(const PreparedModel& prepared,
                                             double nominal_inclination_deg,
                                             double nominal_toolface_deg,
                                             const TurntableDeviation& deviation) noexcept;

/// The angle an encoder axis reaches when commanded to `nominal_deg`: the nearest multiple of
/// model.encoder_resolution_deg (halves away from zero), or nominal_deg when it is 0. The same
/// for every trial, so the Monte Carlo computes it once (session_kernels.hpp).
[[nodiscard]] double encoder_angle_deg(const SensorModel& model, double nominal_deg) noexcept;

/// sensor_output_v(prepared.model, gravity_g), volts.
[[nodiscard]] Eigen::Vector3d sensor_output_v(const PreparedModel& prepared,
                                              const Eigen::Vector3d& gravity_g) noexcept;

/// simulate_reading_v() from the noise-free output sensor_output_v() already computed (it does
/// not change between the readings of one position): noise (3 normal deviates) and rounding.
[[nodiscard]] Eigen::Vector3d reading_from_output_v(const PreparedModel& prepared,
                                                    const Eigen::Vector3d& output_v,
                                                    Rng& rng) noexcept;

/// One position as simulate() records it: its turntable deviation (4 normal deviates), then
/// `readings` readings (3 each); returns their mean, (Σ readings)/readings, volts.
[[nodiscard]] Eigen::Vector3d simulate_position_mean_v(const PreparedModel& prepared,
                                                       double nominal_inclination_deg,
                                                       double nominal_toolface_deg, int readings,
                                                       Rng& rng) noexcept;

/// One simulated row: the nominal position and one reading.
struct SimulatedReading {
  NominalPosition nominal;
  Eigen::Vector3d reading_v = Eigen::Vector3d::Zero();
  /// The sensor's temperature and the recorded one (behind it by the lag), °C; NaN when the
  /// plan has no temperatures.
  double sensor_temperature_c = std::numeric_limits<double>::quiet_NaN();
  double recorded_temperature_c = std::numeric_limits<double>::quiet_NaN();
};

/// How a simulation draws its random numbers (not part of the model file: the defaults are
/// what `balcal simulate` and its files use).
struct SimulationOptions {
  /// The normal deviates: polar (the default; defines the bundled sample data) or ziggurat.
  NormalMethod normals = NormalMethod::polar;
  /// The turntable's sines and cosines: libm (the default; defines the bundled sample data) or
  /// polynomial (TrigMethod).
  TrigMethod trig = TrigMethod::libm;
};

/// Runs the plan: for each position of plan_positions() draw the turntable deviation, then
/// readings_per_position readings, all from Rng(seed, options.normals), the geometry by
/// options.trig. Throws InputError when
/// the configuration is invalid.
[[nodiscard]] std::vector<SimulatedReading> simulate(const SensorModel& model,
                                                     const SimulationPlan& plan, std::uint64_t seed,
                                                     const SimulationOptions& options = {});

/// Writes a complete turntable CSV: the comment header (what made the file, every parameter and
/// the seed, as "# key = value" lines that read_model_text() parses back; the Temperature keys
/// only when the plan has temperatures), the header row `inclination_deg,toolface_deg,ax,ay,az`
/// (`,temperature_c` with temperatures: the recorded temperature, 2 decimals), one row per
/// reading. Throws InputError (before
/// writing anything) when the configuration is invalid.
void write_simulation_csv(std::ostream& out, const SensorModel& model, const SimulationPlan& plan,
                          std::uint64_t seed);

}  // namespace balcal::app
