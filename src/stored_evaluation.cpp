/// \file stored_evaluation.cpp
/// A stored calibration on another session (stored_evaluation.hpp).

#include "stored_evaluation.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <ostream>

#include <fmt/format.h>

#include "input_error.hpp"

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

StoredEvaluation evaluate_stored(const Dataset& session, const CalibrationFile& file,
                                 const std::string& path, StoredUse use,
                                 std::optional<double> single_deg, double set_tolerance_deg) {
  if (session.sets.empty()) {
    throw InputError(session.data.source, 0, "",
                     "no inclination set to evaluate the calibration on");
  }
  StoredEvaluation ev;
  ev.session = session.data.source;
  ev.calibration = path;
  ev.file = &file;
  ev.use = single_deg ? StoredUse::single : use;
  const std::unique_ptr<AppCorrectionTable> table = make_correction_table(file, path);
  const CalibrationFileSet* single = nullptr;
  if (single_deg) {
    single = &nearest_set(file, *single_deg);
    ev.single_inclination_deg = single->calibration_inclination_deg;
  }
  for (const InclinationSet& set : session.sets) {
    StoredSetResult r;
    r.set_inclination_deg = set.inclination_deg;
    balcal::ErrorAccumulator<double> errors;
    long passes = 0;
    for (const int index : set.positions) {
      const TurntablePosition& p = session.data.positions[static_cast<std::size_t>(index)];
      balcal::AttitudeDeg<double> solved{};
      if (single != nullptr) {
        solved = balcal::solve_attitude_deg<double>(single->correction.apply(p.mean_reading));
      } else {
        const balcal::TableAttitude<double> a = balcal::solve(*table, p.mean_reading);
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
      }
      errors.add(p.inclination_deg, p.toolface_deg, solved);
    }
    r.held_out = errors.result();
    if (!set.positions.empty())
      r.mean_passes = static_cast<double>(passes) / static_cast<double>(set.positions.size());
    for (const CalibrationFileSet& s : file.sets) {
      if (s.in_sample && std::abs(s.set_inclination_deg - set.inclination_deg) <= set_tolerance_deg)
        r.in_sample = s.in_sample;
    }
    ev.sets.push_back(r);
  }
  return ev;
}

void write_stored_report(std::ostream& out, const StoredEvaluation& ev, ReportFormat format) {
  if (format == ReportFormat::json)
    throw InputError("--format", 0, "", "json is not offered with a calibration file as --cal");
  const CalibrationFile& f = *ev.file;
  if (format == ReportFormat::csv) {
    out << "set_inclination_deg,points,held_out_mean_di_deg,held_out_pp_di_deg,"
           "held_out_std_di_deg,held_out_mean_dt_deg,held_out_pp_dt_deg,held_out_std_dt_deg,"
           "in_sample_std_di_deg,in_sample_std_dt_deg,max_passes,clamped\n";
    for (const StoredSetResult& r : ev.sets) {
      const auto& i = r.held_out.inclination_error_deg;
      const auto& t = r.held_out.toolface_error_deg;
      const auto num = [](double v) { return format_shortest(v); };
      out << fmt::format("{},{},{},{},{},{},{},{},{},{},{},{}\n", num(r.set_inclination_deg),
                         r.held_out.point_count, num(i.mean), num(i.peak_to_peak), num(i.std_dev),
                         num(t.mean), num(t.peak_to_peak), num(t.std_dev),
                         r.in_sample ? num(r.in_sample->inclination_error_deg.std_dev) : "",
                         r.in_sample ? num(r.in_sample->toolface_error_deg.std_dev) : "",
                         r.max_passes, r.clamped);
    }
    return;
  }
  out << fmt::format("Stored calibration {} ({}, rule {}, unit {}, {} set{}) on {}\n",
                     ev.calibration, f.method, f.rule, f.unit, f.sets.size(),
                     f.sets.size() == 1 ? "" : "s", ev.session);
  out << "Correction: " << use_text(ev.use);
  if (ev.use == StoredUse::single)
    out << fmt::format(" (calibrated at {}°)", format_shortest(ev.single_inclination_deg));
  out << ". Errors in degrees; held out: the session calibrated nothing.\n\n";
  out << "| set I (°) | n | dI mean | dI p-p | σ_I | dT mean | dT p-p | σ_T | in-sample σ_I | "
         "in-sample σ_T | passes (max) |\n";
  out << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const StoredSetResult& r : ev.sets) {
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
  std::size_t clamped = 0;
  for (const StoredSetResult& r : ev.sets) clamped += r.clamped;
  if (clamped > 0 && ev.use != StoredUse::single) {
    out << fmt::format(
        "\n{} reading{} outside the calibration's inclinations used the end set's "
        "matrices.\n",
        clamped, clamped == 1 ? "" : "s");
  }
}

}  // namespace balcal::app
