/// \file stored_evaluation.cpp
/// A stored calibration on another session (stored_evaluation.hpp).

#include "calibration/stored_evaluation.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <ostream>

#include <fmt/format.h>

#include "io/input_error.hpp"
#include "io/temperature_groups.hpp"

namespace balcal::app {

namespace {

std::string_view use_text(StoredUse u) noexcept {
  switch (u) {
    case StoredUse::interpolate: return "matrices interpolated linearly in inclination";
    case StoredUse::nearest: return "the nearest set's matrices";
    case StoredUse::single: return "one set for all readings";
  }
  return "";
}

std::string cell(double v, int decimals) {
  return std::isfinite(v) ? format_fixed(v, decimals) : std::string("n/a");
}

}  // namespace

StoredEvaluation evaluate_stored(const std::vector<StoredSession>& session,
                                 const CalibrationFile& file, const std::string& path,
                                 StoredUse use, std::optional<double> single_deg,
                                 double set_tolerance_deg, std::optional<double> temperature_c) {
  const bool any_set = std::any_of(session.begin(), session.end(),
                                   [](const StoredSession& p) { return !p.dataset.sets.empty(); });
  if (!any_set) {
    throw InputError(session.empty() ? path : session.front().dataset.data.source, 0, "",
                     "no inclination set to evaluate the calibration on");
  }
  const std::string& source = session.front().dataset.data.source;
  const bool grid = !file.temperature_grid_c.empty();
  const bool session_temperature = session.front().dataset.data.has_temperature;
  if (grid && (single_deg || use != StoredUse::interpolate)) {
    throw InputError(single_deg ? "single_deg" : "use", 0, "",
                     path +
                         " has a temperature grid: it is evaluated as its table over "
                         "temperature and inclination (no `single_deg`, `use` linear)");
  }
  if (grid && !session_temperature && !temperature_c) {
    throw InputError(source, 1, "temperature_c",
                     "the calibration has a temperature axis and the session no temperature_c "
                     "column: give the sensor temperature with `temperature_c` C");
  }
  if (temperature_c && (!grid || session_temperature)) {
    throw InputError("temperature_c", 0, "",
                     grid ? source +
                                " has a temperature_c column: each position is evaluated at "
                                "its rows' temperature"
                          : path + ": the calibration has no temperature axis");
  }
  StoredEvaluation ev;
  ev.session = source;
  ev.calibration = path;
  ev.file = &file;
  ev.use = single_deg ? StoredUse::single : use;
  std::unique_ptr<AppCorrectionTable> table;
  std::unique_ptr<AppTemperatureTable> temperature_table;
  if (grid) {
    temperature_table = make_temperature_table(file, path);
  } else {
    table = make_correction_table(file, path);
  }
  const CalibrationFileSet* single = nullptr;
  if (single_deg) {
    single = &nearest_set(file, *single_deg);
    ev.single_inclination_deg = single->calibration_inclination_deg;
  }
  for (const StoredSession& part : session) {
    const std::optional<double> part_c =
        part.temperature ? std::optional<double>(part.temperature->temperature_c) : std::nullopt;
    if (part.temperature) ev.temperatures.push_back(*part.temperature);
    for (const InclinationSet& set : part.dataset.sets) {
      StoredSetResult r;
      r.temperature_c = part_c;
      r.set_inclination_deg = set.inclination_deg;
      balcal::ErrorAccumulator<double> errors;
      long passes = 0;
      for (const int index : set.positions) {
        const TurntablePosition& p = part.dataset.data.positions[static_cast<std::size_t>(index)];
        balcal::AttitudeDeg<double> solved{};
        if (single != nullptr) {
          solved = balcal::solve_attitude_deg<double>(single->correction.apply(p.mean_reading));
          errors.add(p.inclination_deg, p.toolface_deg, solved);
          continue;
        }
        balcal::TableAttitude<double> a;
        if (temperature_table) {
          const auto t = balcal::solve(*temperature_table, p.mean_reading,
                                       temperature_c ? *temperature_c : p.mean_temperature_c);
          a = t;
          r.temperature_below += t.temperature_range == balcal::TemperatureRange::clamped_below;
          r.temperature_above += t.temperature_range == balcal::TemperatureRange::clamped_above;
        } else {
          a = balcal::solve(*table, p.mean_reading);
        }
        solved = {a.inclination_deg, a.toolface_deg, a.status};
        passes += a.passes;
        r.max_passes = std::max(r.max_passes, a.passes);
        if (a.range == balcal::TableRange::clamped_below ||
            a.range == balcal::TableRange::clamped_above)
          ++r.clamped;
        if (ev.use == StoredUse::nearest && a.inclination_valid()) {
          const CalibrationFileSet& s = nearest_set(file, a.inclination_deg);
          solved = balcal::solve_attitude_deg<double>(s.correction.apply(p.mean_reading));
        }
        errors.add(p.inclination_deg, p.toolface_deg, solved);
      }
      r.held_out = errors.result();
      if (!set.positions.empty())
        r.mean_passes = static_cast<double>(passes) / static_cast<double>(set.positions.size());
      const double at_c = temperature_c ? *temperature_c : part_c.value_or(0);
      for (const CalibrationFileSet& s : file.sets) {
        if (!s.in_sample ||
            std::abs(s.set_inclination_deg - set.inclination_deg) > set_tolerance_deg)
          continue;
        if (grid && !(std::abs(*s.temperature_c - at_c) <= file.temperature_tolerance_c)) continue;
        r.in_sample = s.in_sample;
      }
      ev.sets.push_back(r);
    }
  }
  return ev;
}

std::vector<TemperatureEvaluation> held_out_by_temperature(const StoredEvaluation& ev) {
  const std::optional<Method> method = parse_method(ev.file->method);
  if (!method) {
    throw InputError(ev.calibration, 0, "method",
                     fmt::format("unknown method '{}'", ev.file->method));
  }
  std::vector<TemperatureEvaluation> by_temperature;
  for (const SessionTemperature& t : ev.temperatures) {
    TemperatureEvaluation te{t.temperature_c, t.min_temperature_c, t.max_temperature_c, {}};
    te.evaluation.source = ev.session + " held out with " + ev.calibration;
    te.evaluation.methods = {*method};
    for (const StoredSetResult& r : ev.sets) {
      if (r.temperature_c != t.temperature_c) continue;
      MethodSetResult m;
      m.method = *method;
      m.set_index = static_cast<int>(te.evaluation.set_inclinations_deg.size());
      m.set_inclination_deg = r.set_inclination_deg;
      m.available = true;
      m.stats = r.held_out;
      te.evaluation.set_inclinations_deg.push_back(r.set_inclination_deg);
      te.evaluation.results.push_back(std::move(m));
    }
    by_temperature.push_back(std::move(te));
  }
  return by_temperature;
}

namespace {

/// The text and md table rows of the sets of `ev` at `temperature_c` (all when nullopt).
void write_stored_rows(std::ostream& out, const StoredEvaluation& ev,
                       std::optional<double> temperature_c) {
  out << "| set I (°) | n | dI mean | dI p-p | σ_I | dT mean | dT p-p | σ_T | in-sample σ_I | "
         "in-sample σ_T | passes (max) |\n";
  out << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const StoredSetResult& r : ev.sets) {
    if (r.temperature_c != temperature_c) continue;
    const auto& i = r.held_out.inclination_error_deg;
    const auto& t = r.held_out.toolface_error_deg;
    out << fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
                       format_fixed(r.set_inclination_deg, 3), r.held_out.point_count,
                       cell(i.mean, 4), cell(i.peak_to_peak, 4), cell(i.std_dev, 4),
                       cell(t.mean, 4), cell(t.peak_to_peak, 4), cell(t.std_dev, 4),
                       r.in_sample ? cell(r.in_sample->inclination_error_deg.std_dev, 4) : "n/a",
                       r.in_sample ? cell(r.in_sample->toolface_error_deg.std_dev, 4) : "n/a",
                       ev.use == StoredUse::single
                           ? std::string("1")
                           : fmt::format("{:.2f} ({})", r.mean_passes, r.max_passes));
  }
}

/// "N readings" (singular for 1).
std::string readings(std::size_t n) { return fmt::format("{} reading{}", n, n == 1 ? "" : "s"); }

/// The notes below a table: readings outside the calibration's inclinations and temperatures.
void write_clamped_notes(std::ostream& out, const StoredEvaluation& ev,
                         std::optional<double> temperature_c) {
  std::size_t clamped = 0;
  std::size_t below = 0;
  std::size_t above = 0;
  for (const StoredSetResult& r : ev.sets) {
    if (r.temperature_c != temperature_c) continue;
    clamped += r.clamped;
    below += r.temperature_below;
    above += r.temperature_above;
  }
  if (clamped > 0 && ev.use != StoredUse::single) {
    out << fmt::format("\n{} outside the calibration's inclinations used the end set's matrices.\n",
                       readings(clamped));
  }
  const std::vector<double>& grid = ev.file->temperature_grid_c;
  if (below > 0) {
    out << fmt::format(
        "\n{} below {} °C (the calibration's coldest temperature) used its matrices "
        "(clamped).\n",
        readings(below), format_shortest(grid.front()));
  }
  if (above > 0) {
    out << fmt::format(
        "\n{} above {} °C (the calibration's hottest temperature) used its matrices "
        "(clamped).\n",
        readings(above), format_shortest(grid.back()));
  }
}

}  // namespace

void write_stored_report(std::ostream& out, const StoredEvaluation& ev, ReportFormat format) {
  if (format == ReportFormat::json)
    throw InputError(
        "format", 0, "",
        "json is not offered with a calibration file as `calibration` (text, md and csv are)");
  const CalibrationFile& f = *ev.file;
  const bool by_temperature = !ev.temperatures.empty();
  if (format == ReportFormat::csv) {
    out << (by_temperature ? "temperature_c," : "")
        << "set_inclination_deg,points,held_out_mean_di_deg,held_out_pp_di_deg,"
           "held_out_std_di_deg,held_out_mean_dt_deg,held_out_pp_dt_deg,held_out_std_dt_deg,"
           "in_sample_std_di_deg,in_sample_std_dt_deg,max_passes,clamped"
        << (by_temperature ? ",temperature_below,temperature_above" : "") << '\n';
    for (const StoredSetResult& r : ev.sets) {
      const auto& i = r.held_out.inclination_error_deg;
      const auto& t = r.held_out.toolface_error_deg;
      const auto num = [](double v) { return format_shortest(v); };
      if (by_temperature) out << num(r.temperature_c.value_or(0)) << ',';
      out << fmt::format(
          "{},{},{},{},{},{},{},{},{},{},{},{}", num(r.set_inclination_deg), r.held_out.point_count,
          num(i.mean), num(i.peak_to_peak), num(i.std_dev), num(t.mean), num(t.peak_to_peak),
          num(t.std_dev), r.in_sample ? num(r.in_sample->inclination_error_deg.std_dev) : "",
          r.in_sample ? num(r.in_sample->toolface_error_deg.std_dev) : "", r.max_passes, r.clamped);
      if (by_temperature) out << ',' << r.temperature_below << ',' << r.temperature_above;
      out << '\n';
    }
    return;
  }
  std::string grid;
  for (const double t : f.temperature_grid_c)
    grid += (grid.empty() ? ", temperature grid " : ", ") + format_shortest(t);
  if (!grid.empty()) grid += " °C";
  out << fmt::format("Stored calibration {} ({}, rule {}, unit {}, {} set{}{}) on {}\n",
                     ev.calibration, f.method, f.rule, f.unit, f.sets.size(),
                     f.sets.size() == 1 ? "" : "s", grid, ev.session);
  out << "Correction: "
      << (f.temperature_grid_c.empty() ? use_text(ev.use)
                                       : "matrices interpolated linearly in temperature (at each "
                                         "position's temperature) and inclination");
  if (ev.use == StoredUse::single)
    out << fmt::format(" (calibrated at {}°)", format_shortest(ev.single_inclination_deg));
  out << ". Errors in degrees; held out: the session calibrated nothing.\n\n";
  if (!by_temperature) {
    write_stored_rows(out, ev, std::nullopt);
    write_clamped_notes(out, ev, std::nullopt);
    return;
  }
  for (std::size_t k = 0; k < ev.temperatures.size(); ++k) {
    const SessionTemperature& t = ev.temperatures[k];
    out << fmt::format(
        "{}Held out at {}:\n\n", k == 0 ? "" : "\n",
        describe_temperature(t.temperature_c, t.min_temperature_c, t.max_temperature_c));
    write_stored_rows(out, ev, t.temperature_c);
    write_clamped_notes(out, ev, t.temperature_c);
  }
}

}  // namespace balcal::app
