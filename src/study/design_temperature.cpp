#include "study/design_temperature.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>

#include <fmt/format.h>

#include "balcal/stats.hpp"
#include "balcal/temperature_table.hpp"
#include "io/csv_fields.hpp"
#include "io/input_error.hpp"

namespace balcal::app {

namespace {

using csv::max_temperature_c;  // the temperatures a reading may carry, as in the files
using csv::min_temperature_c;

/// Temperatures closer than this are one evaluation temperature, °C.
constexpr double same_temperature_c = 1e-9;

using Table = balcal::TemperatureTable<double, max_temperature_grid_count, 1>;

/// The evaluation temperatures: every step of the range, its ends, and every grid's points and
/// midpoints, ascending, those within same_temperature_c of the one before left out.
std::vector<double> evaluation_temperatures(const TemperatureStudyConfig& c) {
  std::vector<double> t;
  const double count = std::floor((c.high_c - c.low_c) / c.step_c + 1e-9);
  for (long k = 0; k <= static_cast<long>(count); ++k)
    t.push_back(c.low_c + static_cast<double>(k) * c.step_c);
  t.push_back(c.high_c);
  for (const int n : c.grid_counts) {
    const std::vector<double> g = temperature_grid(c.low_c, c.high_c, n);
    for (std::size_t j = 0; j < g.size(); ++j) {
      t.push_back(g[j]);
      if (j + 1 < g.size()) t.push_back((g[j] + g[j + 1]) / 2);
    }
  }
  std::sort(t.begin(), t.end());
  t.erase(std::unique(t.begin(), t.end(),
                      [](double a, double b) { return b - a <= same_temperature_c; }),
          t.end());
  return t;
}

std::size_t index_of(const std::vector<double>& sorted, double v) {
  return static_cast<std::size_t>(
      std::lower_bound(sorted.begin(), sorted.end(), v - same_temperature_c) - sorted.begin());
}

}  // namespace

void validate_temperature_study(const TemperatureStudyConfig& c) {
  const auto in_limits = [](double v) {
    return std::isfinite(v) && v >= min_temperature_c && v <= max_temperature_c;
  };
  if (!in_limits(c.low_c) || !in_limits(c.high_c) || !(c.low_c < c.high_c)) {
    throw InputError("low_c:high_c", 0, "",
                     fmt::format("LOW:HIGH must satisfy {} <= LOW < HIGH <= {} degC, got {}:{}",
                                 min_temperature_c, max_temperature_c, c.low_c, c.high_c));
  }
  if (c.single_c && !in_limits(*c.single_c)) {
    throw InputError("single_c", 0, "",
                     fmt::format("{} degC is outside {} to {} degC", *c.single_c, min_temperature_c,
                                 max_temperature_c));
  }
  if (c.grid_counts.empty()) throw InputError("grid_counts", 0, "", "at least one table is needed");
  for (std::size_t k = 0; k < c.grid_counts.size(); ++k) {
    const int n = c.grid_counts[k];
    if (n < 2 || n > max_temperature_grid_count) {
      throw InputError("grid_counts", 0, "",
                       fmt::format("{} calibration temperatures: a table has 2 to {}", n,
                                   max_temperature_grid_count));
    }
    if (k > 0 && n <= c.grid_counts[k - 1])
      throw InputError("grid_counts", 0, "", "the counts must be ascending, each once");
  }
  if (!(c.step_c > 0) || !std::isfinite(c.step_c))
    throw InputError("step_c", 0, "", "the step must be a positive number of degC");
  if ((c.high_c - c.low_c) / c.step_c > static_cast<double>(max_temperature_samples)) {
    throw InputError("step_c", 0, "",
                     fmt::format("{} degC gives more than {} temperatures over {}:{} degC",
                                 c.step_c, max_temperature_samples, c.low_c, c.high_c));
  }
  if (!(c.tolerance > 0) || !std::isfinite(c.tolerance))
    throw InputError("tolerance", 0, "", "the tolerance must be a positive percentage");
}

std::vector<double> temperature_grid(double low_c, double high_c, int n) {
  std::vector<double> g;
  for (int k = 0; k < n; ++k) {
    g.push_back(k == n - 1 ? high_c : low_c + (high_c - low_c) * k / (n - 1));
  }
  return g;
}

bool within_tolerance(const TemperatureCurve& curve, const TemperatureCurve& isothermal,
                      double tolerance) {
  for (std::size_t q = 0; q < curve.points.size(); ++q) {
    if (!(curve.points[q].sigma_T_deg <= (1 + tolerance) * isothermal.points[q].sigma_T_deg + 1e-9))
      return false;
  }
  return true;
}

TemperatureStudy predict_temperature_study(const StudyConfig& config, const StudyLayout& layout,
                                           const StudyPrediction& prediction,
                                           const TemperatureStudyConfig& temperature) {
  validate_temperature_study(temperature);
  TemperatureStudy out;
  out.config = temperature;
  out.single_c = temperature.single_c.value_or(config.model.reference_temperature_c);
  out.temperatures_c = evaluation_temperatures(temperature);
  const std::vector<double>& ts = out.temperatures_c;

  // The noise-free sessions at every evaluation temperature (at the grid's below).
  std::vector<std::vector<Eigen::Vector3d>> at_t;
  at_t.reserve(ts.size());
  for (const double t : ts)
    at_t.push_back(noise_free_session(model_at_temperature(config.model, t), layout));

  out.cells.resize(layout.cells.size());
  for (std::size_t i = 0; i < layout.cells.size(); ++i)
    out.cells[i].noise_sigma_T_deg = prediction.cells[i].toolface.noise_std_dev_deg;

  // The grids: the isothermal tool (calibrated at t itself), the single temperature, each table.
  std::vector<std::vector<double>> grids{{}, {out.single_c}};
  for (const int n : temperature.grid_counts)
    grids.push_back(temperature_grid(temperature.low_c, temperature.high_c, n));

  const std::vector<double>& sets = config.plan.set_inclinations_deg;
  auto table = std::make_unique<Table>();
  const auto calibrate_row = [&](const StudyCalibration& cal,
                                 const std::vector<Eigen::Vector3d>& session, double t_c) {
    std::vector<Eigen::Vector3d> s;
    for (const int p : cal.session_positions) s.push_back(session[static_cast<std::size_t>(p)]);
    const auto r = balcal::calibrate<double>(cal.prepared, std::span<const Eigen::Vector3d>(s));
    if (!r.ok()) {
      throw InputError(
          "low_c:high_c", 0, "",
          fmt::format("{} at Ic = {}° cannot calibrate at {} degC: {}", method_name(cal.method),
                      cal.calibration_inclination_deg, t_c,
                      describe_calibration_failure(r.status, r.group, r.position, r.figure)));
    }
    (void)table->add(t_c, cal.calibration_inclination_deg, *r.correction);
  };
  // The figures of `cell` at evaluation temperature q through *table.
  const auto point = [&](std::size_t i, std::size_t q) {
    const StudyCell& cell = layout.cells[i];
    balcal::ErrorAccumulator<double> acc;
    for (std::size_t p = 0; p < layout.toolfaces_deg.size(); ++p) {
      const auto index = static_cast<std::size_t>(cell.sweep_begin) + p;
      const auto a = balcal::solve(*table, at_t[q][index], ts[q]);
      acc.add(sets[cell.set], layout.toolfaces_deg[p],
              balcal::AttitudeDeg<double>{a.inclination_deg, a.toolface_deg, a.status});
    }
    const balcal::SeriesStats<double> e = acc.result().toolface_error_deg;
    TemperaturePoint pt;
    pt.sigma_T_systematic_deg = e.std_dev;
    pt.sigma_T_deg = std::hypot(e.std_dev, out.cells[i].noise_sigma_T_deg);
    pt.dT_pp_deg = e.peak_to_peak;
    pt.dT_aver_deg = e.mean;
    return pt;
  };

  for (std::size_t g = 0; g < grids.size(); ++g) {
    const std::vector<double>& grid = grids[g];
    std::vector<std::vector<Eigen::Vector3d>> at_grid;
    for (const double t : grid)
      at_grid.push_back(noise_free_session(model_at_temperature(config.model, t), layout));

    for (std::size_t k = 0; k < layout.calibrations.size(); ++k) {
      const StudyCalibration& cal = layout.calibrations[k];
      std::vector<std::size_t> cells;
      for (std::size_t i = 0; i < layout.cells.size(); ++i)
        if (layout.cells[i].calibration == k) cells.push_back(i);
      std::vector<TemperatureCurve> curves(cells.size());
      for (TemperatureCurve& c : curves) {
        c.grid_count = static_cast<int>(grid.size());
        c.grid_c = grid;
      }
      if (g == 0) {  // isothermal: one table per evaluation temperature
        for (std::size_t q = 0; q < ts.size(); ++q) {
          *table = Table{};
          calibrate_row(cal, at_t[q], ts[q]);
          for (std::size_t c = 0; c < cells.size(); ++c)
            curves[c].points.push_back(point(cells[c], q));
        }
      } else {
        *table = Table{};
        for (std::size_t j = 0; j < grid.size(); ++j) calibrate_row(cal, at_grid[j], grid[j]);
        const int degree =
            std::min(temperature.polynomial_degree, static_cast<int>(grid.size()) - 1);
        if (temperature.polynomial_degree > 0 && degree > 0 &&  // not the single temperature
            table->use_polynomial(degree) != balcal::TemperatureFitStatus::ok)
          throw std::logic_error("a temperature grid refused its polynomial fit");
        for (std::size_t q = 0; q < ts.size(); ++q)
          for (std::size_t c = 0; c < cells.size(); ++c)
            curves[c].points.push_back(point(cells[c], q));
      }
      for (std::size_t c = 0; c < cells.size(); ++c) {
        TemperatureCurve& curve = curves[c];
        for (std::size_t q = 1; q < curve.points.size(); ++q) {
          if (curve.points[q].sigma_T_deg > curve.points[curve.worst].sigma_T_deg) curve.worst = q;
          if (curve.points[q].dT_pp_deg > curve.points[curve.worst_pp].dT_pp_deg)
            curve.worst_pp = q;
        }
        for (std::size_t j = 0; j + 1 < grid.size(); ++j) {
          const std::size_t q = index_of(ts, (grid[j] + grid[j + 1]) / 2);
          if (!curve.worst_midpoint ||
              curve.points[q].sigma_T_deg > curve.points[*curve.worst_midpoint].sigma_T_deg)
            curve.worst_midpoint = q;
        }
        TemperatureCell& cell = out.cells[cells[c]];
        if (g == 0)
          cell.isothermal = std::move(curve);
        else
          cell.curves.push_back(std::move(curve));
      }
    }
  }

  for (TemperatureCell& c : out.cells) {
    for (const TemperatureCurve& curve : c.curves) {
      if (within_tolerance(curve, c.isothermal, temperature.tolerance)) {
        c.temperatures_needed = curve.grid_count;
        break;
      }
    }
  }
  return out;
}

}  // namespace balcal::app
