#include "report/design_report.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <ostream>
#include <sstream>
#include <string_view>
#include <utility>

#include <fmt/format.h>

#include "report/text_table.hpp"
#include "sim/model_file.hpp"

namespace balcal::app {

DesignStudy run_design_study(const StudyConfig& config, std::string model_source,
                             const std::optional<TemperatureStudyConfig>& temperature) {
  DesignStudy study;
  study.config = config;
  study.model_source = std::move(model_source);
  if (temperature) validate_temperature_study(*temperature);
  study.layout = build_study_layout(config);  // validates
  study.prediction = predict_study(config, study.layout);
  if (temperature)
    study.temperature =
        predict_temperature_study(config, study.layout, study.prediction, *temperature);
  if (config.trials > 0) study.monte_carlo = run_monte_carlo(config, study.layout);
  return study;
}

std::optional<std::size_t> best_method(const DesignStudy& study, std::size_t protocol,
                                       std::size_t set, bool monte_carlo) {
  std::optional<std::size_t> best;
  double best_value = std::numeric_limits<double>::infinity();
  for (std::size_t m = 0; m < study.layout.method_count; ++m) {
    const std::size_t i = study.layout.cell_index(protocol, m, set);
    double v = std::numeric_limits<double>::quiet_NaN();
    if (monte_carlo) {
      if (study.monte_carlo) v = study.monte_carlo->cells[i].sigma_T.rms;
    } else {
      v = study.prediction.cells[i].toolface.std_dev_deg;
    }
    if (std::isfinite(v) && v < best_value) {
      best_value = v;
      best = m;
    }
  }
  return best;
}

namespace {

// --- Small helpers -----------------------------------------------------------------------------

constexpr int decimals = 5;

std::string fixed(double v) { return format_fixed(v, decimals); }
std::string with_se(double v, double se) {
  return format_fixed(v, decimals) + " ± " + format_fixed(se, decimals);
}
std::string short_number(double v) { return fmt::format("{:.4g}", v); }

/// A design table: left-aligned columns as marked, no trailing spaces, markdown cells as they are.
TextTable design_table() {
  TextTable t;
  t.trim_line_ends = true;
  t.escape_markdown = false;
  return t;
}

std::string_view method_of(const DesignStudy& s, std::size_t m) {
  return method_name(s.config.methods[m]);
}

double calibration_inclination(const DesignStudy& s, const StudyCell& cell) {
  return s.layout.calibrations[cell.calibration].calibration_inclination_deg;
}

std::string protocol_title(const std::optional<double>& ic) {
  if (!ic) return "calibration per set (Ic = I, positions taken from the evaluated sweep)";
  return "calibration at Ic = " + format_fixed(*ic, 3) + "° for every set (TC: its own positions)";
}

std::string rule_name(const balcal::Design<double>& d) { return balcal::to_string(d.rule); }

/// "a / b / c", or "a (×n)" when the values agree to 4 significant digits.
std::string group_list(const std::vector<GroupGeometry>& groups, double GroupGeometry::*field) {
  if (groups.empty()) return "—";
  std::vector<std::string> v;
  for (const GroupGeometry& g : groups) v.push_back(short_number(g.*field));
  if (std::all_of(v.begin(), v.end(), [&](const std::string& x) { return x == v.front(); })) {
    return v.size() == 1 ? v.front() : v.front() + " (×" + std::to_string(v.size()) + ")";
  }
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "" : " / ") + x;
  return s;
}

double group_min(const std::vector<GroupGeometry>& g, double GroupGeometry::*field) {
  if (g.empty()) return std::numeric_limits<double>::quiet_NaN();
  double v = std::numeric_limits<double>::infinity();
  for (const GroupGeometry& x : g) v = std::min(v, x.*field);
  return v;
}

// --- Text and markdown ---------------------------------------------------------------------------

void write_table(std::ostream& out, bool md, TextTable& t, std::string title) {
  t.title = std::move(title);
  if (md) {
    write_markdown_table(out, t);
  } else {
    write_text_table(out, t);
  }
}

// --- Temperature (design_temperature.hpp) ------------------------------------------------------

/// A temperature, °C, to 6 significant digits (66.6667).
std::string celsius(double v) { return fmt::format("{:.6g}", v); }

std::string grid_text(const std::vector<double>& g) {
  std::string t;
  for (const double v : g) {
    if (!t.empty()) t += ", ";
    t += celsius(v);
  }
  return t;
}

std::string curve_label(const TemperatureStudy& ts, const TemperatureCurve& c) {
  if (c.grid_count == 1) return celsius(ts.single_c) + " °C only";
  return std::to_string(c.grid_count) + " temps";
}

std::string tolerance_text(const TemperatureStudy& ts) {
  return format_shortest(1 + ts.config.tolerance) + "×";
}

void write_temperature_human(std::ostream& out, const DesignStudy& s, bool md) {
  const TemperatureStudy& ts = *s.temperature;
  const StudyConfig& c = s.config;
  const std::vector<double>& sets = c.plan.set_inclinations_deg;
  const std::string bullet = md ? "- " : "";
  if (md)
    out << "## Temperature: " << celsius(ts.config.low_c) << " to " << celsius(ts.config.high_c)
        << " °C\n\n";
  else
    out << "Temperature: " << celsius(ts.config.low_c) << " to " << celsius(ts.config.high_c)
        << " °C, degrees\n";
  out << bullet << "Calibrated at " << celsius(ts.single_c)
      << " °C only, against temperature tables of n equally spaced calibration temperatures "
      << (ts.config.polynomial_degree == 0
              ? std::string("interpolated linearly in temperature:")
              : fmt::format("fitted by the least-squares polynomial of degree {} in temperature "
                            "(n − 1 for n ≤ {}):",
                            ts.config.polynomial_degree, ts.config.polynomial_degree));
  for (std::size_t k = 1; k < ts.cells.front().curves.size(); ++k) {
    const TemperatureCurve& g = ts.cells.front().curves[k];
    out << (k == 1 ? " " : "; ") << g.grid_count << ": " << grid_text(g.grid_c) << " °C";
  }
  out << "\n"
      << bullet << "Evaluated at " << ts.temperatures_c.size() << " temperatures (every "
      << celsius(ts.config.step_c)
      << " °C and each table's grid points and midpoints); σ_T is the worst over them, the "
         "thermal part exact (noise-free sessions through the core), the random part the "
         "isothermal prediction's; dT p-p is the noise-free sweep's (docs/temperature.md)\n"
      << bullet
      << "isothermal: the tool calibrated at each temperature and used there; temps needed: the "
         "fewest calibration temperatures whose σ_T is within "
      << tolerance_text(ts) << " the isothermal σ_T at every evaluated temperature (\"> "
      << ts.config.grid_counts.back() << "\": none of the tables)\n\n";

  for (std::size_t p = 0; p < s.layout.protocol_count; ++p) {
    const auto& ic = c.calibration_inclinations_deg[p];
    const std::string suffix = " — " + protocol_title(ic);
    const TemperatureCell& first = ts.cells[s.layout.cell_index(p, 0, 0)];

    TextTable t = design_table();
    t.column("method", true);
    t.column("I (°)");
    t.column("isothermal σ_T (°)");
    t.column(curve_label(ts, first.curves[0]) + " σ_T (°)");
    t.column("at (°C)");
    for (std::size_t k = 1; k < first.curves.size(); ++k)
      t.column(curve_label(ts, first.curves[k]) + " σ_T (°)");
    t.column("temps needed (—)");

    TextTable u = design_table();
    u.column("method", true);
    u.column("I (°)");
    u.column("isothermal dT p-p (°)");
    for (const TemperatureCurve& g : first.curves) u.column(curve_label(ts, g) + " dT p-p (°)");

    for (std::size_t m = 0; m < s.layout.method_count; ++m) {
      for (std::size_t k = 0; k < s.layout.set_count; ++k) {
        const TemperatureCell& cell = ts.cells[s.layout.cell_index(p, m, k)];
        std::vector<std::string> row{std::string(method_of(s, m)), inclination_text(sets[k])};
        std::vector<std::string> row_u = row;
        row.push_back(fixed(cell.isothermal.points[cell.isothermal.worst].sigma_T_deg));
        row_u.push_back(fixed(cell.isothermal.points[cell.isothermal.worst_pp].dT_pp_deg));
        for (std::size_t g = 0; g < cell.curves.size(); ++g) {
          const TemperatureCurve& curve = cell.curves[g];
          row.push_back(fixed(curve.points[curve.worst].sigma_T_deg));
          if (g == 0) row.push_back(celsius(ts.temperatures_c[curve.worst]));
          row_u.push_back(fixed(curve.points[curve.worst_pp].dT_pp_deg));
        }
        row.push_back(cell.temperatures_needed
                          ? std::to_string(*cell.temperatures_needed)
                          : "> " + std::to_string(ts.config.grid_counts.back()));
        t.row(std::move(row));
        u.row(std::move(row_u));
      }
    }
    write_table(out, md, t,
                "Table: worst toolface σ_T over " + celsius(ts.config.low_c) + "–" +
                    celsius(ts.config.high_c) + " °C, degrees" + suffix);
    write_table(out, md, u,
                "Table: worst noise-free dT p-p over " + celsius(ts.config.low_c) + "–" +
                    celsius(ts.config.high_c) + " °C, degrees" + suffix);
  }
}

void write_human(std::ostream& out, const DesignStudy& s, bool md) {
  const StudyConfig& c = s.config;
  const bool mc = s.monte_carlo.has_value();
  const std::vector<double>& sets = c.plan.set_inclinations_deg;

  if (md)
    out << "## balcal design: predicted attitude errors of calibration designs\n\n";
  else
    out << "balcal design: predicted attitude errors of calibration designs, degrees\n";
  const std::string bullet = md ? "- " : "";
  out << bullet << "Model: " << s.model_source << '\n'
      << bullet << "Sweep: toolface " << format_shortest(c.plan.toolface_start_deg) << "° to "
      << format_shortest(c.plan.toolface_stop_deg) << "° in "
      << format_shortest(c.plan.toolface_step_deg) << "° steps (" << s.layout.toolfaces_deg.size()
      << " points per set), " << c.plan.readings_per_position
      << " readings averaged per position\n";
  if (mc) {
    out << bullet << "Monte Carlo (MC): " << c.trials << " trials, seed " << c.seed << ", "
        << to_string(c.normals) << " normal deviates, " << to_string(c.trig) << " trigonometry"
        << "; MC figures are the mean over the trials ± its standard error (rms: sqrt of the mean "
           "square)\n";
  } else {
    out << bullet << "Monte Carlo: not run (0 trials)\n";
  }
  out << bullet
      << "Prediction (pred): exact deterministic error + first-order random error "
         "(error_model.hpp); "
         "the expected p-p is Monte Carlo only\n\n";

  for (std::size_t p = 0; p < s.layout.protocol_count; ++p) {
    const auto& ic = c.calibration_inclinations_deg[p];
    const std::string suffix = " — " + protocol_title(ic);

    TextTable t = design_table();
    t.column("method", true);
    t.column("I (°)");
    if (ic) t.column("Ic (°)");
    t.column("σ_T pred (°)");
    t.column("σ_T sys pred (°)");
    t.column("σ_T noise pred (°)");
    if (mc) {
      t.column("σ_T MC rms (°)");
      t.column("σ_T MC mean (°)");
      t.column("dT_p-p MC (°)");
    }
    t.column("dT_aver pred (°)");
    if (mc) t.column("dT_aver MC (°)");

    TextTable u = design_table();
    u.column("method", true);
    u.column("I (°)");
    if (ic) u.column("Ic (°)");
    u.column("σ_I pred (°)");
    if (mc) {
      u.column("σ_I MC rms (°)");
      u.column("dI_p-p MC (°)");
    }
    u.column("dI_aver pred (°)");
    if (mc) u.column("dI_aver MC (°)");

    std::vector<std::string> notes;
    for (std::size_t m = 0; m < s.layout.method_count; ++m) {
      for (std::size_t k = 0; k < s.layout.set_count; ++k) {
        const std::size_t i = s.layout.cell_index(p, m, k);
        const StudyCell& cell = s.layout.cells[i];
        const CellForecast& f = s.prediction.cells[i];
        std::vector<std::string> row{std::string(method_of(s, m)), inclination_text(sets[k])};
        std::vector<std::string> row_i = row;
        if (ic) {
          row.push_back(c.methods[m] == Method::TC
                            ? "—"
                            : inclination_text(calibration_inclination(s, cell)));
          row_i.push_back(row.back());
        }
        row.push_back(fixed(f.toolface.std_dev_deg));
        row.push_back(fixed(f.toolface.systematic_std_dev_deg));
        row.push_back(fixed(f.toolface.noise_std_dev_deg));
        row_i.push_back(fixed(f.inclination.std_dev_deg));
        if (mc) {
          const MonteCarloCell& r = s.monte_carlo->cells[i];
          row.push_back(with_se(r.sigma_T.rms, r.sigma_T.rms_se));
          row.push_back(with_se(r.sigma_T.mean, r.sigma_T.mean_se));
          row.push_back(with_se(r.dT_pp.mean, r.dT_pp.mean_se));
          row_i.push_back(with_se(r.sigma_I.rms, r.sigma_I.rms_se));
          row_i.push_back(with_se(r.dI_pp.mean, r.dI_pp.mean_se));
          if (r.failed_calibrations > 0) {
            notes.push_back(
                fmt::format("{} at I = {}°: {} of {} trials failed to calibrate and are left out",
                            method_of(s, m), inclination_text(sets[k]), r.failed_calibrations,
                            r.failed_calibrations + r.trials));
          }
        }
        row.push_back(fixed(f.toolface.systematic_mean_deg));
        row_i.push_back(fixed(f.inclination.systematic_mean_deg));
        if (mc) {
          const MonteCarloCell& r = s.monte_carlo->cells[i];
          row.push_back(with_se(r.dT_aver.mean, r.dT_aver.mean_se));
          row_i.push_back(with_se(r.dI_aver.mean, r.dI_aver.mean_se));
        }
        t.row(std::move(row));
        u.row(std::move(row_i));
      }
    }
    write_table(out, md, t, "Table: toolface error dT, degrees" + suffix);
    write_table(out, md, u, "Table: inclination error dI, degrees" + suffix);

    TextTable b = design_table();
    b.column("I (°)");
    if (mc) {
      b.column("smallest σ_T, MC", true);
      b.column("σ_T MC rms (°)");
    }
    b.column("smallest σ_T, pred", true);
    b.column("σ_T pred (°)");
    for (std::size_t k = 0; k < s.layout.set_count; ++k) {
      std::vector<std::string> row{inclination_text(sets[k])};
      if (mc) {
        const auto m = best_method(s, p, k, true);
        row.push_back(m ? std::string(method_of(s, *m)) : "—");
        row.push_back(m ? fixed(s.monte_carlo->cells[s.layout.cell_index(p, *m, k)].sigma_T.rms)
                        : "n/a");
      }
      const auto m = best_method(s, p, k, false);
      row.push_back(m ? std::string(method_of(s, *m)) : "—");
      row.push_back(
          m ? fixed(s.prediction.cells[s.layout.cell_index(p, *m, k)].toolface.std_dev_deg)
            : "n/a");
      b.row(std::move(row));
    }
    write_table(out, md, b, "Best design per inclination" + suffix);
    for (const std::string& n : notes) out << (md ? "- " : "  Note: ") << n << '\n';
    if (!notes.empty()) out << '\n';
  }

  TextTable d = design_table();
  d.column("method", true);
  d.column("Ic (°)");
  d.column("rule", true);
  d.column("positions");
  d.column("groups");
  d.column("|det W_g| (g³)");
  d.column("relative det S_g (—)");
  d.column("cond S_g (—)");
  d.column("cond (—)");
  for (std::size_t k = 0; k < s.layout.calibrations.size(); ++k) {
    const StudyCalibration& cal = s.layout.calibrations[k];
    const CalibrationGeometry& g = s.prediction.calibrations[k];
    d.row({std::string(method_name(cal.method)),
           cal.method == Method::TC ? "—" : inclination_text(cal.calibration_inclination_deg),
           rule_name(cal.design), std::to_string(cal.design.position_count),
           std::to_string(g.groups.size()), group_list(g.groups, &GroupGeometry::det_w),
           group_list(g.groups, &GroupGeometry::relative_det),
           group_list(g.groups, &GroupGeometry::condition), short_number(g.condition)});
  }
  write_table(
      out, md, d,
      "Designs: per triplet group g, |det W_g| of the ideal readings (g³), relative determinant "
      "|det S_g|/(‖s₁‖‖s₂‖‖s₃‖) and condition number of the noise-free readings; cond = worst "
      "group "
      "(LS: cond of the 3×N S)");
  if (s.temperature) write_temperature_human(out, s, md);
}

// --- CSV -----------------------------------------------------------------------------------------

/// With a temperature study: one row per (protocol, method, inclination, calibration over
/// temperature) instead (docs/temperature.md).
void write_temperature_csv(std::ostream& out, const DesignStudy& s) {
  const TemperatureStudy& ts = *s.temperature;
  const auto num = [](double v) { return format_shortest(v, ""); };
  out << "protocol,method,calibration_inclination_deg,inclination_deg,calibration_temperatures,"
         "calibration_temperatures_c,isothermal_sigma_T_deg,sigma_T_noise_deg,"
         "isothermal_dT_pp_deg,worst_sigma_T_deg,worst_sigma_T_systematic_deg,worst_at_c,"
         "midpoint_sigma_T_deg,midpoint_at_c,worst_dT_pp_deg,worst_dT_pp_at_c,"
         "within_tolerance,temperatures_needed\n";
  const std::vector<double>& sets = s.config.plan.set_inclinations_deg;
  for (std::size_t i = 0; i < s.layout.cells.size(); ++i) {
    const StudyCell& cell = s.layout.cells[i];
    const TemperatureCell& tc = ts.cells[i];
    const StudyCalibration& cal = s.layout.calibrations[cell.calibration];
    for (const TemperatureCurve& curve : tc.curves) {
      std::string grid;
      for (const double v : curve.grid_c) {
        if (!grid.empty()) grid += ';';
        grid += num(v);
      }
      const TemperaturePoint& w = curve.points[curve.worst];
      out << protocol_label(s.config.calibration_inclinations_deg[cell.protocol]) << ','
          << method_of(s, cell.method) << ',' << num(cal.calibration_inclination_deg) << ','
          << num(sets[cell.set]) << ',' << curve.grid_count << ',' << grid << ','
          << num(tc.isothermal.points[tc.isothermal.worst].sigma_T_deg) << ','
          << num(tc.noise_sigma_T_deg) << ','
          << num(tc.isothermal.points[tc.isothermal.worst_pp].dT_pp_deg) << ','
          << num(w.sigma_T_deg) << ',' << num(w.sigma_T_systematic_deg) << ','
          << num(ts.temperatures_c[curve.worst]) << ',';
      if (curve.worst_midpoint) {
        out << num(curve.points[*curve.worst_midpoint].sigma_T_deg) << ','
            << num(ts.temperatures_c[*curve.worst_midpoint]) << ',';
      } else {
        out << ",,";
      }
      const bool within = within_tolerance(curve, tc.isothermal, ts.config.tolerance);
      out << num(curve.points[curve.worst_pp].dT_pp_deg) << ','
          << num(ts.temperatures_c[curve.worst_pp]) << ',' << (within ? "yes" : "no") << ','
          << (tc.temperatures_needed ? std::to_string(*tc.temperatures_needed) : "") << '\n';
    }
  }
}

void write_csv(std::ostream& out, const DesignStudy& s) {
  if (s.temperature) {
    write_temperature_csv(out, s);
    return;
  }
  const auto num = [](double v) { return format_shortest(v, ""); };
  out << "protocol,method,calibration_inclination_deg,inclination_deg,toolface_points,"
         "sigma_T_pred_deg,sigma_T_pred_systematic_deg,sigma_T_pred_noise_deg,dT_aver_pred_deg,"
         "dT_aver_sigma_pred_deg,dT_pp_systematic_deg,"
         "sigma_I_pred_deg,sigma_I_pred_systematic_deg,sigma_I_pred_noise_deg,dI_aver_pred_deg,"
         "dI_aver_sigma_pred_deg,dI_pp_systematic_deg,"
         "trials,failed_calibrations,"
         "sigma_T_mc_rms_deg,sigma_T_mc_rms_se_deg,sigma_T_mc_mean_deg,sigma_T_mc_mean_se_deg,"
         "dT_pp_mc_mean_deg,dT_pp_mc_mean_se_deg,dT_aver_mc_mean_deg,dT_aver_mc_mean_se_deg,"
         "dT_aver_mc_std_dev_deg,dT_max_abs_mc_mean_deg,"
         "sigma_I_mc_rms_deg,sigma_I_mc_rms_se_deg,dI_pp_mc_mean_deg,dI_pp_mc_mean_se_deg,"
         "dI_aver_mc_mean_deg,dI_aver_mc_mean_se_deg,dI_aver_mc_std_dev_deg,"
         "groups,det_W_min_g3,relative_det_min,condition_max\n";
  const std::vector<double>& sets = s.config.plan.set_inclinations_deg;
  for (std::size_t i = 0; i < s.layout.cells.size(); ++i) {
    const StudyCell& cell = s.layout.cells[i];
    const CellForecast& f = s.prediction.cells[i];
    const CalibrationGeometry& g = s.prediction.calibrations[cell.calibration];
    const StudyCalibration& cal = s.layout.calibrations[cell.calibration];
    out << protocol_label(s.config.calibration_inclinations_deg[cell.protocol]) << ','
        << method_of(s, cell.method) << ',' << num(cal.calibration_inclination_deg) << ','
        << num(sets[cell.set]) << ',' << f.toolface.count << ',' << num(f.toolface.std_dev_deg)
        << ',' << num(f.toolface.systematic_std_dev_deg) << ',' << num(f.toolface.noise_std_dev_deg)
        << ',' << num(f.toolface.systematic_mean_deg) << ',' << num(f.toolface.mean_sigma_deg)
        << ',' << num(f.toolface.systematic_peak_to_peak_deg) << ','
        << num(f.inclination.std_dev_deg) << ',' << num(f.inclination.systematic_std_dev_deg) << ','
        << num(f.inclination.noise_std_dev_deg) << ',' << num(f.inclination.systematic_mean_deg)
        << ',' << num(f.inclination.mean_sigma_deg) << ','
        << num(f.inclination.systematic_peak_to_peak_deg) << ',';
    if (s.monte_carlo) {
      const MonteCarloCell& r = s.monte_carlo->cells[i];
      out << r.trials << ',' << r.failed_calibrations << ',' << num(r.sigma_T.rms) << ','
          << num(r.sigma_T.rms_se) << ',' << num(r.sigma_T.mean) << ',' << num(r.sigma_T.mean_se)
          << ',' << num(r.dT_pp.mean) << ',' << num(r.dT_pp.mean_se) << ',' << num(r.dT_aver.mean)
          << ',' << num(r.dT_aver.mean_se) << ',' << num(r.dT_aver.std_dev) << ','
          << num(r.dT_max_abs.mean) << ',' << num(r.sigma_I.rms) << ',' << num(r.sigma_I.rms_se)
          << ',' << num(r.dI_pp.mean) << ',' << num(r.dI_pp.mean_se) << ',' << num(r.dI_aver.mean)
          << ',' << num(r.dI_aver.mean_se) << ',' << num(r.dI_aver.std_dev) << ',';
    } else {
      out << "0,0,,,,,,,,,,,,,,,,,,";
    }
    out << g.groups.size() << ',' << num(group_min(g.groups, &GroupGeometry::det_w)) << ','
        << num(group_min(g.groups, &GroupGeometry::relative_det)) << ',' << num(g.condition)
        << '\n';
  }
}

// --- JSON ----------------------------------------------------------------------------------------

void series_json(JsonWriter& j, const balcal::SeriesPrediction<double>& f) {
  j.object({{"std_dev_deg", f.std_dev_deg},
            {"systematic_std_dev_deg", f.systematic_std_dev_deg},
            {"noise_std_dev_deg", f.noise_std_dev_deg},
            {"systematic_mean_deg", f.systematic_mean_deg},
            {"mean_sigma_deg", f.mean_sigma_deg},
            {"systematic_peak_to_peak_deg", f.systematic_peak_to_peak_deg},
            {"point_sigma_rms_deg", f.point_sigma_rms_deg}});
}

void statistic_json(JsonWriter& j, const TrialStatistic& t) {
  j.object({{"count", t.count},
            {"mean_deg", t.mean},
            {"mean_se_deg", t.mean_se},
            {"std_dev_deg", t.std_dev},
            {"rms_deg", t.rms},
            {"rms_se_deg", t.rms_se},
            {"min_deg", t.min},
            {"max_deg", t.max}});
}

/// The statistics of a Monte Carlo cell in the JSON report, in their order.
constexpr std::array<std::pair<std::string_view, TrialStatistic MonteCarloCell::*>, 7>
    monte_carlo_statistics{{{"sigma_T", &MonteCarloCell::sigma_T},
                            {"dT_pp", &MonteCarloCell::dT_pp},
                            {"dT_aver", &MonteCarloCell::dT_aver},
                            {"dT_max_abs", &MonteCarloCell::dT_max_abs},
                            {"sigma_I", &MonteCarloCell::sigma_I},
                            {"dI_pp", &MonteCarloCell::dI_pp},
                            {"dI_aver", &MonteCarloCell::dI_aver}}};

void temperature_json(JsonWriter& j, const DesignStudy& s) {
  const TemperatureStudy& ts = *s.temperature;
  const StudyConfig& c = s.config;
  j.begin_object();
  j.key("low_c").number(ts.config.low_c);
  j.key("high_c").number(ts.config.high_c);
  j.key("single_temperature_c").number(ts.single_c);
  j.key("step_c").number(ts.config.step_c);
  j.key("tolerance").number(ts.config.tolerance);
  j.key("polynomial_degree").integer(ts.config.polynomial_degree);
  j.key("grid_counts").begin_array(true);
  for (const int n : ts.config.grid_counts) j.integer(n);
  j.end_array();
  j.key("temperatures_c").numbers(ts.temperatures_c);
  j.key("cells").begin_array();
  for (std::size_t i = 0; i < s.layout.cells.size(); ++i) {
    const StudyCell& cell = s.layout.cells[i];
    const TemperatureCell& tc = ts.cells[i];
    j.begin_object();
    j.key("protocol").string(protocol_label(c.calibration_inclinations_deg[cell.protocol]));
    j.key("method").string(method_of(s, cell.method));
    j.key("inclination_deg").number(c.plan.set_inclinations_deg[cell.set]);
    j.key("calibration_inclination_deg").number(calibration_inclination(s, cell));
    j.key("sigma_T_noise_deg").number(tc.noise_sigma_T_deg);
    j.key("temperatures_needed");
    if (tc.temperatures_needed)
      j.integer(*tc.temperatures_needed);
    else
      j.null();
    j.key("curves").begin_array();
    std::vector<const TemperatureCurve*> curves{&tc.isothermal};
    for (const TemperatureCurve& curve : tc.curves) curves.push_back(&curve);
    for (const TemperatureCurve* c : curves) {
      const TemperatureCurve& curve = *c;
      j.begin_object();
      j.key("kind").string(curve.grid_count == 0   ? "isothermal"
                           : curve.grid_count == 1 ? "single"
                                                   : "table");
      j.key("calibration_temperatures").integer(curve.grid_count);
      j.key("calibration_temperatures_c").numbers(curve.grid_c);
      j.key("worst_sigma_T_deg").number(curve.points[curve.worst].sigma_T_deg);
      j.key("worst_at_c").number(ts.temperatures_c[curve.worst]);
      j.key("midpoint_sigma_T_deg");
      if (curve.worst_midpoint)
        j.number(curve.points[*curve.worst_midpoint].sigma_T_deg);
      else
        j.null();
      j.key("worst_dT_pp_deg").number(curve.points[curve.worst_pp].dT_pp_deg);
      j.key("within_tolerance")
          .boolean(within_tolerance(curve, tc.isothermal, ts.config.tolerance));
      const auto series = [&](const char* key, double TemperaturePoint::*field) {
        j.key(key).begin_array(true);
        for (const TemperaturePoint& p : curve.points) j.number(p.*field);
        j.end_array();
      };
      series("sigma_T_deg", &TemperaturePoint::sigma_T_deg);
      series("sigma_T_systematic_deg", &TemperaturePoint::sigma_T_systematic_deg);
      series("dT_pp_deg", &TemperaturePoint::dT_pp_deg);
      series("dT_aver_deg", &TemperaturePoint::dT_aver_deg);
      j.end_object();
    }
    j.end_array();
    j.end_object();
  }
  j.end_array();
  j.end_object();
}

void write_json(std::ostream& out, const DesignStudy& s) {
  const StudyConfig& c = s.config;
  JsonWriter j(out);
  j.begin_object();
  j.key("command").string("design");
  j.key("model_source").string(s.model_source);
  j.key("model").begin_object();
  const SimulationConfig model_config{c.model, c.plan, c.seed};
  for (const ParameterInfo& p : model_parameters()) {
    if (p.group == "Run" || p.group == "Plan") continue;
    j.key(p.key).string(parameter_value(model_config, p.key));
  }
  j.end_object();
  j.key("sweep").object({{"toolface_start_deg", c.plan.toolface_start_deg},
                         {"toolface_stop_deg", c.plan.toolface_stop_deg},
                         {"toolface_step_deg", c.plan.toolface_step_deg},
                         {"toolface_points", s.layout.toolfaces_deg.size()},
                         {"readings_per_position", c.plan.readings_per_position}});
  j.key("trials").integer(static_cast<long long>(s.monte_carlo ? c.trials : 0));
  j.key("seed").string(std::to_string(c.seed));
  j.key("normals").string(to_string(c.normals));
  j.key("trig").string(to_string(c.trig));
  j.key("methods").begin_array(true);
  for (const Method m : c.methods) j.string(method_name(m));
  j.end_array();
  j.key("protocols").begin_array(true);
  for (const auto& ic : c.calibration_inclinations_deg) j.string(protocol_label(ic));
  j.end_array();
  j.key("inclinations_deg").numbers(c.plan.set_inclinations_deg);

  j.key("results").begin_array();
  for (std::size_t i = 0; i < s.layout.cells.size(); ++i) {
    const StudyCell& cell = s.layout.cells[i];
    const CellForecast& f = s.prediction.cells[i];
    j.begin_object();
    j.key("protocol").string(protocol_label(c.calibration_inclinations_deg[cell.protocol]));
    j.key("method").string(method_of(s, cell.method));
    j.key("inclination_deg").number(c.plan.set_inclinations_deg[cell.set]);
    j.key("calibration_inclination_deg").number(calibration_inclination(s, cell));
    j.key("design").integer(static_cast<long long>(cell.calibration));
    j.key("toolface_points").integer(f.toolface.count);
    j.key("predicted").begin_object();
    j.key("toolface");
    series_json(j, f.toolface);
    j.key("inclination");
    series_json(j, f.inclination);
    j.end_object();
    j.key("monte_carlo");
    if (s.monte_carlo) {
      const MonteCarloCell& r = s.monte_carlo->cells[i];
      j.begin_object();
      j.key("trials").integer(static_cast<long long>(r.trials));
      j.key("failed_calibrations").integer(static_cast<long long>(r.failed_calibrations));
      for (const auto& [key, statistic] : monte_carlo_statistics) {
        j.key(key);
        statistic_json(j, r.*statistic);
      }
      j.end_object();
    } else {
      j.null();
    }
    j.end_object();
  }
  j.end_array();

  j.key("designs").begin_array();
  for (std::size_t k = 0; k < s.layout.calibrations.size(); ++k) {
    const StudyCalibration& cal = s.layout.calibrations[k];
    const CalibrationGeometry& g = s.prediction.calibrations[k];
    j.begin_object();
    j.key("method").string(method_name(cal.method));
    j.key("calibration_inclination_deg").number(cal.calibration_inclination_deg);
    j.key("rule").string(rule_name(cal.design));
    j.key("positions").integer(cal.design.position_count);
    j.key("condition").number(g.condition);
    j.key("groups").begin_array();
    for (const GroupGeometry& q : g.groups)
      j.object(
          {{"det_W_g3", q.det_w}, {"relative_det", q.relative_det}, {"condition", q.condition}});
    j.end_array();
    j.end_object();
  }
  j.end_array();
  if (s.temperature) {
    j.key("temperature");
    temperature_json(j, s);
  }
  j.end_object();
  out << '\n';
}

}  // namespace

void write_design_report(std::ostream& out, const DesignStudy& study, ReportFormat format) {
  switch (format) {
    case ReportFormat::text: write_human(out, study, false); return;
    case ReportFormat::md: write_human(out, study, true); return;
    case ReportFormat::csv: write_csv(out, study); return;
    case ReportFormat::json: write_json(out, study); return;
  }
}

}  // namespace balcal::app
