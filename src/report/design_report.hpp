#pragma once
/// \file design_report.hpp
/// `balcal design` (docs/design.md): a design study — the analytic prediction and the Monte
/// Carlo estimate of σ_T, dT p-p, σ_I and the means, per calibration protocol, method and
/// inclination, with each design's triplet determinants and condition numbers — and its reports
/// (text, md, csv, json). The options are parsed in apps/cmd_design.cpp.

#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "report/report.hpp"
#include "study/design_prediction.hpp"
#include "study/design_temperature.hpp"
#include "study/monte_carlo.hpp"

namespace balcal::app {

/// Everything `balcal design` prints.
struct DesignStudy {
  StudyConfig config;
  std::string model_source;  ///< the --model file, or "default model (docs/simulator.md)"
  StudyLayout layout;
  StudyPrediction prediction;
  std::optional<MonteCarloResult> monte_carlo;  ///< when config.trials > 0
  /// With --temperature-range: σ_T and dT p-p over temperature (design_temperature.hpp).
  std::optional<TemperatureStudy> temperature;
};

/// Validates `config`, builds the layout, predicts, and runs the Monte Carlo trials when
/// config.trials > 0; with `temperature`, also the temperature study (checked before the Monte
/// Carlo runs). Throws InputError.
[[nodiscard]] DesignStudy run_design_study(
    const StudyConfig& config, std::string model_source,
    const std::optional<TemperatureStudyConfig>& temperature = std::nullopt);

/// The method with the smallest σ_T at (protocol, set): by the Monte Carlo RMS σ_T when the
/// study has trials, else by the prediction; index into config.methods. Methods whose figure is
/// not finite are skipped; nullopt when none is.
[[nodiscard]] std::optional<std::size_t> best_method(const DesignStudy& study, std::size_t protocol,
                                                     std::size_t set, bool monte_carlo);

/// Writes the report (docs/design.md describes every column). Deterministic: no timing, no
/// thread count — the same bytes for any --threads.
void write_design_report(std::ostream& out, const DesignStudy& study, ReportFormat format);

}  // namespace balcal::app
