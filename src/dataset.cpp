/// \file dataset.cpp
/// Inclination sets and TC's calibration positions (docs/csv.md, "Sets and TC positions").

#include "dataset.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <tuple>

#include <fmt/format.h>

#include "balcal/angles.hpp"
#include "input_error.hpp"

namespace balcal::app {
namespace {

/// |T − T0| compared across 0°/360°, in [0°, 180°]. Both are wrapped first, so toolfaces equal
/// modulo 360° (0°, 360°, 720°) are at exactly the same distance from any T0.
[[nodiscard]] double toolface_distance_deg(double t, double t0) noexcept {
  return std::abs(balcal::wrap_deg_180(balcal::wrap_deg_360(t) - balcal::wrap_deg_360(t0)));
}

void check_tolerance(double value, const char* option) {
  if (!std::isfinite(value) || value < 0)
    throw InputError(option, 0, "", fmt::format("must be a finite number >= 0, got {}", value));
}

/// Warnings for positions whose rows disagree: in some axis max − min > fraction·|mean reading|
/// (docs/csv.md, "Conflicting readings"). One per position, naming its worst axis.
std::vector<std::string> conflicting_readings(const TurntableData& data, double fraction) {
  static constexpr const char* kAxis[] = {"ax", "ay", "az"};
  std::vector<std::string> warnings;
  for (const TurntablePosition& p : data.positions) {
    if (p.reading_count < 2) continue;
    const double magnitude = p.mean_reading.norm();
    const double limit = fraction * magnitude;
    int worst = -1;
    double worst_spread = 0;
    for (int k = 0; k < 3; ++k) {
      const double spread = p.max_reading[k] - p.min_reading[k];
      if (spread > limit && spread > worst_spread) {
        worst = k;
        worst_spread = spread;
      }
    }
    if (worst < 0) continue;
    // The line reported is that of the extreme farther from the mean: the likely odd row out.
    const auto k = static_cast<std::size_t>(worst);
    const double mean = p.mean_reading[worst];
    const long odd_line =
        p.max_reading[worst] - mean >= mean - p.min_reading[worst] ? p.max_line[k] : p.min_line[k];
    warnings.push_back(fmt::format(
        "{}:{}: column '{}': {}", data.source, odd_line, kAxis[k],  // as InputError's what()
        fmt::format("the {} rows at I = {}°, T = {}° disagree: {} ranges from {} (line {}) to {} "
                    "(line {}), a spread of {:.6g}, more than {}% of their mean |reading| {:.6g}; "
                    "their mean is used, but rows this far apart usually mean a mislabelled "
                    "position: check inclination_deg and toolface_deg on line {}",
                    p.reading_count, p.inclination_deg, p.toolface_deg, kAxis[k],
                    p.min_reading[worst], p.min_line[k], p.max_reading[worst], p.max_line[k],
                    worst_spread, fraction * 100, magnitude, odd_line)));
  }
  return warnings;
}

}  // namespace

Dataset build_dataset(TurntableData data, const DatasetOptions& options) {
  check_tolerance(options.set_tolerance_deg, "--set-tolerance");
  check_tolerance(options.position_tolerance_deg, "--position-tolerance");
  check_tolerance(options.max_reading_spread, "max_reading_spread");
  const double set_tol = options.set_tolerance_deg;

  Dataset ds;
  ds.data = std::move(data);
  ds.warnings = conflicting_readings(ds.data, options.max_reading_spread);
  if (options.print_warnings && !ds.warnings.empty()) {
    constexpr std::size_t kShown = 10;
    for (std::size_t i = 0; i < ds.warnings.size() && i < kShown; ++i)
      fmt::print(stderr, "balcal: warning: {}\n", ds.warnings[i]);
    if (ds.warnings.size() > kShown)
      fmt::print(stderr, "balcal: warning: {} more positions with conflicting readings\n",
                 ds.warnings.size() - kShown);
  }
  const auto& pos = ds.data.positions;
  const int n = static_cast<int>(pos.size());
  const auto at = [&](int i) -> const TurntablePosition& {
    return pos[static_cast<std::size_t>(i)];
  };
  std::vector<bool> taken(pos.size(), false);

  // z-up: every position at I = 0° (within the set tolerance); its toolface is meaningless.
  for (int i = 0; i < n; ++i) {
    if (at(i).inclination_deg <= set_tol) {
      ds.tc.z_up.push_back(i);
      taken[static_cast<std::size_t>(i)] = true;
    }
  }

  // x-up and y-up: the one position at I = 90° nearest to T = t0, within the position tolerance
  // (nearest toolface first, then nearest inclination, then first in the file).
  const auto pick = [&](double t0) -> std::optional<int> {
    std::optional<int> best;
    double best_dt = 0;
    double best_di = 0;
    for (int i = 0; i < n; ++i) {
      if (taken[static_cast<std::size_t>(i)]) continue;
      const double di = std::abs(at(i).inclination_deg - 90.0);
      const double dt = toolface_distance_deg(at(i).toolface_deg, t0);
      if (di > set_tol || dt > options.position_tolerance_deg) continue;
      if (!best || std::tie(dt, di) < std::tie(best_dt, best_di)) {
        best = i;
        best_dt = dt;
        best_di = di;
      }
    }
    if (best) taken[static_cast<std::size_t>(*best)] = true;
    return best;
  };
  ds.tc.x_up = pick(0.0);
  ds.tc.y_up = pick(90.0);

  // Every other position belongs to a set: cluster the sorted inclinations, a new set starting
  // where the gap to the previous inclination exceeds the set tolerance.
  std::vector<int> rest;
  for (int i = 0; i < n; ++i)
    if (!taken[static_cast<std::size_t>(i)]) rest.push_back(i);
  std::stable_sort(rest.begin(), rest.end(),
                   [&](int a, int b) { return at(a).inclination_deg < at(b).inclination_deg; });

  for (std::size_t k = 0; k < rest.size(); ++k) {
    if (k == 0 || at(rest[k]).inclination_deg - at(rest[k - 1]).inclination_deg > set_tol)
      ds.sets.emplace_back();
    ds.sets.back().positions.push_back(rest[k]);
  }

  for (auto& set : ds.sets) {
    // Mean as first + mean offset: exact when all inclinations are equal (the usual case), so
    // a set at 5.004° is labelled 5.004, not 5.004000000000003.
    const double first = at(set.positions.front()).inclination_deg;
    double offset_sum = 0;
    for (const int i : set.positions) offset_sum += at(i).inclination_deg - first;
    set.inclination_deg = first + offset_sum / static_cast<double>(set.positions.size());
    // Toolface order: wrapped toolface, then the value as given (0° before 360°), inclination,
    // file order.
    const auto key = [&](int i) {
      return std::make_tuple(balcal::wrap_deg_360(at(i).toolface_deg), at(i).toolface_deg,
                             at(i).inclination_deg, i);
    };
    std::sort(set.positions.begin(), set.positions.end(),
              [&](int a, int b) { return key(a) < key(b); });
  }
  std::reverse(ds.sets.begin(), ds.sets.end());  // decreasing inclination
  return ds;
}

std::optional<int> find_in_set(const Dataset& dataset, const InclinationSet& set,
                               double toolface_deg, double tolerance_deg) {
  std::optional<int> best;
  double best_d = 0;
  for (const int i : set.positions) {
    const double d = toolface_distance_deg(
        dataset.data.positions[static_cast<std::size_t>(i)].toolface_deg, toolface_deg);
    if (d <= tolerance_deg && (!best || d < best_d)) {
      best = i;
      best_d = d;
    }
  }
  return best;
}

std::optional<Eigen::Vector3d> mean_z_up_reading(const Dataset& dataset) {
  if (dataset.tc.z_up.empty()) return std::nullopt;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  long count = 0;
  for (const int i : dataset.tc.z_up) {
    const auto& p = dataset.data.positions[static_cast<std::size_t>(i)];
    sum += p.mean_reading * static_cast<double>(p.reading_count);
    count += p.reading_count;
  }
  return Eigen::Vector3d(sum / static_cast<double>(count));
}

}  // namespace balcal::app
