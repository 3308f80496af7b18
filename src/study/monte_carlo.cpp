#include "study/monte_carlo.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <map>
#include <mutex>
#include <span>
#include <thread>

#include <fmt/format.h>
#include <unistd.h>

#include "balcal/angles.hpp"
#include "balcal/attitude.hpp"
#include "balcal/batch.hpp"
#include "balcal/correction.hpp"
#include "balcal/stats.hpp"
#include "io/input_error.hpp"
#include "isa/session_dispatch.hpp"
#include "sim/model_file.hpp"

namespace balcal::app {

// --- Seeds, validation, labels -----------------------------------------------------------------

std::uint64_t trial_seed(std::uint64_t seed, std::uint64_t trial) noexcept {
  std::uint64_t z = seed + (trial + 1) * 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

namespace {

constexpr double same_inclination_deg = 1e-9;
constexpr double same_toolface_deg = 1e-6;

bool same_inclination(double a, double b) noexcept {
  return std::abs(a - b) <= same_inclination_deg;
}

std::string shortest(double v) { return fmt::format("{}", v); }

/// Both calibrations triplet designs (mean, sector or blend rule) with the same positions (bit for
/// bit), the same groups and the same session readings: they differ at most in their rule.
bool same_groups(const StudyCalibration& a, const StudyCalibration& b) noexcept {
  const auto triplet_rule = [](balcal::CombineRule r) {
    return r == balcal::CombineRule::mean || r == balcal::CombineRule::sector ||
           r == balcal::CombineRule::blend;
  };
  const balcal::Design<double>& x = a.design;
  const balcal::Design<double>& y = b.design;
  if (!triplet_rule(x.rule) || !triplet_rule(y.rule)) return false;
  if (x.position_count != y.position_count || x.group_count != y.group_count) return false;
  if (a.session_positions != b.session_positions) return false;
  for (int i = 0; i < x.position_count; ++i) {
    if (std::bit_cast<std::uint64_t>(x.positions[i].inclination_deg) !=
            std::bit_cast<std::uint64_t>(y.positions[i].inclination_deg) ||
        std::bit_cast<std::uint64_t>(x.positions[i].toolface_deg) !=
            std::bit_cast<std::uint64_t>(y.positions[i].toolface_deg)) {
      return false;
    }
  }
  for (int g = 0; g < x.group_count; ++g) {
    if (x.groups[g] != y.groups[g]) return false;
  }
  return true;
}

}  // namespace

std::string protocol_label(const std::optional<double>& calibration_inclination_deg) {
  if (!calibration_inclination_deg) return "per-set";
  return fmt::format("{:.3f}", *calibration_inclination_deg);
}

void validate_study(const StudyConfig& config) {
  if (config.methods.empty()) throw InputError("methods", 0, "", "no method given");
  if (config.calibration_inclinations_deg.empty())
    throw InputError("calibration_inclinations_deg", 0, "", "no calibration inclination given");
  const std::vector<double>& sets = config.plan.set_inclinations_deg;
  if (sets.empty()) throw InputError("set_inclinations_deg", 0, "", "no inclination given");
  for (std::size_t i = 0; i < sets.size(); ++i) {
    const double v = sets[i];
    if (!std::isfinite(v) || !(v > 0) || !(v < 180)) {
      throw InputError("set_inclinations_deg", 0, "",
                       "inclination " + shortest(v) +
                           "° is outside (0°, 180°): the toolface is undefined there");
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (same_inclination(sets[j], v))
        throw InputError("set_inclinations_deg", 0, "",
                         "inclination " + shortest(v) + "° given twice");
    }
  }
  for (std::size_t i = 0; i < config.calibration_inclinations_deg.size(); ++i) {
    const auto& ic = config.calibration_inclinations_deg[i];
    if (ic && (!std::isfinite(*ic) || !(*ic > 0) || !(*ic < 180))) {
      throw InputError("calibration_inclinations_deg", 0, "",
                       "calibration inclination " + shortest(*ic) + "° is outside (0°, 180°)");
    }
    for (std::size_t j = 0; j < i; ++j) {
      const auto& other = config.calibration_inclinations_deg[j];
      if (ic.has_value() == other.has_value() && (!ic || same_inclination(*ic, *other))) {
        throw InputError("calibration_inclinations_deg", 0, "",
                         "calibration protocol '" + protocol_label(ic) + "' given twice");
      }
    }
  }
  for (std::size_t i = 0; i < config.methods.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (config.methods[i] == config.methods[j]) {
        throw InputError("methods", 0, "",
                         "method " + std::string(method_name(config.methods[i])) + " given twice");
      }
    }
  }
  if (config.trials > max_monte_carlo_trials) {
    throw InputError(
        "trials", 0, "",
        fmt::format("{} trials is more than {}", config.trials, max_monte_carlo_trials));
  }
  SimulationPlan one_set = config.plan;
  one_set.set_inclinations_deg = {1.0};
  one_set.tc_positions = false;
  if (plan_positions(one_set).size() < 2) {
    throw InputError("toolface_step_deg", 0, "", "each sweep needs at least two toolfaces");
  }
  SimulationPlan plan = config.plan;
  plan.tc_positions = true;
  validate(SimulationConfig{config.model, plan, config.seed}, "model");
}

// --- Layout ------------------------------------------------------------------------------------

StudyLayout build_study_layout(const StudyConfig& config) {
  validate_study(config);
  StudyLayout layout;
  layout.protocol_count = config.calibration_inclinations_deg.size();
  layout.method_count = config.methods.size();
  layout.set_count = config.plan.set_inclinations_deg.size();

  {
    SimulationPlan one_set = config.plan;
    one_set.set_inclinations_deg = {1.0};
    one_set.tc_positions = false;
    for (const NominalPosition& p : plan_positions(one_set))
      layout.toolfaces_deg.push_back(p.toolface_deg);
  }
  const int sweep_size = static_cast<int>(layout.toolfaces_deg.size());

  // TC's positions, as balcal simulate records them.
  layout.positions = {{90, 0}, {90, 90}, {0, 0}};

  // Sweeps: fixed Ic not evaluated, then the evaluated sets.
  struct Sweep {
    double inclination_deg;
    int begin;
  };
  std::vector<Sweep> sweeps;
  const auto add_sweep = [&](double inclination) {
    sweeps.push_back({inclination, static_cast<int>(layout.positions.size())});
    for (const double t : layout.toolfaces_deg) layout.positions.push_back({inclination, t});
  };
  const std::vector<double>& sets = config.plan.set_inclinations_deg;
  for (const auto& ic : config.calibration_inclinations_deg) {
    if (!ic) continue;
    const bool evaluated =
        std::any_of(sets.begin(), sets.end(), [&](double s) { return same_inclination(s, *ic); });
    const bool swept = std::any_of(sweeps.begin(), sweeps.end(), [&](const Sweep& s) {
      return same_inclination(s.inclination_deg, *ic);
    });
    if (!evaluated && !swept) add_sweep(*ic);
  }
  std::vector<int> set_begin;
  for (const double s : sets) {
    set_begin.push_back(static_cast<int>(layout.positions.size()));
    add_sweep(s);
  }

  // Calibrations, with their positions found in the session (extras appended after the sweeps).
  std::vector<NominalPosition> extras;
  const int extras_base = static_cast<int>(layout.positions.size());
  const auto session_index = [&](const balcal::Position<double>& p) -> int {
    for (const Sweep& s : sweeps) {
      if (!same_inclination(s.inclination_deg, p.inclination_deg)) continue;
      for (int k = 0; k < sweep_size; ++k) {
        if (std::abs(balcal::wrap_deg_180(layout.toolfaces_deg[static_cast<std::size_t>(k)] -
                                          p.toolface_deg)) <= same_toolface_deg) {
          return s.begin + k;
        }
      }
    }
    for (std::size_t e = 0; e < extras.size(); ++e) {
      if (same_inclination(extras[e].inclination_deg, p.inclination_deg) &&
          std::abs(balcal::wrap_deg_180(extras[e].toolface_deg - p.toolface_deg)) <=
              same_toolface_deg) {
        return extras_base + static_cast<int>(e);
      }
    }
    extras.push_back({p.inclination_deg, p.toolface_deg});
    return extras_base + static_cast<int>(extras.size()) - 1;
  };
  const auto calibration_index = [&](Method method, double ic) -> std::size_t {
    if (method == Method::TC) ic = 0;
    for (std::size_t c = 0; c < layout.calibrations.size(); ++c) {
      const StudyCalibration& k = layout.calibrations[c];
      if (k.method == method && same_inclination(k.calibration_inclination_deg, ic)) return c;
    }
    StudyCalibration k;
    k.method = method;
    k.calibration_inclination_deg = ic;
    k.design = method_design(method, ic);
    if (method == Method::TC) {
      k.session_positions = {0, 1, 2};
    } else {
      for (const auto& p : k.design.position_span())
        k.session_positions.push_back(session_index(p));
    }
    k.prepared = balcal::PreparedDesign<double>(k.design);
    for (std::size_t c = 0; c < layout.calibrations.size(); ++c) {
      const StudyCalibration& o = layout.calibrations[c];
      if (same_groups(o, k)) {
        k.twin = static_cast<int>(c);
        break;
      }
    }
    layout.calibrations.push_back(std::move(k));
    return layout.calibrations.size() - 1;
  };

  for (std::size_t p = 0; p < layout.protocol_count; ++p) {
    for (std::size_t m = 0; m < layout.method_count; ++m) {
      for (std::size_t s = 0; s < layout.set_count; ++s) {
        const auto& ic = config.calibration_inclinations_deg[p];
        StudyCell cell;
        cell.protocol = p;
        cell.method = m;
        cell.set = s;
        cell.calibration = calibration_index(config.methods[m], ic ? *ic : sets[s]);
        cell.sweep_begin = set_begin[s];
        layout.cells.push_back(cell);
      }
    }
  }
  for (const NominalPosition& e : extras) layout.positions.push_back(e);
  layout.readings_per_position = config.plan.readings_per_position;
  return layout;
}

// --- Accumulators ------------------------------------------------------------------------------

namespace {

/// Count, mean and sum of squared deviations (Welford), mergeable (Chan et al.).
struct Moments {
  double n = 0;
  double mean = 0;
  double m2 = 0;

  void add(double x) noexcept {
    n += 1;
    const double d = x - mean;
    mean += d / n;
    m2 += d * (x - mean);
  }
  void merge(const Moments& o) noexcept {
    if (o.n == 0) return;
    if (n == 0) {
      *this = o;
      return;
    }
    const double total = n + o.n;
    const double d = o.mean - mean;
    mean += d * (o.n / total);
    m2 += o.m2 + d * d * (n * o.n / total);
    n = total;
  }
  [[nodiscard]] double variance() const noexcept {
    return n > 1 ? std::max(m2, 0.0) / (n - 1) : 0.0;
  }
};

/// One per-run figure over the trials: moments of x and of x².
struct FigureAccumulator {
  Moments x;
  Moments x2;
  double min = std::numeric_limits<double>::infinity();
  double max = -std::numeric_limits<double>::infinity();

  void add(double v) noexcept {
    if (!std::isfinite(v)) return;
    x.add(v);
    x2.add(v * v);
    min = std::min(min, v);
    max = std::max(max, v);
  }
  void merge(const FigureAccumulator& o) noexcept {
    x.merge(o.x);
    x2.merge(o.x2);
    min = std::min(min, o.min);
    max = std::max(max, o.max);
  }
  [[nodiscard]] TrialStatistic result() const noexcept {
    TrialStatistic t;
    t.count = static_cast<std::uint64_t>(x.n);
    if (t.count == 0) {
      t.mean = t.mean_se = t.std_dev = t.rms = t.rms_se = t.min = t.max =
          std::numeric_limits<double>::quiet_NaN();
      return t;
    }
    t.mean = x.mean;
    t.std_dev = std::sqrt(x.variance());
    t.mean_se = t.std_dev / std::sqrt(x.n);
    t.rms = std::sqrt(std::max(x2.mean, 0.0));
    t.rms_se = t.rms > 0 ? std::sqrt(x2.variance() / x2.n) / (2 * t.rms) : 0.0;
    t.min = min;
    t.max = max;
    return t;
  }
};

enum FigureSlot {
  f_dI_aver,
  f_dI_pp,
  f_sigma_I,
  f_dT_aver,
  f_dT_pp,
  f_sigma_T,
  f_dT_max_abs,
  figure_slots
};

struct CellAccumulator {
  std::uint64_t trials = 0;
  std::uint64_t failed = 0;
  std::array<FigureAccumulator, figure_slots> figures{};

  void add(const balcal::ErrorStats<double>& s) noexcept {
    ++trials;
    figures[f_dI_aver].add(s.inclination_error_deg.mean);
    figures[f_dI_pp].add(s.inclination_error_deg.peak_to_peak);
    figures[f_sigma_I].add(s.inclination_error_deg.std_dev);
    figures[f_dT_aver].add(s.toolface_error_deg.mean);
    figures[f_dT_pp].add(s.toolface_error_deg.peak_to_peak);
    figures[f_sigma_T].add(s.toolface_error_deg.std_dev);
    figures[f_dT_max_abs].add(s.toolface_error_deg.max_abs);
  }
  void merge(const CellAccumulator& o) noexcept {
    trials += o.trials;
    failed += o.failed;
    for (int f = 0; f < figure_slots; ++f) figures[f].merge(o.figures[f]);
  }
  [[nodiscard]] MonteCarloCell result() const noexcept {
    MonteCarloCell c;
    c.trials = trials;
    c.failed_calibrations = failed;
    c.dI_aver = figures[f_dI_aver].result();
    c.dI_pp = figures[f_dI_pp].result();
    c.sigma_I = figures[f_sigma_I].result();
    c.dT_aver = figures[f_dT_aver].result();
    c.dT_pp = figures[f_dT_pp].result();
    c.sigma_T = figures[f_sigma_T].result();
    c.dT_max_abs = figures[f_dT_max_abs].result();
    return c;
  }
};

// --- One trial ---------------------------------------------------------------------------------

/// Positions per block of the session kernel, and the most deviates a block holds: 64 positions
/// up to 64 readings per position (98 KiB of deviates), fewer beyond, at least one.
constexpr std::size_t session_block_positions = 64;
constexpr std::size_t session_block_normals = session_block_positions * normals_per_position(64);

constexpr std::size_t session_block_size(int readings) noexcept {
  return std::clamp<std::size_t>(session_block_normals / normals_per_position(readings), 1,
                                 session_block_positions);
}

}  // namespace

TrialWorkspace::TrialWorkspace(const StudyLayout& layout)
    : readings_x(layout.positions.size()),
      readings_y(layout.positions.size()),
      readings_z(layout.positions.size()),
      corrections(layout.calibrations.size()),
      solved_inclination_deg(layout.cells.size() * layout.toolfaces_deg.size()),
      solved_toolface_deg(layout.cells.size() * layout.toolfaces_deg.size()),
      solved_status(layout.cells.size() * layout.toolfaces_deg.size()),
      cell_first(layout.cells.size()),
      cell_inclination_ref_deg(layout.cells.size()),
      stats(layout.cells.size()),
      encoder_inclination_deg(layout.positions.size()),
      encoder_toolface_deg(layout.positions.size()),
      block_normals(normals_per_position(layout.readings_per_position) *
                    session_block_size(layout.readings_per_position)) {
  for (std::size_t i = 0; i < cell_first.size(); ++i)
    cell_first[i] = i * layout.toolfaces_deg.size();
}

std::vector<Eigen::Vector3d> TrialWorkspace::session() const {
  std::vector<Eigen::Vector3d> out(readings_x.size());
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = reading(i);
  return out;
}

void simulate_trial(const StudyConfig& config, const StudyLayout& layout, std::uint64_t trial,
                    TrialWorkspace& w) noexcept {
  Rng rng(trial_seed(config.seed, trial), config.normals);
  const PreparedModel prepared(config.model, config.trig);
  const int readings = layout.readings_per_position;
  // The vector kernels compute the polynomial geometry; libm's is the scalar simulator's.
  const SimulateMeansFn simulate_means = config.trig == TrigMethod::polynomial
                                             ? session_kernels_of(config.solver).simulate_means
                                             : &detail::simulate_means_scalar_set;
  const auto resolution_bits = std::bit_cast<std::uint64_t>(config.model.encoder_resolution_deg);
  if (w.encoder_resolution_bits != resolution_bits || w.encoder_layout != &layout) {
    for (std::size_t i = 0; i < layout.positions.size(); ++i) {
      const NominalPosition& p = layout.positions[i];
      w.encoder_inclination_deg[i] = encoder_angle_deg(config.model, p.inclination_deg);
      w.encoder_toolface_deg[i] = encoder_angle_deg(config.model, p.toolface_deg);
    }
    w.encoder_resolution_bits = resolution_bits;
    w.encoder_layout = &layout;
  }
  const SessionModel model = session_model(prepared);
  const std::size_t n = layout.positions.size();
  const std::size_t block = session_block_size(readings);
  for (std::size_t first = 0; first < n; first += block) {
    const std::size_t count = std::min(block, n - first);
    draw_position_normals(rng, readings, count, w.block_normals.data());
    simulate_means(model, {.count = count,
                           .encoder_inclination_deg = w.encoder_inclination_deg.data() + first,
                           .encoder_toolface_deg = w.encoder_toolface_deg.data() + first,
                           .readings = readings,
                           .normals = w.block_normals.data(),
                           .mean_x = w.readings_x.data() + first,
                           .mean_y = w.readings_y.data() + first,
                           .mean_z = w.readings_z.data() + first});
  }
}

std::size_t calibrate_trial(const StudyLayout& layout, TrialWorkspace& w) noexcept {
  std::size_t ok = 0;
  std::array<Eigen::Vector3d, balcal::max_design_positions> gathered;
  for (std::size_t c = 0; c < layout.calibrations.size(); ++c) {
    const StudyCalibration& k = layout.calibrations[c];
    std::optional<balcal::Correction<double>>& out = w.corrections[c];
    if (k.twin >= 0) {
      // Same triplets, same readings: every check and solve gives what it gave the twin.
      const auto& twin = w.corrections[static_cast<std::size_t>(k.twin)];
      out = twin ? twin->with_rule_of(k.design) : std::nullopt;
    } else {
      const std::size_t n = k.session_positions.size();
      for (std::size_t j = 0; j < n; ++j)
        gathered[j] = w.reading(static_cast<std::size_t>(k.session_positions[j]));
      out = balcal::calibrate<double>(k.prepared,
                                      std::span<const Eigen::Vector3d>(gathered.data(), n))
                .correction;
    }
    if (out) ++ok;
  }
  return ok;
}

void evaluate_trial(const StudyConfig& config, const StudyLayout& layout,
                    TrialWorkspace& w) noexcept {
  const std::size_t sweep = layout.toolfaces_deg.size();
  const BatchSolver& solver = config.solver != nullptr ? *config.solver : widest_batch_solver();
  bool failed = false;
  for (std::size_t i = 0; i < layout.cells.size(); ++i) {
    const StudyCell& cell = layout.cells[i];
    w.cell_inclination_ref_deg[i] = config.plan.set_inclinations_deg[cell.set];
    const std::optional<balcal::Correction<double>>& correction = w.corrections[cell.calibration];
    if (!correction) {
      failed = true;
      continue;
    }
    // The batch solver: the scalar path's statuses, angles within 1e-12°
    // (include/balcal/batch.hpp), of the instruction set chosen for the run.
    const auto out = [&](auto& v) { return std::span(v).subspan(i * sweep, sweep); };
    const auto in = [&](const std::vector<double>& v) {
      return std::span<const double>(v).subspan(static_cast<std::size_t>(cell.sweep_begin), sweep);
    };
    solver.solve(
        *correction,
        balcal::VectorColumns<double>{in(w.readings_x), in(w.readings_y), in(w.readings_z)},
        {out(w.solved_inclination_deg), out(w.solved_toolface_deg), out(w.solved_status)});
  }
  // The sweeps' statistics, several cells at a time in the lanes of the same instruction set:
  // ErrorAccumulator's, bit for bit (a failed cell's from its stale columns, then cleared).
  session_kernels_of(config.solver)
      .accumulate_sweeps({.cells = layout.cells.size(),
                          .sweep = sweep,
                          .first = w.cell_first.data(),
                          .inclination_ref_deg = w.cell_inclination_ref_deg.data(),
                          .toolface_ref_deg = layout.toolfaces_deg.data(),
                          .solved_inclination_deg = w.solved_inclination_deg.data(),
                          .solved_toolface_deg = w.solved_toolface_deg.data(),
                          .solved_status = w.solved_status.data(),
                          .out = w.stats.data()});
  if (failed) {
    for (std::size_t i = 0; i < layout.cells.size(); ++i) {
      if (!w.corrections[layout.cells[i].calibration]) w.stats[i] = {};
    }
  }
}

namespace {

void run_trial(const StudyConfig& config, const StudyLayout& layout, std::uint64_t trial,
               TrialWorkspace& w, std::vector<CellAccumulator>& acc) noexcept {
  simulate_trial(config, layout, trial, w);
  calibrate_trial(layout, w);
  evaluate_trial(config, layout, w);
  for (std::size_t i = 0; i < layout.cells.size(); ++i) {
    if (!w.corrections[layout.cells[i].calibration]) {
      ++acc[i].failed;
    } else {
      acc[i].add(w.stats[i]);
    }
  }
}

// --- Progress bar ------------------------------------------------------------------------------

class ProgressBar {
 public:
  using Clock = std::chrono::steady_clock;

  ProgressBar(bool wanted, std::uint64_t total)
      : enabled_(wanted && total > 0 && ::isatty(STDERR_FILENO) == 1),
        total_(total),
        start_(Clock::now()) {}

  /// Called with the trials done so far (under the caller's lock).
  void update(std::uint64_t done) {
    if (!enabled_) return;
    const auto now = Clock::now();
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    if (elapsed < 1.0) return;
    if (drawn_ && std::chrono::duration<double>(now - last_).count() < 0.1 && done < total_) return;
    last_ = now;
    drawn_ = true;
    constexpr int width = 30;
    const double fraction = static_cast<double>(done) / static_cast<double>(total_);
    const int filled = static_cast<int>(fraction * width);
    const double left = fraction > 0 ? elapsed * (1 - fraction) / fraction : 0;
    std::string bar(static_cast<std::size_t>(filled), '#');
    bar.append(static_cast<std::size_t>(width - filled), '.');
    const std::string line =
        fmt::format("\rbalcal design: [{}] {:3.0f}% {}/{} trials, {:.1f} s, ~{:.0f} s left ", bar,
                    100 * fraction, done, total_, elapsed, left);
    std::fputs(line.c_str(), stderr);
    std::fflush(stderr);
    width_ = std::max(width_, line.size());
  }

  /// Clears the bar (if it was drawn).
  void finish() {
    if (!drawn_) return;
    std::string blank(1, '\r');  // appends only: GCC 12's -Wrestrict misfires on "x" + std::string
    blank.append(width_, ' ').append(1, '\r');
    std::fputs(blank.c_str(), stderr);
    std::fflush(stderr);
  }

 private:
  bool enabled_;
  std::uint64_t total_;
  Clock::time_point start_;
  Clock::time_point last_{};
  bool drawn_ = false;
  std::size_t width_ = 0;
};

}  // namespace

// --- The run -----------------------------------------------------------------------------------

std::vector<Eigen::Vector3d> simulate_session(const StudyConfig& config, const StudyLayout& layout,
                                              std::uint64_t trial) {
  TrialWorkspace w(layout);
  simulate_trial(config, layout, trial, w);
  return w.session();
}

MonteCarloResult run_monte_carlo(const StudyConfig& config) {
  const StudyLayout layout = build_study_layout(config);
  return run_monte_carlo(config, layout);
}

MonteCarloResult run_monte_carlo(const StudyConfig& config, const StudyLayout& layout) {
  validate_study(config);
  MonteCarloResult result;
  result.trials = config.trials;
  result.isa = (config.solver != nullptr ? *config.solver : widest_batch_solver()).name;
  const std::size_t cells = layout.cells.size();
  const std::uint64_t chunks =
      (config.trials + monte_carlo_chunk_trials - 1) / monte_carlo_chunk_trials;
  unsigned threads =
      config.threads != 0 ? config.threads : std::max(1u, std::thread::hardware_concurrency());
  threads =
      static_cast<unsigned>(std::min<std::uint64_t>(threads, std::max<std::uint64_t>(chunks, 1)));
  result.threads = threads;

  std::vector<CellAccumulator> total(cells);
  std::atomic<std::uint64_t> next_chunk{0};
  std::atomic<bool> stop{false};
  std::mutex mutex;                                               // guards everything below
  std::map<std::uint64_t, std::vector<CellAccumulator>> pending;  // finished chunks not yet merged
  std::vector<std::vector<CellAccumulator>> spare;                // reusable chunk buffers
  std::uint64_t next_merge = 0;
  std::uint64_t trials_done = 0;
  std::exception_ptr failure;
  ProgressBar progress(config.progress, config.trials);

  const auto start = std::chrono::steady_clock::now();
  const auto worker = [&]() {
    try {
      TrialWorkspace scratch(layout);
      std::vector<CellAccumulator> acc;
      while (!stop.load(std::memory_order_relaxed)) {
        const std::uint64_t chunk = next_chunk.fetch_add(1);
        if (chunk >= chunks) break;
        if (acc.empty()) {
          std::lock_guard lock(mutex);
          if (!spare.empty()) {
            acc = std::move(spare.back());
            spare.pop_back();
          }
        }
        acc.assign(cells, CellAccumulator{});
        const std::uint64_t first = chunk * monte_carlo_chunk_trials;
        const std::uint64_t last = std::min(config.trials, first + monte_carlo_chunk_trials);
        for (std::uint64_t k = first; k < last; ++k) run_trial(config, layout, k, scratch, acc);

        std::lock_guard lock(mutex);
        pending.emplace(chunk, std::move(acc));
        acc = {};
        trials_done += last - first;
        while (!pending.empty() && pending.begin()->first == next_merge) {
          std::vector<CellAccumulator>& done = pending.begin()->second;
          for (std::size_t i = 0; i < cells; ++i) total[i].merge(done[i]);
          spare.push_back(std::move(done));
          pending.erase(pending.begin());
          ++next_merge;
        }
        progress.update(trials_done);
      }
    } catch (...) {
      std::lock_guard lock(mutex);
      if (!failure) failure = std::current_exception();
      stop = true;
    }
  };

  std::vector<std::thread> pool;
  for (unsigned t = 1; t < threads; ++t) {
    try {
      pool.emplace_back(worker);
    } catch (const std::system_error&) {
      break;  // fewer threads: the same result, later
    }
  }
  result.threads = static_cast<unsigned>(pool.size()) + 1;
  worker();
  for (std::thread& t : pool) t.join();
  progress.finish();
  if (failure) std::rethrow_exception(failure);

  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.cells.reserve(cells);
  for (const CellAccumulator& a : total) result.cells.push_back(a.result());
  return result;
}

}  // namespace balcal::app
