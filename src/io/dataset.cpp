/// \file dataset.cpp
/// Inclination sets and TC's calibration positions (docs/csv.md, "Sets and TC positions").

#include "io/dataset.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <string>
#include <tuple>

#include <fmt/format.h>

#include "balcal/angles.hpp"
#include "io/input_error.hpp"

namespace balcal::app {
namespace {

/// |T − T0| compared across 0°/360°, in [0°, 180°]. Both are wrapped first, so toolfaces equal
/// modulo 360° (0°, 360°, 720°) are at exactly the same distance from any T0.
[[nodiscard]] double toolface_distance_deg(double t, double t0) noexcept {
  return std::abs(balcal::wrap_deg_180(balcal::wrap_deg_360(t) - balcal::wrap_deg_360(t0)));
}

void check_tolerance(double value, const char* setting) {
  if (!std::isfinite(value) || value < 0)
    throw InputError(setting, 0, "", fmt::format("must be a finite number >= 0, got {}", value));
}

/// |v| without squares that overflow or underflow: the largest component times the norm of v
/// scaled by it (1e160 and 1e-200 readings have a finite, exact-enough magnitude).
[[nodiscard]] double scaled_norm(const Eigen::Vector3d& v) noexcept {
  const double m = v.cwiseAbs().maxCoeff();
  if (!(m > 0) || !std::isfinite(m)) return m;
  return m * (v / m).norm();
}

/// The median of `values` (reordered); the mean of the middle two for an even count, computed
/// so that it cannot overflow. `values` is not empty.
[[nodiscard]] double median_of(std::vector<double>& values) {
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  const double upper = *mid;
  if (values.size() % 2 == 1) return upper;
  const double lower = *std::max_element(values.begin(), mid);
  const double gap = upper - lower;
  return std::isfinite(gap) ? lower + gap / 2 : lower / 2 + upper / 2;
}

/// `v` for a message, 6 significant digits; never "inf" (a difference of two huge readings).
[[nodiscard]] std::string number_text(double v) {
  if (std::isfinite(v)) return fmt::format("{:.6g}", v);
  return v > 0 ? "more than 1.8e308" : "less than -1.8e308";
}

/// One position of one file, as the plausibility checks see it.
struct Member {
  const TurntableData* part;
  const TurntablePosition* position;
};

/// The per-axis median of the kept readings of `members` (the robust centre of a group).
[[nodiscard]] Eigen::Vector3d median_reading(const std::vector<Member>& members) {
  Eigen::Vector3d centre;
  std::vector<double> values;
  for (int k = 0; k < 3; ++k) {
    values.clear();
    for (const Member& m : members) {
      for (int r = 0; r < m.position->kept_reading_count; ++r)
        values.push_back(m.position->kept_readings[static_cast<std::size_t>(3 * r + k)]);
    }
    centre[k] = median_of(values);
  }
  return centre;
}

struct Warning {
  std::size_t part;  ///< index of the file, for the order
  long line;
  std::string text;
  const TurntablePosition* position = nullptr;  ///< the position it names
};

/// "the 4 rows at I = 1°, T = 45°" (one position), with the files when it spans several.
[[nodiscard]] std::string group_label(const std::vector<Member>& members, bool z_up,
                                      double set_tolerance_deg) {
  long rows = 0;
  std::vector<std::string> files;
  for (const Member& m : members) {
    rows += m.position->reading_count;
    if (std::find(files.begin(), files.end(), m.part->source) == files.end())
      files.push_back(m.part->source);
  }
  const TurntablePosition& p = *members.front().position;
  std::string label =
      z_up
          ? fmt::format("the {} z-up rows (I within {}° of 0°, averaged into TC's z-up reading)",
                        rows, set_tolerance_deg)
          : fmt::format("the {} rows at I = {}°, T = {}°", rows, p.inclination_deg, p.toolface_deg);
  if (files.size() > 1) {
    label += " in ";
    for (std::size_t i = 0; i < files.size(); ++i) label += (i ? ", " : "") + files[i];
  }
  return label;
}

/// Check 1 (docs/csv.md, "Plausibility checks"): the rows averaged together agree. The centre c
/// is the per-axis median of the group's kept readings; a row conflicts when, in some axis, it
/// lies more than fraction·R from c, R the median |reading| of all rows (`magnitude`). The
/// extremes of every position bound all its rows, so testing them tests every row. Returns the
/// warning for the worst row, if any.
[[nodiscard]] std::optional<Warning> disagreeing_rows(const std::vector<std::size_t>& part_index,
                                                      const std::vector<Member>& members, bool z_up,
                                                      double fraction, double magnitude,
                                                      double set_tolerance_deg) {
  static constexpr const char* kAxis[] = {"ax", "ay", "az"};
  const Eigen::Vector3d centre = median_reading(members);
  const double limit = fraction * magnitude;
  long rows = 0;
  for (const Member& m : members) rows += m.position->reading_count;
  if (rows < 2) return std::nullopt;
  double worst = -1;
  std::size_t worst_member = 0;
  int worst_axis = 0;
  bool worst_high = false;
  for (std::size_t i = 0; i < members.size(); ++i) {
    const TurntablePosition& p = *members[i].position;
    for (int k = 0; k < 3; ++k) {
      const double high = p.max_reading[k] - centre[k];
      const double low = centre[k] - p.min_reading[k];
      const double d = std::max(high, low);
      if (d > limit && d > worst) {
        worst = d;
        worst_member = i;
        worst_axis = k;
        worst_high = high >= low;
      }
    }
  }
  if (worst < 0) return std::nullopt;
  const TurntablePosition& p = *members[worst_member].position;
  const auto k = static_cast<std::size_t>(worst_axis);
  const long line = worst_high ? p.max_line[k] : p.min_line[k];
  const double value = worst_high ? p.max_reading[worst_axis] : p.min_reading[worst_axis];
  const std::string& file = members[worst_member].part->source;
  return Warning{
      part_index[worst_member], line,
      fmt::format(
          "{}:{}: column '{}': {} disagree: {} = {:.6g} on line {} is {} from their "
          "median {:.6g}, more than {}% of the median |reading| {} of all rows; their "
          "mean is used, but rows this far apart usually mean a mislabelled position, a reading "
          "in another unit or a spike: check line {}",
          file, line, kAxis[k], group_label(members, z_up, set_tolerance_deg), kAxis[k], value,
          line, number_text(worst), centre[worst_axis], fraction * 100, number_text(magnitude),
          line),
      &p};
}

/// The plausibility checks of docs/csv.md over the files `parts` (before they are merged): every
/// group of rows that is averaged into one reading (one (I, T) across all files; all z-up
/// positions) agrees within itself, and every position's |reading| agrees with the median
/// |reading| of all rows. At most one warning per position (check 2 skips the position check 1
/// named).
std::vector<std::string> plausibility_warnings(const std::vector<TurntableData>& parts,
                                               const DatasetOptions& options) {
  // The groups: z-up, then each exact (I, T) in order of first appearance.
  std::vector<std::vector<Member>> groups(1);
  std::vector<std::vector<std::size_t>> group_parts(1);
  std::map<std::pair<double, double>, std::size_t> index;
  for (std::size_t f = 0; f < parts.size(); ++f) {
    for (const TurntablePosition& p : parts[f].positions) {
      if (p.kept_reading_count == 0) continue;  // made by hand: nothing to compare
      std::size_t g = 0;
      if (p.inclination_deg > options.set_tolerance_deg) {
        const auto [it, inserted] =
            index.try_emplace({p.inclination_deg, p.toolface_deg}, groups.size());
        if (inserted) {
          groups.emplace_back();
          group_parts.emplace_back();
        }
        g = it->second;
      }
      groups[g].push_back({&parts[f], &p});
      group_parts[g].push_back(f);
    }
  }
  // R, the median |reading| over all rows: each position's |reading| (the norm of its own
  // median) weighted by its row count.
  std::vector<std::pair<double, long>> magnitudes;  // (|c|, rows)
  long total_rows = 0;
  for (const TurntableData& part : parts) {
    for (const TurntablePosition& p : part.positions) {
      if (p.kept_reading_count == 0) continue;
      magnitudes.emplace_back(scaled_norm(median_reading({{&part, &p}})), p.reading_count);
      total_rows += p.reading_count;
    }
  }
  double reference = 0;  // R: the median |reading| over all rows
  {
    std::vector<std::pair<double, long>> sorted = magnitudes;
    std::sort(sorted.begin(), sorted.end());
    long seen = 0;
    for (const auto& [m, rows] : sorted) {
      seen += rows;
      if (2 * seen >= total_rows) {
        reference = m;
        break;
      }
    }
  }
  std::vector<Warning> warnings;
  std::vector<const TurntablePosition*> named;  // positions a warning already names
  for (std::size_t g = 0; g < groups.size(); ++g) {
    if (groups[g].empty()) continue;
    if (auto w = disagreeing_rows(group_parts[g], groups[g], g == 0, options.max_reading_spread,
                                  reference, options.set_tolerance_deg)) {
      named.push_back(w->position);
      warnings.push_back(std::move(*w));
    }
  }

  // Check 2: each position's |reading| against R.
  if (!magnitudes.empty()) {
    const double allowed = options.max_magnitude_deviation;
    std::size_t n = 0;
    for (std::size_t f = 0; f < parts.size(); ++f) {
      for (const TurntablePosition& p : parts[f].positions) {
        if (p.kept_reading_count == 0) continue;
        const double m = magnitudes[n++].first;
        if (!(reference > 0)) continue;
        const double ratio = m / reference;
        if (std::abs(ratio - 1) <= allowed) continue;
        if (std::find(named.begin(), named.end(), &p) != named.end()) continue;
        warnings.push_back(
            {f, p.first_line,
             fmt::format("{}:{}: the {} rows at I = {}°, T = {}° have |reading| {}, {}% "
                         "of the median |reading| {} of all {} rows (allowed: {}% to {}%); "
                         "used as they are, but a calibrated accelerometer's |reading| agrees "
                         "within a few percent at every attitude: a file in another unit, a dead "
                         "axis or a mislabelled row?",
                         parts[f].source, p.first_line, p.reading_count, p.inclination_deg,
                         p.toolface_deg, number_text(m), number_text(ratio * 100),
                         number_text(reference), total_rows, 100 - allowed * 100,
                         100 + allowed * 100)});
      }
    }
  }
  // Check 3: the temperatures of the rows of each position.
  for (std::size_t f = 0; f < parts.size(); ++f) {
    for (const TurntablePosition& p : parts[f].positions) {
      if (p.temperature_count == 0) continue;
      const double spread = p.max_temperature_c - p.min_temperature_c;
      if (spread <= options.max_temperature_spread_c) continue;
      const long line = std::max(p.min_temperature_line, p.max_temperature_line);
      warnings.push_back(
          {f, line,
           fmt::format("{}:{}: column 'temperature_c': the {} rows at I = {}°, T = {}° were "
                       "recorded at {} to {} degC (lines {} and {}), more than {} degC apart; "
                       "their mean is used, but bias and scale factor move with temperature: "
                       "sessions at several temperatures in one file? Give one file per "
                       "temperature",
                       parts[f].source, line, p.reading_count, p.inclination_deg, p.toolface_deg,
                       number_text(p.min_temperature_c), number_text(p.max_temperature_c),
                       p.min_temperature_line, p.max_temperature_line,
                       number_text(options.max_temperature_spread_c))});
    }
  }
  std::stable_sort(warnings.begin(), warnings.end(), [](const Warning& a, const Warning& b) {
    return std::tie(a.part, a.line) < std::tie(b.part, b.line);
  });
  std::vector<std::string> texts;
  for (Warning& w : warnings) texts.push_back(std::move(w.text));
  return texts;
}

/// Merges several files: positions at the same exact (I, T) are averaged over all their rows.
TurntableData merge(std::vector<TurntableData> parts) {
  if (parts.size() == 1) return std::move(parts.front());
  TurntableData out;
  std::map<std::pair<double, double>, std::size_t> index;
  for (TurntableData& part : parts) {
    out.source += (out.source.empty() ? "" : ", ") + part.source;
    out.row_count += part.row_count;
    out.has_temperature = out.has_temperature || part.has_temperature;
    for (std::string& c : part.comments) out.comments.push_back(std::move(c));
    for (const TurntablePosition& p : part.positions) {
      const auto [it, inserted] =
          index.try_emplace({p.inclination_deg, p.toolface_deg}, out.positions.size());
      if (inserted) {
        out.positions.push_back(p);
        continue;
      }
      TurntablePosition& q = out.positions[it->second];
      const int n = q.reading_count + p.reading_count;
      q.mean_reading = (q.mean_reading * q.reading_count + p.mean_reading * p.reading_count) / n;
      q.reading_count = n;
      if (p.temperature_count > 0) {
        if (q.temperature_count == 0 || p.min_temperature_c < q.min_temperature_c) {
          q.min_temperature_c = p.min_temperature_c;
          q.min_temperature_line = p.min_temperature_line;
        }
        if (q.temperature_count == 0 || p.max_temperature_c > q.max_temperature_c) {
          q.max_temperature_c = p.max_temperature_c;
          q.max_temperature_line = p.max_temperature_line;
        }
        q.temperature_count += p.temperature_count;
        q.temperature_sum_c += p.temperature_sum_c;
        q.mean_temperature_c = q.temperature_sum_c / q.temperature_count;
      }
    }
  }
  return out;
}

}  // namespace

Dataset build_dataset(TurntableData data, const DatasetOptions& options) {
  std::vector<TurntableData> parts;
  parts.push_back(std::move(data));
  return build_dataset(std::move(parts), options);
}

Dataset build_dataset(std::vector<TurntableData> parts, const DatasetOptions& options) {
  check_tolerance(options.set_tolerance_deg, "set_tolerance_deg");
  check_tolerance(options.position_tolerance_deg, "position_tolerance_deg");
  check_tolerance(options.max_reading_spread, "max_reading_spread");
  check_tolerance(options.max_magnitude_deviation, "max_magnitude_deviation");
  check_tolerance(options.max_temperature_spread_c, "max_temperature_spread_c");
  if (parts.empty()) throw InputError("build_dataset", 0, "", "no data");
  const double set_tol = options.set_tolerance_deg;

  Dataset ds;
  ds.set_tolerance_deg = set_tol;
  ds.warnings = plausibility_warnings(parts, options);
  ds.data = merge(std::move(parts));
  if (options.print_warnings && !ds.warnings.empty()) {
    constexpr std::size_t kShown = 10;
    for (std::size_t i = 0; i < ds.warnings.size() && i < kShown; ++i)
      fmt::print(stderr, "balcal: warning: {}\n", ds.warnings[i]);
    if (ds.warnings.size() > kShown)
      fmt::print(stderr, "balcal: warning: {} more implausible positions\n",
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
