/// \file apply.cpp
/// `balcal apply`: the survey-log reader, the batch solve and the output CSV, in pieces of the
/// log parsed, solved and formatted in parallel (csv_pieces.hpp; docs/apply.md).

#include "calibration/apply.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <exception>
#include <istream>
#include <limits>
#include <memory>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string_view>
#include <type_traits>

#include "balcal/batch.hpp"
#include "io/csv_fields.hpp"
#include "io/csv_pieces.hpp"
#include "io/input_error.hpp"
#include "io/shortest_text.hpp"

namespace balcal::app {
namespace {

constexpr std::array<std::string_view, 3> kRequired{"ax", "ay", "az"};

// The field rules of the turntable reader (docs/csv.md).
using csv::parse_number;
using csv::quote;
using csv::split;

/// Where the log's columns are: the header's fields, ax/ay/az and the --keep columns.
struct Layout {
  std::vector<std::string> names;             ///< the header's fields, trimmed
  std::array<std::size_t, 3> required{};      ///< field index of ax, ay, az
  std::array<std::size_t, 3> order{0, 1, 2};  ///< ax, ay, az (indices into required) in file order
  std::vector<std::size_t> keep;  ///< field index of each --keep column, in --keep order
  /// Field index of the optional temperature_c column (checked in every row, docs/csv.md);
  /// npos without it.
  std::size_t temperature = std::string::npos;
};

/// Reads the header (the first line that is not a comment or blank) with std::getline, leaving
/// `in` at the first data line. Throws InputError.
class LogHeader {
 public:
  LogHeader(std::istream& in, const std::string& source, const std::vector<std::string>& keep)
      : source_(source) {
    std::string raw;
    for (;;) {
      if (!std::getline(in, raw)) {
        if (in.bad())
          throw InputError(source_, 0, "", "read error after line " + std::to_string(line_));
        throw InputError(
            source_, 0, "",
            "no header row (the file is empty or holds only comments and blank lines)");
      }
      ++line_;
      const csv::Line classified = csv::classify_line(raw, line_, source_);
      if (classified.kind != csv::Line::Kind::content) continue;
      std::vector<std::string_view> fields;
      split(classified.text, fields);
      layout_.names.assign(fields.begin(), fields.end());
      map_header(fields, keep);
      return;
    }
  }

  [[nodiscard]] const Layout& layout() const noexcept { return layout_; }
  /// 1-based line of the header: the lines before the first data line.
  [[nodiscard]] long line() const noexcept { return line_; }

 private:
  [[nodiscard]] std::string header_list() const {
    std::string s;
    for (std::size_t i = 0; i < layout_.names.size(); ++i)
      s += (i ? ", " : "") + quote(layout_.names[i]);
    return s;
  }

  [[nodiscard]] std::size_t find_unique(const std::string& name) const {
    constexpr auto kNone = static_cast<std::size_t>(-1);
    std::size_t found = kNone;
    for (std::size_t i = 0; i < layout_.names.size(); ++i) {
      if (layout_.names[i] != name) continue;
      if (found != kNone)
        throw InputError(source_, line_, name,
                         "duplicated column (fields " + std::to_string(found + 1) + " and " +
                             std::to_string(i + 1) + " of the header)");
      found = i;
    }
    return found;
  }

  void map_header(const std::vector<std::string_view>& fields,
                  const std::vector<std::string>& keep) {
    constexpr auto kNone = static_cast<std::size_t>(-1);
    const std::vector<std::string>& names = layout_.names;
    for (std::size_t r = 0; r < kRequired.size(); ++r) {
      const std::string name(kRequired[r]);
      layout_.required[r] = find_unique(name);
      if (layout_.required[r] != kNone) continue;
      bool numeric = true;
      for (const auto f : fields) {
        double v = 0;
        if (parse_number(f, v) != csv::NumberStatus::ok) numeric = false;
      }
      if (numeric)
        throw InputError(source_, line_, "",
                         "no header row: the first line that is not a comment or blank holds "
                         "numbers; it must name the columns ax, ay, az");
      std::string message =
          "missing required column (required: ax, ay, az; the header has " + header_list() + ")";
      if (names.size() == 1 &&
          (names[0].find(';') != std::string::npos || names[0].find('\t') != std::string::npos))
        message += "; the field separator must be a comma, not a semicolon or tab";
      throw InputError(source_, line_, name, message);
    }
    std::sort(layout_.order.begin(), layout_.order.end(), [this](std::size_t a, std::size_t c) {
      return layout_.required[a] < layout_.required[c];
    });
    layout_.temperature = find_unique(std::string(csv::temperature_column));
    for (const std::string& k : keep) {
      const std::size_t i = find_unique(k);
      if (i == kNone)
        throw InputError(source_, line_, k,
                         "`keep` names a column the header does not have (the header has " +
                             header_list() + ")");
      layout_.keep.push_back(i);
    }
  }

  const std::string& source_;
  Layout layout_;
  long line_ = 0;
};

/// The most fields a row may have for the one-pass parse (csv::parse_plain_fields).
constexpr std::size_t kPlainFields = 8;

/// A row's ax, ay, az `v` and temperature `temperature_c` from its fields `all`, parsed in one
/// pass; false when the temperature fails its range check (then the caller parses the row field
/// by field, which words the error).
[[nodiscard]] bool plain_row_values(const std::array<double, kPlainFields>& all,
                                    const Layout& layout, std::array<double, 3>& v,
                                    double& temperature_c) noexcept {
  temperature_c = layout.temperature == std::string::npos ? std::numeric_limits<double>::quiet_NaN()
                                                          : all[layout.temperature];
  if (temperature_c < csv::min_temperature_c || temperature_c > csv::max_temperature_c)
    return false;
  for (std::size_t r = 0; r < 3; ++r) v[r] = all[layout.required[r]];
  return true;
}

/// Parses one data line (a content line after the header): ax, ay, az into `v`, the --keep
/// fields appended to `kept` (views into `line`). Throws InputError naming line `line_no`.
void parse_row(std::string_view line, long line_no, const Layout& layout, const std::string& source,
               std::vector<std::string_view>& fields, std::array<double, 3>& v,
               std::vector<std::string_view>& kept, double& temperature_c) {
  const std::vector<std::string>& names = layout.names;
  // The usual row, numbers only and nothing kept: one pass (the general path below words errors).
  if (std::array<double, kPlainFields> all;
      layout.keep.empty() && names.size() <= all.size() &&
      csv::parse_plain_fields(line, std::span(all.data(), names.size())) &&
      plain_row_values(all, layout, v, temperature_c))
    return;
  split(line, fields);
  if (fields.size() != names.size()) {
    const std::string column = fields.size() < names.size() ? names[fields.size()] : "";
    throw InputError(source, line_no, column,
                     std::string(fields.size() < names.size() ? "too few" : "too many") +
                         " fields: expected " + std::to_string(names.size()) +
                         " (as in the header), found " + std::to_string(fields.size()));
  }
  // Required fields (and temperature_c) in file order, so the first bad one of the row is
  // reported.
  bool temperature_checked = layout.temperature == std::string::npos;
  temperature_c = std::numeric_limits<double>::quiet_NaN();
  const auto check_temperature = [&] {
    temperature_checked = true;
    if (std::string e = csv::temperature_error(fields[layout.temperature], temperature_c);
        !e.empty())
      throw InputError(source, line_no, std::string(csv::temperature_column),
                       "field " + std::to_string(layout.temperature + 1) + ": " + e);
  };
  for (const std::size_t r : layout.order) {
    if (!temperature_checked && layout.temperature < layout.required[r]) check_temperature();
    const std::string_view f = fields[layout.required[r]];
    const csv::NumberStatus status = parse_number(f, v[r]);
    if (status == csv::NumberStatus::ok) continue;
    throw InputError(
        source, line_no, std::string(kRequired[r]),
        "field " + std::to_string(layout.required[r] + 1) + ": " + csv::number_error(status, f));
  }
  if (!temperature_checked) check_temperature();
  for (const std::size_t k : layout.keep) kept.push_back(fields[k]);
}

/// A growing byte buffer written through raw pointers (no back-insert iterator, no zero fill).
class TextBuffer {
 public:
  /// Where to write up to `n` more bytes; commit() then says where the writing ended.
  [[nodiscard]] char* room(std::size_t n) {
    if (size_ + n > capacity_) {
      const std::size_t capacity = std::max(size_ + n, 2 * capacity_);
      auto grown = std::make_unique_for_overwrite<char[]>(capacity);
      if (size_ > 0) std::memcpy(grown.get(), data_.get(), size_);
      data_ = std::move(grown);
      capacity_ = capacity;
    }
    return data_.get() + size_;
  }
  void commit(const char* end) noexcept { size_ = static_cast<std::size_t>(end - data_.get()); }
  void clear() noexcept { size_ = 0; }
  [[nodiscard]] std::string_view view() const noexcept { return {data_.get(), size_}; }

 private:
  std::unique_ptr<char[]> data_;
  std::size_t size_ = 0;
  std::size_t capacity_ = 0;
};

/// A finite reading in Scalar: beyond float's range it becomes ±∞ (reported non_finite_input)
/// instead of an out-of-range conversion, which is undefined behaviour.
template <class Scalar>
[[nodiscard]] Scalar to_scalar(double v) noexcept {
  constexpr double max = static_cast<double>(std::numeric_limits<Scalar>::max());
  constexpr Scalar inf = std::numeric_limits<Scalar>::infinity();
  if (std::abs(v) > max) return v > 0 ? inf : -inf;
  return static_cast<Scalar>(v);
}

/// What a piece's thread keeps between pieces: the rows of one solve and their results.
template <class Scalar>
struct alignas(64) Workspace {  // one cache line apart: each is written by its own thread
  std::vector<std::string_view> fields;
  std::vector<std::string_view> kept;  ///< the --keep fields of the rows, row after row
  std::vector<Scalar> x, y, z, inc, tf;
  std::vector<Scalar> t;  ///< the rows' temperatures, °C (through a temperature table only)
  std::vector<balcal::AttitudeStatus> status;
};

/// One piece's results, taken in file order by the calling thread.
struct alignas(64) PieceResult {  // one cache line apart: written by different threads
  long lines = 0;                 ///< lines of the piece (all kinds)
  std::size_t rows = 0;           ///< data rows
  long bad_line = -1;             ///< 0-based line of the piece that failed to parse; −1: none
  std::string_view bad_text;      ///< that line
  std::exception_ptr error;       ///< what parsing it threw
  TextBuffer text;                ///< the output rows
  TableRowCounts table_rows;      ///< rows solved outside the table or not converged
};

/// What the pieces share: the header's layout, the solver and the correction (null: only
/// validate), or the table that replaces the correction when it is given.
template <class Scalar>
struct Job {
  const std::string& source;
  const Layout& layout;
  const BatchSolver& solver;
  const balcal::Correction<Scalar>* correction;
  std::size_t batch_rows;
  const balcal::CorrectionTable<Scalar, max_calibration_sets>* table = nullptr;
  const balcal::TemperatureTable<Scalar, max_calibration_temperatures, max_calibration_sets>*
      temperature_table = nullptr;
  /// The temperature of every row (--temperature), °C; NaN: each row's temperature_c.
  double temperature_c = std::numeric_limits<double>::quiet_NaN();
};

/// Stores attitude `a` of row `i` in `w` and counts it when it is valid: outside the table's
/// inclinations, not converged, and (through a temperature table) outside its temperatures.
template <class Scalar, class Attitude>
void store_table_row(const Attitude& a, std::size_t i, Workspace<Scalar>& w,
                     TableRowCounts& counts) {
  w.inc[i] = a.inclination_deg;
  w.tf[i] = a.toolface_deg;
  w.status[i] = a.status;
  if (!a.inclination_valid()) return;
  counts.below += a.range == balcal::TableRange::clamped_below ? 1 : 0;
  counts.above += a.range == balcal::TableRange::clamped_above ? 1 : 0;
  counts.not_converged += a.converged ? 0 : 1;
  if constexpr (std::is_same_v<Attitude, balcal::TemperatureTableAttitude<Scalar>>) {
    counts.temperature_below +=
        a.temperature_range == balcal::TemperatureRange::clamped_below ? 1 : 0;
    counts.temperature_above +=
        a.temperature_range == balcal::TemperatureRange::clamped_above ? 1 : 0;
  }
}

/// The rows of `w` through the table, each solved by balcal::solve(table, M).
template <class Scalar>
void solve_with_table(const balcal::CorrectionTable<Scalar, max_calibration_sets>& table,
                      Workspace<Scalar>& w, TableRowCounts& counts) {
  for (std::size_t i = 0; i < w.x.size(); ++i)
    store_table_row(balcal::solve(table, balcal::Vector3<Scalar>(w.x[i], w.y[i], w.z[i])), i, w,
                    counts);
}

/// The rows of `w` through the temperature table, each solved by balcal::solve(table, M, t) at
/// its temperature.
template <class Scalar>
void solve_with_temperature_table(
    const balcal::TemperatureTable<Scalar, max_calibration_temperatures, max_calibration_sets>&
        table,
    Workspace<Scalar>& w, TableRowCounts& counts) {
  for (std::size_t i = 0; i < w.x.size(); ++i)
    store_table_row(balcal::solve(table, balcal::Vector3<Scalar>(w.x[i], w.y[i], w.z[i]), w.t[i]),
                    i, w, counts);
}

/// Solves the rows gathered in `w` and appends their output lines to `text`; empties `w`.
template <class Scalar>
void solve_and_format(const Job<Scalar>& job, Workspace<Scalar>& w, TextBuffer& text,
                      TableRowCounts& table_rows) {
  const std::size_t n = w.x.size();
  if (n == 0) return;
  w.inc.resize(n);
  w.tf.resize(n);
  w.status.resize(n);
  if (job.temperature_table != nullptr) {
    solve_with_temperature_table(*job.temperature_table, w, table_rows);
  } else if (job.table != nullptr) {
    solve_with_table(*job.table, w, table_rows);
  } else {
    (void)job.solver.solve(
        *job.correction,
        balcal::VectorColumns<Scalar>{{w.x.data(), n}, {w.y.data(), n}, {w.z.data(), n}},
        balcal::AttitudeColumns<Scalar>{{w.inc.data(), n}, {w.tf.data(), n}, {w.status.data(), n}});
  }
  const std::size_t keep = job.layout.keep.size();
  std::size_t bound = 0;
  for (const std::string_view k : w.kept) bound += k.size() + 1;
  bound += n * (2 * max_shortest_chars + 2 + std::string_view("toolface_undefined\n").size());
  char* p = text.room(bound);
  const std::string_view* kept = w.kept.data();
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t k = 0; k < keep; ++k, ++kept) {
      std::memcpy(p, kept->data(), kept->size());
      p += kept->size();
      *p++ = ',';
    }
    const balcal::AttitudeStatus s = w.status[i];
    // Angles that mean nothing are empty fields, never "nan" or a placeholder 0.
    if (s == balcal::AttitudeStatus::ok || s == balcal::AttitudeStatus::toolface_undefined)
      p = write_shortest(p, w.inc[i]);
    *p++ = ',';
    if (s == balcal::AttitudeStatus::ok) p = write_shortest(p, w.tf[i]);
    *p++ = ',';
    const std::string_view name = status_name(s);
    std::memcpy(p, name.data(), name.size());
    p += name.size();
    *p++ = '\n';
  }
  text.commit(p);
  w.x.clear();
  w.y.clear();
  w.z.clear();
  w.t.clear();
  w.kept.clear();
}

/// Parses, solves and formats one piece. A line that fails to parse stops the piece: the line
/// and the exception are kept for the calling thread, which knows the line's number.
template <class Scalar>
void run_piece(const Job<Scalar>& job, Workspace<Scalar>& w, std::string_view text,
               PieceResult& result) noexcept {
  result.lines = 0;
  result.rows = 0;
  result.bad_line = -1;
  result.error = nullptr;
  result.text.clear();
  result.table_rows = {};
  std::array<double, 3> v{};
  double temperature_c = 0;
  try {
    w.x.clear();
    w.y.clear();
    w.z.clear();
    w.t.clear();
    w.kept.clear();
    const char* const end = text.data() + text.size();
    const bool one_pass = job.layout.keep.empty() && job.layout.names.size() <= kPlainFields;
    std::array<double, kPlainFields> all{};
    while (!text.empty()) {
      ++result.lines;
      // The usual row, numbers only and nothing kept: parsed straight from the piece.
      const char* const next =
          one_pass ? csv::parse_plain_line(text.data(), end,
                                           std::span(all.data(), job.layout.names.size()))
                   : nullptr;
      if (next != nullptr && plain_row_values(all, job.layout, v, temperature_c)) {
        text.remove_prefix(static_cast<std::size_t>(next - text.data()));
      } else {
        const std::string_view raw = csv::take_line(text);
        try {
          const csv::Line line = csv::classify_line(raw, csv::worker_line_no, job.source);
          if (line.kind != csv::Line::Kind::content) continue;
          parse_row(line.text, csv::worker_line_no, job.layout, job.source, w.fields, v, w.kept,
                    temperature_c);
        } catch (...) {
          result.bad_line = result.lines - 1;
          result.bad_text = raw;
          result.error = std::current_exception();
          return;
        }
      }
      ++result.rows;
      if (job.correction == nullptr) {
        w.kept.clear();
        continue;
      }
      w.x.push_back(to_scalar<Scalar>(v[0]));
      w.y.push_back(to_scalar<Scalar>(v[1]));
      w.z.push_back(to_scalar<Scalar>(v[2]));
      if (job.temperature_table != nullptr)
        w.t.push_back(
            static_cast<Scalar>(std::isnan(job.temperature_c) ? temperature_c : job.temperature_c));
      if (w.x.size() >= job.batch_rows) solve_and_format(job, w, result.text, result.table_rows);
    }
    if (job.correction != nullptr) solve_and_format(job, w, result.text, result.table_rows);
  } catch (...) {  // out of memory
    result.bad_line = result.lines;
    result.bad_text = {};
    result.error = std::current_exception();
  }
}

/// The whole log after its header: pieces in parallel, their output written in file order.
/// Returns the number of data rows. Throws InputError at the first bad line of the file.
template <class Scalar>
std::size_t run_log(std::istream& in, const LogHeader& header, const Job<Scalar>& job,
                    unsigned threads, std::ostream* out, TableRowCounts& table_rows) {
  csv::PieceOptions options;
  options.threads = csv::reader_threads(threads);
  // 4 MiB chunks: each chunk ends in a wait for the slowest thread, which on a busy machine
  // is a wait for the scheduler (measured: 64 pieces 10-15 % faster than 16 in wall time, at
  // 36 MB peak for two chunks and their output).
  options.pieces_per_chunk = 64;
  std::vector<Workspace<Scalar>> workspaces(options.threads);
  std::vector<PieceResult> results(2 * options.pieces_per_chunk);
  long lines = header.line();  // lines before the current chunk
  std::size_t rows = 0;
  const auto work = [&](unsigned worker, std::size_t slot, std::string_view text) {
    run_piece(job, workspaces[worker], text, results[slot]);
  };
  const auto commit = [&](std::size_t first, std::size_t count) {
    for (std::size_t k = first; k < first + count; ++k) {
      PieceResult& r = results[k];
      if (r.error) {
        // The same parse again with the line's number, for the message; an error that does not
        // come back (out of memory) is thrown as it was.
        const long line_no = lines + r.bad_line + 1;
        std::vector<std::string_view> fields, kept;
        std::array<double, 3> v{};
        double t = 0;
        const csv::Line line = csv::classify_line(r.bad_text, line_no, job.source);
        if (line.kind == csv::Line::Kind::content)
          parse_row(line.text, line_no, job.layout, job.source, fields, v, kept, t);
        std::rethrow_exception(r.error);
      }
      lines += r.lines;
      rows += r.rows;
      table_rows.below += r.table_rows.below;
      table_rows.above += r.table_rows.above;
      table_rows.not_converged += r.table_rows.not_converged;
      table_rows.temperature_below += r.table_rows.temperature_below;
      table_rows.temperature_above += r.table_rows.temperature_above;
      if (out != nullptr)
        out->write(r.text.view().data(), static_cast<std::streamsize>(r.text.view().size()));
    }
  };
  if (!csv::read_pieces(in, options, work, commit))
    throw InputError(job.source, 0, "", "read error after line " + std::to_string(lines));
  if (rows == 0)
    throw InputError(job.source, header.line(), "",
                     "no data rows (the header is the last line that is not a comment or blank)");
  return rows;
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
  const LogHeader header(in, source, options.keep);
  const BatchSolver& solver = options.solver != nullptr ? *options.solver : widest_batch_solver();
  const Job<double> job{source, header.layout(), solver, nullptr, 1};
  TableRowCounts unused;
  return run_log(in, header, job, options.threads, nullptr, unused);
}

std::size_t apply_log(std::istream& in, const std::string& source,
                      const balcal::Correction<double>& correction, const ApplyOptions& options,
                      std::ostream& out, const AppCorrectionTable* table, TableRowCounts* counts,
                      const AppTemperatureTable* temperature_table) {
  const LogHeader header(in, source, options.keep);
  const bool has_column = header.layout().temperature != std::string::npos;
  if (temperature_table != nullptr && !has_column && !options.temperature_c) {
    throw InputError(source, header.line(), std::string(csv::temperature_column),
                     "the calibration has a temperature axis and the log no temperature_c "
                     "column: give the sensor temperature with `temperature_c` C");
  }
  if (options.temperature_c && (temperature_table == nullptr || has_column)) {
    throw InputError(source, header.line(), std::string(csv::temperature_column),
                     temperature_table == nullptr
                         ? "`temperature_c`: the calibration has no temperature axis"
                         : "`temperature_c` is for a log without a temperature_c column; this "
                           "log has one");
  }
  const double fixed_temperature_c =
      options.temperature_c.value_or(std::numeric_limits<double>::quiet_NaN());
  const BatchSolver& solver = options.solver != nullptr ? *options.solver : widest_batch_solver();
  std::optional<balcal::Correction<float>> correction_f;
  std::unique_ptr<balcal::CorrectionTable<float, max_calibration_sets>> table_f;
  std::unique_ptr<
      balcal::TemperatureTable<float, max_calibration_temperatures, max_calibration_sets>>
      temperature_table_f;
  if (options.scalar == ApplyScalar::f32) {
    correction_f = to_float_correction(correction);
    if (temperature_table != nullptr) {
      temperature_table_f = std::make_unique<
          balcal::TemperatureTable<float, max_calibration_temperatures, max_calibration_sets>>();
      for (int r = 0; r < temperature_table->size(); ++r) {
        const AppCorrectionTable& row = temperature_table->row(r);
        for (int k = 0; k < row.size(); ++k) {
          (void)temperature_table_f->add(static_cast<float>(temperature_table->temperature_c(r)),
                                         static_cast<float>(row.inclination_deg(k)),
                                         to_float_correction(row.correction(k)));
        }
      }
      // The same rows: the fit the double table took is valid for them.
      if (temperature_table->polynomial_degree() > 0 &&
          temperature_table_f->use_polynomial(temperature_table->polynomial_degree()) !=
              balcal::TemperatureFitStatus::ok)
        throw std::logic_error("the float temperature table refused the polynomial fit");
    }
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

  const std::size_t batch = std::max<std::size_t>(options.block_rows, 1);
  TableRowCounts row_counts;
  std::size_t rows = 0;
  if (correction_f) {
    rows = run_log(in, header,
                   Job<float>{source, header.layout(), solver, &*correction_f, batch, table_f.get(),
                              temperature_table_f.get(), fixed_temperature_c},
                   options.threads, &out, row_counts);
  } else {
    rows = run_log(in, header,
                   Job<double>{source, header.layout(), solver, &correction, batch, table,
                               temperature_table, fixed_temperature_c},
                   options.threads, &out, row_counts);
  }
  if (counts != nullptr) *counts = row_counts;
  return rows;
}

balcal::Correction<float> to_float_correction(const balcal::Correction<double>& c) {
  // W = identity exactly (gravity at I = 90°, T = 0° and 90°, and I = 0° is exact), so
  // calibrating in float from S = C⁻¹ gives back C, rounded to float.
  balcal::Design<float> design;
  design.name = "float copy";
  design.rule = c.rule();
  design.sector_origin_deg = static_cast<float>(c.sector_origin_deg());
  design.blend_half_width_deg = static_cast<float>(c.blend_half_width_deg());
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
  if (c.rule() == balcal::CombineRule::sector || c.rule() == balcal::CombineRule::blend) {
    for (int g = 0; g < c.group_count(); ++g) add_group(c.group_matrix(g));
  } else {
    // Mean and least squares apply matrix() only.
    add_group(c.matrix());
  }
  const auto result = balcal::calibrate<float>(
      design, std::span<const balcal::Vector3<float>>(
                  readings.data(), static_cast<std::size_t>(design.position_count)));
  if (!result.ok())
    throw InputError("scalar", 0, "",
                     std::string("the correction cannot be represented in float: ") +
                         balcal::to_string(result.status));
  return *result.correction;
}

}  // namespace balcal::app
