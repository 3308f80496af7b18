/// \file apply.cpp
/// `balcal apply`: block-wise reader of survey logs, the batch solve and the output CSV
/// (docs/apply.md).

#include "apply.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <istream>
#include <iterator>
#include <limits>
#include <memory>
#include <optional>
#include <ostream>
#include <string_view>
#include <thread>

#include <fmt/format.h>

#include "balcal/batch.hpp"
#include "csv_fields.hpp"
#include "input_error.hpp"

namespace balcal::app {
namespace {

constexpr std::array<std::string_view, 3> kRequired{"ax", "ay", "az"};

// The field rules of the turntable reader (docs/csv.md).
using csv::parse_number;
using csv::quote;
using csv::split;

/// One block of rows: readings and, per row, the kept fields joined as "k1,k2,...,".
struct Block {
  std::vector<double> ax, ay, az;
  std::string kept;
  std::vector<std::size_t> kept_end;  ///< end offset of each row's kept text in `kept`

  void clear() {
    ax.clear();
    ay.clear();
    az.clear();
    kept.clear();
    kept_end.clear();
  }
  [[nodiscard]] std::size_t size() const noexcept { return ax.size(); }
};

/// Streams a log: the header on construction, then blocks of rows. Throws InputError.
class LogReader {
 public:
  LogReader(std::istream& in, const std::string& source, const std::vector<std::string>& keep)
      : in_(in), source_(source) {
    if (!next_content_line())
      throw InputError(source_, 0, "",
                       "no header row (the file is empty or holds only comments and blank lines)");
    header_line_ = line_no_;
    split(line_, fields_);
    names_.assign(fields_.begin(), fields_.end());
    map_header(keep);
  }

  /// Appends up to `max_rows` rows to `b` (cleared first), fewer once their kept text passes
  /// max_block_kept_bytes (wide kept columns must not grow a block without bound); returns false
  /// at the end of the file.
  bool read_block(Block& b, std::size_t max_rows) {
    b.clear();
    while (b.size() < max_rows && b.kept.size() < max_block_kept_bytes && next_content_line())
      parse_row(b);
    if (b.size() == 0 && rows_ == 0)
      throw InputError(source_, header_line_, "",
                       "no data rows (the header is the last line that is not a comment or blank)");
    return b.size() > 0;
  }

  [[nodiscard]] std::size_t rows() const noexcept { return rows_; }

 private:
  /// Advances to the next line that is neither blank nor a comment; false at the end.
  bool next_content_line() {
    while (std::getline(in_, raw_)) {
      ++line_no_;
      const csv::Line classified = csv::classify_line(raw_, line_no_, source_);
      if (classified.kind != csv::Line::Kind::content) continue;
      line_ = classified.text;
      return true;
    }
    if (in_.bad())
      throw InputError(source_, 0, "", "read error after line " + std::to_string(line_no_));
    return false;
  }

  [[nodiscard]] std::string header_list() const {
    std::string s;
    for (std::size_t i = 0; i < names_.size(); ++i) s += (i ? ", " : "") + quote(names_[i]);
    return s;
  }

  [[nodiscard]] std::size_t find_unique(const std::string& name) const {
    constexpr auto kNone = static_cast<std::size_t>(-1);
    std::size_t found = kNone;
    for (std::size_t i = 0; i < names_.size(); ++i) {
      if (names_[i] != name) continue;
      if (found != kNone)
        throw InputError(source_, header_line_, name,
                         "duplicated column (fields " + std::to_string(found + 1) + " and " +
                             std::to_string(i + 1) + " of the header)");
      found = i;
    }
    return found;
  }

  void map_header(const std::vector<std::string>& keep) {
    constexpr auto kNone = static_cast<std::size_t>(-1);
    for (std::size_t r = 0; r < kRequired.size(); ++r) {
      const std::string name(kRequired[r]);
      required_[r] = find_unique(name);
      if (required_[r] != kNone) continue;
      bool numeric = true;
      for (const auto f : fields_) {
        double v = 0;
        if (parse_number(f, v) != csv::NumberStatus::ok) numeric = false;
      }
      if (numeric)
        throw InputError(source_, header_line_, "",
                         "no header row: the first line that is not a comment or blank holds "
                         "numbers; it must name the columns ax, ay, az");
      std::string message =
          "missing required column (required: ax, ay, az; the header has " + header_list() + ")";
      if (names_.size() == 1 &&
          (names_[0].find(';') != std::string::npos || names_[0].find('\t') != std::string::npos))
        message += "; the field separator must be a comma, not a semicolon or tab";
      throw InputError(source_, header_line_, name, message);
    }
    for (const std::string& k : keep) {
      const std::size_t i = find_unique(k);
      if (i == kNone)
        throw InputError(source_, header_line_, k,
                         "--keep names a column the header does not have (the header has " +
                             header_list() + ")");
      keep_.push_back(i);
    }
  }

  void parse_row(Block& b) {
    split(line_, fields_);
    if (fields_.size() != names_.size()) {
      const std::string column = fields_.size() < names_.size() ? names_[fields_.size()] : "";
      throw InputError(source_, line_no_, column,
                       std::string(fields_.size() < names_.size() ? "too few" : "too many") +
                           " fields: expected " + std::to_string(names_.size()) +
                           " (as in the header), found " + std::to_string(fields_.size()));
    }
    // Required fields in file order, so the first bad one of the row is reported.
    std::array<double, 3> v{};
    std::array<std::size_t, 3> order{0, 1, 2};
    std::sort(order.begin(), order.end(),
              [this](std::size_t a, std::size_t c) { return required_[a] < required_[c]; });
    for (const std::size_t r : order) {
      const std::string_view f = fields_[required_[r]];
      const auto fail = [&](const std::string& message) {
        throw InputError(source_, line_no_, std::string(kRequired[r]),
                         "field " + std::to_string(required_[r] + 1) + ": " + message);
      };
      if (const std::string error = csv::number_error(parse_number(f, v[r]), f); !error.empty())
        fail(error);
    }
    b.ax.push_back(v[0]);
    b.ay.push_back(v[1]);
    b.az.push_back(v[2]);
    for (const std::size_t k : keep_) {
      b.kept.append(fields_[k]);
      b.kept.push_back(',');
    }
    b.kept_end.push_back(b.kept.size());
    ++rows_;
  }

  std::istream& in_;
  const std::string& source_;
  std::string raw_;
  std::string_view line_;
  std::vector<std::string_view> fields_;
  std::vector<std::string> names_;
  std::array<std::size_t, 3> required_{};
  std::vector<std::size_t> keep_;
  long line_no_ = 0;
  long header_line_ = 0;
  std::size_t rows_ = 0;
};

[[nodiscard]] unsigned thread_count(unsigned requested) noexcept {
  if (requested != 0) return requested;
  const unsigned hw = std::thread::hardware_concurrency();
  return hw == 0 ? 1 : hw;
}

/// A finite reading in Scalar: beyond float's range it becomes ±∞ (reported non_finite_input)
/// instead of an out-of-range conversion, which is undefined behaviour.
template <class Scalar>
[[nodiscard]] Scalar to_scalar(double v) noexcept {
  constexpr double max = static_cast<double>(std::numeric_limits<Scalar>::max());
  constexpr Scalar inf = std::numeric_limits<Scalar>::infinity();
  if (std::abs(v) > max) return v > 0 ? inf : -inf;
  return static_cast<Scalar>(v);
}

/// Solves one block in Scalar through `c`, or through `table` per row when it is given, and
/// appends its output rows to `text`.
template <class Scalar>
void solve_and_format(const Block& b, const balcal::Correction<Scalar>& c,
                      const balcal::CorrectionTable<Scalar, max_calibration_sets>* table,
                      const BatchSolver& solver, const balcal::ParallelOptions& parallel,
                      std::vector<Scalar>& work, std::vector<balcal::AttitudeStatus>& status,
                      std::string& text, TableRowCounts& counts) {
  const std::size_t n = b.size();
  work.resize(5 * n);
  status.resize(n);
  Scalar* const x = work.data();
  Scalar* const y = x + n;
  Scalar* const z = y + n;
  Scalar* const inc = z + n;
  Scalar* const tf = inc + n;
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = to_scalar<Scalar>(b.ax[i]);
    y[i] = to_scalar<Scalar>(b.ay[i]);
    z[i] = to_scalar<Scalar>(b.az[i]);
  }
  if (table != nullptr) {
    for (std::size_t i = 0; i < n; ++i) {
      const balcal::TableAttitude<Scalar> a =
          balcal::solve(*table, balcal::Vector3<Scalar>(x[i], y[i], z[i]));
      inc[i] = a.inclination_deg;
      tf[i] = a.toolface_deg;
      status[i] = a.status;
      if (!a.inclination_valid()) continue;
      counts.below += a.range == balcal::TableRange::clamped_below ? 1 : 0;
      counts.above += a.range == balcal::TableRange::clamped_above ? 1 : 0;
      counts.not_converged += a.converged ? 0 : 1;
    }
  } else {
    (void)solver.solve_parallel<Scalar>(
        parallel, c, balcal::VectorColumns<Scalar>{{x, n}, {y, n}, {z, n}},
        balcal::AttitudeColumns<Scalar>{{inc, n}, {tf, n}, {status.data(), n}});
  }
  // max_digits10: 17 for double, 9 for float (reads back to the same value).
  constexpr int digits = std::numeric_limits<Scalar>::max_digits10;
  auto it = std::back_inserter(text);
  std::size_t begin = 0;
  for (std::size_t i = 0; i < n; ++i) {
    text.append(b.kept, begin, b.kept_end[i] - begin);
    begin = b.kept_end[i];
    const balcal::AttitudeStatus s = status[i];
    // Angles that mean nothing are empty fields, never "nan" or a placeholder 0.
    const bool inc_valid =
        s == balcal::AttitudeStatus::ok || s == balcal::AttitudeStatus::toolface_undefined;
    if (inc_valid) fmt::format_to(it, "{:.{}g}", inc[i], digits);
    text.push_back(',');
    if (s == balcal::AttitudeStatus::ok) fmt::format_to(it, "{:.{}g}", tf[i], digits);
    text.push_back(',');
    text.append(status_name(s));
    text.push_back('\n');
  }
}

}  // namespace

const char* status_name(balcal::AttitudeStatus s) noexcept {
  switch (s) {
    case balcal::AttitudeStatus::ok: return "ok";
    case balcal::AttitudeStatus::toolface_undefined: return "toolface_undefined";
    case balcal::AttitudeStatus::zero_vector: return "zero_vector";
    case balcal::AttitudeStatus::non_finite_input: return "non_finite_input";
  }
  return "unknown";
}

std::size_t validate_log(std::istream& in, const std::string& source, const ApplyOptions& options) {
  LogReader reader(in, source, options.keep);
  Block block;
  while (reader.read_block(block, options.block_rows)) {
  }
  return reader.rows();
}

std::size_t apply_log(std::istream& in, const std::string& source,
                      const balcal::Correction<double>& correction, const ApplyOptions& options,
                      std::ostream& out, const AppCorrectionTable* table, TableRowCounts* counts) {
  LogReader reader(in, source, options.keep);
  const balcal::ParallelOptions parallel{thread_count(options.threads)};
  const BatchSolver& solver = options.solver != nullptr ? *options.solver : widest_batch_solver();
  std::optional<balcal::Correction<float>> correction_f;
  std::unique_ptr<balcal::CorrectionTable<float, max_calibration_sets>> table_f;
  if (options.scalar == ApplyScalar::f32) {
    correction_f = to_float_correction(correction);
    if (table != nullptr) {
      table_f = std::make_unique<balcal::CorrectionTable<float, max_calibration_sets>>();
      for (int k = 0; k < table->size(); ++k) {
        (void)table_f->add(static_cast<float>(table->inclination_deg(k)),
                           to_float_correction(table->correction(k)));
      }
    }
  }

  std::string text;
  for (const std::string& k : options.keep) text.append(k).push_back(',');
  text.append("inclination_deg,toolface_deg,status\n");
  out << text;

  Block block;
  std::vector<double> work_d;
  std::vector<float> work_f;
  std::vector<balcal::AttitudeStatus> status;
  TableRowCounts row_counts;
  while (reader.read_block(block, options.block_rows == 0 ? 1 : options.block_rows)) {
    text.clear();
    if (correction_f) {
      solve_and_format(block, *correction_f, table_f.get(), solver, parallel, work_f, status, text,
                       row_counts);
    } else {
      solve_and_format(block, correction, table, solver, parallel, work_d, status, text,
                       row_counts);
    }
    out << text;
  }
  if (counts != nullptr) *counts = row_counts;
  return reader.rows();
}

balcal::Correction<float> to_float_correction(const balcal::Correction<double>& c) {
  // W = identity exactly (gravity at I = 90°, T = 0° and 90°, and I = 0° is exact), so
  // calibrating in float from S = C⁻¹ gives back C, rounded to float.
  balcal::Design<float> design;
  design.name = "float copy";
  design.rule = c.rule();
  design.sector_origin_deg = static_cast<float>(c.sector_origin_deg());
  std::array<balcal::Vector3<float>, balcal::max_design_positions> readings{};
  const auto add_group = [&](const balcal::Matrix3<double>& m) {
    const balcal::Matrix3<double> s = m.inverse();
    const int first = design.position_count;
    constexpr std::array<balcal::Position<float>, 3> axes{{{90, 0}, {90, 90}, {0, 0}}};
    for (int k = 0; k < 3; ++k) {
      design.positions[static_cast<std::size_t>(first + k)] = axes[static_cast<std::size_t>(k)];
      readings[static_cast<std::size_t>(first + k)] = s.col(k).cast<float>();
    }
    design.position_count += 3;
    if (design.rule != balcal::CombineRule::least_squares)
      design.groups[static_cast<std::size_t>(design.group_count++)] = {first, first + 1, first + 2};
  };
  if (c.rule() == balcal::CombineRule::sector) {
    for (int g = 0; g < c.group_count(); ++g) add_group(c.group_matrix(g));
  } else {
    // Mean and least squares apply matrix() only.
    add_group(c.matrix());
  }
  const auto result = balcal::calibrate<float>(
      design, std::span<const balcal::Vector3<float>>(
                  readings.data(), static_cast<std::size_t>(design.position_count)));
  if (!result.ok())
    throw InputError("--scalar float", 0, "",
                     std::string("the correction cannot be represented in float: ") +
                         balcal::to_string(result.status));
  return *result.correction;
}

}  // namespace balcal::app
