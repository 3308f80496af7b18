#pragma once
/// \file monte_carlo.hpp
/// Monte Carlo engine of `balcal design` (docs/design.md): N trials of
/// simulate → calibrate → evaluate on the simulator's error model (simulate.hpp), seeded,
/// reproducible and parallel — the results are bit-identical for any thread count.
///
/// One trial is one turntable session, recorded as `balcal simulate` records it: TC's three
/// positions (x-up, y-up, z-up), a full sweep at every fixed calibration inclination that is not
/// also evaluated, the sweep of every evaluated inclination, then any design position that lies
/// on none of those sweeps. Every position draws its turntable deviation and then
/// readings_per_position readings, which are averaged. Every method and calibration protocol is
/// then calibrated from the same session (paired comparisons): per set (Ic = the evaluated
/// inclination, the calibration positions taken from that sweep — the paper's protocol) or at a
/// fixed Ic (from the sweep at Ic). Each (protocol, method, inclination) gives one sweep's
/// statistics per trial — the paper's dI/dT aver, p-p and σ — whose distribution over the
/// trials is summarised by a TrialStatistic.
///
/// With the per-set protocol and no extra positions, trial k's session is exactly
/// simulate(model, plan, trial_seed(seed, k), {normals, trig}); with normals = polar and
/// trig = libm (not the defaults) the trial is `balcal simulate --seed <trial_seed> --sets-deg
/// <inclinations>` followed by `balcal stats`.
///
/// Reproducibility: trial k uses its own generator Rng(trial_seed(seed, k)); trials are grouped
/// into fixed chunks of monte_carlo_chunk_trials whatever the thread count; each chunk
/// accumulates its own statistics and the chunks are merged in chunk order.
/// Cost: no heap allocation per trial (per worker thread and per chunk only).

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "balcal/correction.hpp"
#include "balcal/design.hpp"
#include "balcal/stats.hpp"
#include "isa/batch_solver.hpp"
#include "sim/simulate.hpp"
#include "study/evaluate.hpp"

namespace balcal::app {

/// Trials per chunk: the unit of work and of the ordered reduction. Fixed, so that the
/// floating-point result does not depend on the number of threads.
inline constexpr std::uint64_t monte_carlo_chunk_trials = 64;

/// Most trials of one run.
inline constexpr std::uint64_t max_monte_carlo_trials = 1'000'000'000;

/// The seed of trial k: the (k+1)-th output of a splitmix64 generator started at `seed`
/// (mix64(seed + (k + 1)·0x9e3779b97f4a7c15)). Trial k's Rng is Rng(trial_seed(seed, k)).
[[nodiscard]] std::uint64_t trial_seed(std::uint64_t seed, std::uint64_t trial) noexcept;

/// What a design study evaluates: shared by the Monte Carlo engine and the analytic prediction
/// (design_prediction.hpp).
struct StudyConfig {
  /// The simulator's error model (sensor and turntable).
  SensorModel model = default_sensor_model();
  /// The evaluated inclinations (set_inclinations_deg, each in (0°, 180°)), the toolface sweep
  /// of every set (start, stop, step) and readings_per_position. tc_positions is ignored: TC's
  /// positions are always recorded.
  SimulationPlan plan = default_simulation_plan();
  /// The methods, in report order.
  std::vector<Method> methods{Method::TC,         Method::BC,        Method::ABC, Method::EABC,
                              Method::EABC_blend, Method::EABC_mean, Method::LS};
  /// Calibration protocols, in report order: nullopt = per set (Ic = each evaluated inclination,
  /// the paper's protocol); a value = that Ic for every set, degrees in (0°, 180°).
  std::vector<std::optional<double>> calibration_inclinations_deg{std::nullopt};
  /// Monte Carlo trials (0: the analytic prediction only).
  std::uint64_t trials = 1000;
  /// Seed of the run (trial_seed() derives each trial's).
  std::uint64_t seed = sample_seed;
  /// The simulator's normal deviates (SimulationOptions::normals). The ziggurat by default:
  /// the same normal distribution as `balcal simulate`'s polar method, other numbers, a third
  /// of the cost of a trial's simulation less. polar reproduces `balcal simulate` trial by trial.
  NormalMethod normals = NormalMethod::ziggurat;
  /// The simulator's turntable geometry (SimulationOptions::trig). The polynomials by default:
  /// g within a few 1e-16 of libm's, a rounded reading different about once in 10⁹, the
  /// geometry 2× faster. libm (with normals = polar) reproduces `balcal simulate`.
  TrigMethod trig = TrigMethod::polynomial;
  /// Worker threads; 0 = std::thread::hardware_concurrency().
  unsigned threads = 0;
  /// The evaluation's batch solver (src/isa/batch_solver.hpp); nullptr: the widest instruction set
  /// this CPU runs. The statistics' last bits depend on it (never on `threads`); "sse2" has no
  /// FMA and gives the same bits on every x86-64 CPU tested (docs/batch.md).
  const BatchSolver* solver = nullptr;
  /// Draw a progress bar on stderr when the run has taken more than a second and stderr is a
  /// terminal (isatty). Never on stdout; never changes the result.
  bool progress = false;
};

/// Throws InputError (naming the option or model key) when `config` cannot run: no method,
/// protocol or inclination; an inclination or Ic outside (0°, 180°); fewer than two toolfaces
/// per sweep; a model value out of range (validate()); trials above max_monte_carlo_trials.
void validate_study(const StudyConfig& config);

/// "per-set" or the fixed Ic with three decimals and "°" dropped (e.g. "1.206").
[[nodiscard]] std::string protocol_label(const std::optional<double>& calibration_inclination_deg);

// --- The session layout (shared with the analytic prediction) --------------------------------

/// One calibration: a method's design at one Ic, and where its positions are in the session.
struct StudyCalibration {
  Method method = Method::TC;
  double calibration_inclination_deg = 0;   ///< Ic (0 for TC, which ignores it)
  balcal::Design<double> design{};          ///< method_design(method, Ic): nominal positions = W
  balcal::PreparedDesign<double> prepared;  ///< design with its gravity vectors, computed once
  std::vector<int> session_positions;       ///< session index of each design position
  /// An earlier calibration with the same positions, groups and readings that differs only in
  /// its rule, mean, sector or blend (EABC, EABC-blend, EABC-mean at one Ic): this one's correction
  /// is that one's with_rule_of(design), bit for bit, instead of solving the triplets again. −1:
  /// none.
  int twin = -1;
};

/// One evaluated (protocol, method, inclination).
struct StudyCell {
  std::size_t protocol = 0;     ///< into StudyConfig::calibration_inclinations_deg
  std::size_t method = 0;       ///< into StudyConfig::methods
  std::size_t set = 0;          ///< into plan.set_inclinations_deg
  std::size_t calibration = 0;  ///< into StudyLayout::calibrations
  int sweep_begin = 0;          ///< session index of the set's first toolface
};

/// The positions of one trial's session and who uses them.
struct StudyLayout {
  std::vector<NominalPosition> positions;      ///< the session, in recording order
  std::vector<double> toolfaces_deg;           ///< the sweep of every set
  std::vector<StudyCalibration> calibrations;  ///< distinct (method, Ic), TC once
  std::vector<StudyCell> cells;                ///< protocol-major, then method, then set
  int readings_per_position = 4;               ///< the plan's, averaged at every position
  std::size_t protocol_count = 0;
  std::size_t method_count = 0;
  std::size_t set_count = 0;

  [[nodiscard]] std::size_t cell_index(std::size_t protocol, std::size_t method,
                                       std::size_t set) const noexcept {
    return (protocol * method_count + method) * set_count + set;
  }
};

/// Builds the layout of `config` (validate_study() first).
[[nodiscard]] StudyLayout build_study_layout(const StudyConfig& config);

// --- Results ---------------------------------------------------------------------------------

/// The distribution over the trials of one per-run figure x (e.g. σ_T of one sweep), degrees.
/// Standard errors are those of the Monte Carlo estimate (σ/√n).
struct TrialStatistic {
  std::uint64_t count = 0;  ///< trials with a finite x
  double mean = 0;          ///< E[x]
  double mean_se = 0;       ///< its standard error, std_dev/√count
  double std_dev = 0;       ///< σ of x from run to run (N − 1)
  double rms = 0;           ///< sqrt(E[x²]) (for σ: the RMS σ, compared with the prediction)
  double rms_se = 0;        ///< its standard error, σ(x²)/(2·rms·√count)
  double min = 0;
  double max = 0;
};

/// One (protocol, method, inclination) over all trials.
struct MonteCarloCell {
  std::uint64_t trials = 0;                ///< trials that calibrated
  std::uint64_t failed_calibrations = 0;   ///< trials whose calibrate() failed (left out)
  TrialStatistic dI_aver, dI_pp, sigma_I;  ///< the paper's inclination figures of a run
  TrialStatistic dT_aver, dT_pp, sigma_T;  ///< the paper's toolface figures of a run
  TrialStatistic dT_max_abs;               ///< max |dT| of a run
};

/// The cells in StudyLayout order, and how the run went (the timing varies from run to run;
/// the cells do not).
struct MonteCarloResult {
  std::vector<MonteCarloCell> cells;
  std::uint64_t trials = 0;
  unsigned threads = 0;  ///< threads used
  double seconds = 0;    ///< wall time of the trials
  std::string_view isa;  ///< the evaluation's instruction set (BatchSolver::name)

  [[nodiscard]] double trials_per_second() const noexcept {
    return seconds > 0 ? double(trials) / seconds : 0;
  }
};

/// Runs config.trials trials on config.threads threads (see the file comment). Throws
/// InputError as validate_study(); nothing else in the trial loop throws.
[[nodiscard]] MonteCarloResult run_monte_carlo(const StudyConfig& config);

/// As above with a layout already built from `config`.
[[nodiscard]] MonteCarloResult run_monte_carlo(const StudyConfig& config,
                                               const StudyLayout& layout);

// --- The stages of one trial (what run_monte_carlo() does per trial; for bench_montecarlo) ----

/// One worker's working storage: allocated once by the constructor, reused by every trial of
/// its layout.
struct TrialWorkspace {
  /// The session, averaged, volts, as columns (layout.positions order): what the session
  /// kernel writes and the batch solver's structure-of-arrays input reads.
  std::vector<double> readings_x;
  std::vector<double> readings_y;
  std::vector<double> readings_z;
  /// Per layout calibration: its correction, or nullopt when calibrate() failed.
  std::vector<std::optional<balcal::Correction<double>>> corrections;
  /// Every cell's solved sweep, cell i at [i·sweep, (i + 1)·sweep): degrees and statuses.
  std::vector<double> solved_inclination_deg;
  std::vector<double> solved_toolface_deg;
  std::vector<balcal::AttitudeStatus> solved_status;
  /// The cells as one SweepBlock (session_kernels.hpp): cell i's first solved point (i·sweep),
  /// its reference inclination, and its statistics (ErrorStats{} when its calibration failed).
  std::vector<std::size_t> cell_first;
  std::vector<double> cell_inclination_ref_deg;
  std::vector<balcal::ErrorStats<double>> stats;
  /// The positions the encoders reach (encoder_angle_deg() of the nominal ones), as columns for
  /// the session kernel; computed by the first trial and again for another resolution or layout.
  std::vector<double> encoder_inclination_deg;
  std::vector<double> encoder_toolface_deg;
  std::uint64_t encoder_resolution_bits = ~0ull;  ///< the resolution they were computed for
  const StudyLayout* encoder_layout = nullptr;    ///< the layout they were computed for
  /// One block's normal deviates (session_kernels.hpp).
  std::vector<double> block_normals;

  explicit TrialWorkspace(const StudyLayout& layout);

  /// Reading i of the session, volts.
  [[nodiscard]] Eigen::Vector3d reading(std::size_t i) const noexcept {
    return {readings_x[i], readings_y[i], readings_z[i]};
  }
  /// The whole session as vectors (layout.positions order).
  [[nodiscard]] std::vector<Eigen::Vector3d> session() const;
};

/// Stage 1: trial `trial`'s session into w.readings_x/y/z (as simulate_session()), in blocks of
/// positions: their deviates drawn in the scalar simulator's order, then the means by
/// config.solver's session kernel (TrigMethod::polynomial; the scalar simulator's means, bit for
/// bit) or by the scalar simulator (TrigMethod::libm). Precondition: w was made for `layout`
/// (built by build_study_layout() from a configuration with config's plan: its
/// readings_per_position is the one used).
void simulate_trial(const StudyConfig& config, const StudyLayout& layout, std::uint64_t trial,
                    TrialWorkspace& w) noexcept;

/// Stage 2: every calibration of the layout from the session in w; returns how many succeeded.
std::size_t calibrate_trial(const StudyLayout& layout, TrialWorkspace& w) noexcept;

/// Stage 3: the error statistics of every cell into w.stats (ErrorStats{} for a cell whose
/// calibration failed).
void evaluate_trial(const StudyConfig& config, const StudyLayout& layout,
                    TrialWorkspace& w) noexcept;

/// The averaged readings of trial `trial`'s session (layout.positions order), volts: what the
/// engine calibrates and evaluates. For tests and for reproducing one trial.
[[nodiscard]] std::vector<Eigen::Vector3d> simulate_session(const StudyConfig& config,
                                                            const StudyLayout& layout,
                                                            std::uint64_t trial);

}  // namespace balcal::app
