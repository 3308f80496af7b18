// libFuzzer target: the `balcal stats` pipeline on arbitrary bytes. The input is a turntable CSV
// file; it goes through read_turntable_csv, build_dataset, evaluate (every method, both
// calibration protocols), the stats report in every format and the calibration export of every
// method. Bad input must end in InputError and nothing else: any other exception, a crash, a
// sanitizer report, a leak, or "nan"/"inf" in a report is a finding (docs/reliability.md).

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>

#include "calibration/calibration_export.hpp"
#include "io/dataset.hpp"
#include "io/input_error.hpp"
#include "io/turntable_csv.hpp"
#include "report/report.hpp"
#include "study/evaluate.hpp"

namespace {

[[noreturn]] void finding(const char* what, std::string_view detail) {
  std::fprintf(stderr, "fuzz_csv: %s\n%.*s\n", what, static_cast<int>(detail.size()),
               detail.data());
  std::abort();
}

[[nodiscard]] bool is_word_char(char c) noexcept {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
}

/// True when `text` holds "nan" or "inf" as a word, in any case: a report must never print them
/// (docs/output.md). The CSV's own text (comments) is not copied into reports.
[[nodiscard]] bool has_non_finite_word(std::string_view text) noexcept {
  for (std::size_t i = 0; i + 3 <= text.size(); ++i) {
    if (i > 0 && is_word_char(text[i - 1])) continue;
    const std::string_view w = text.substr(i, 3);
    const bool nan = (w[0] | 0x20) == 'n' && (w[1] | 0x20) == 'a' && (w[2] | 0x20) == 'n';
    const bool inf = (w[0] | 0x20) == 'i' && (w[1] | 0x20) == 'n' && (w[2] | 0x20) == 'f';
    if (!nan && !inf) continue;
    if (i + 3 == text.size() || !is_word_char(text[i + 3])) return true;
  }
  return false;
}

void report_all_formats(const balcal::app::Evaluation& evaluation) {
  using balcal::app::ReportFormat;
  for (const ReportFormat f :
       {ReportFormat::text, ReportFormat::md, ReportFormat::csv, ReportFormat::json}) {
    std::ostringstream out;
    balcal::app::ReportOptions options;
    options.format = f;
    balcal::app::write_stats_report(out, evaluation, options);
    if (has_non_finite_word(out.str())) finding("non-finite number in a stats report", out.str());
  }
  using balcal::app::CalibrationFormat;
  for (const balcal::app::Method m : evaluation.methods) {
    const balcal::app::CalibrationExport cal = balcal::app::make_calibration_export(evaluation, m);
    for (const CalibrationFormat f :
         {CalibrationFormat::text, CalibrationFormat::json, CalibrationFormat::cpp}) {
      std::ostringstream out;
      balcal::app::write_calibration(out, cal, f);
      if (has_non_finite_word(out.str()))
        finding("non-finite number in a calibration export", out.str());
    }
  }
}

void run(const std::string& text) {
  std::istringstream in(text);
  balcal::app::TurntableData data = balcal::app::read_turntable_csv(in, "fuzz.csv");
  const std::size_t positions = data.positions.size();
  balcal::app::DatasetOptions dataset_options;
  dataset_options.print_warnings = false;
  const balcal::app::Dataset dataset = balcal::app::build_dataset(std::move(data), dataset_options);
  if (dataset.warnings.size() > positions) finding("more warnings than positions", "");

  balcal::app::EvaluationOptions options;
  options.methods = balcal::app::all_methods();
  // The paper's protocol (each set calibrates itself), then every set from the first one.
  const balcal::app::Evaluation per_set = balcal::app::evaluate(dataset, options);
  report_all_formats(per_set);
  if (!dataset.sets.empty()) {
    options.cal_inclination_deg = dataset.sets.front().inclination_deg;
    report_all_formats(balcal::app::evaluate(dataset, options));
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    run(text);
  } catch (const balcal::app::InputError&) {
    // Bad input, reported as such: fine.
  }
  return 0;
}
