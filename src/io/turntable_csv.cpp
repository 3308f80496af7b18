/// \file turntable_csv.cpp
/// Streaming reader for turntable CSV files; the format and every message are in docs/csv.md.

#include "io/turntable_csv.hpp"

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <exception>
#include <fstream>
#include <istream>
#include <limits>
#include <optional>
#include <string_view>
#include <unordered_map>

#include "io/csv_fields.hpp"
#include "io/csv_pieces.hpp"
#include "io/input_error.hpp"
#include "io/output_file.hpp"

namespace balcal::app {
namespace {

constexpr std::array<std::string_view, 5> kRequired{"inclination_deg", "toolface_deg", "ax", "ay",
                                                    "az"};
enum Req { kIncl = 0, kTool = 1, kAx = 2, kAy = 3, kAz = 4 };
/// A row's values: the required ones (indexed as kRequired), then the optional temperature_c
/// (NaN when the file has no such column).
constexpr std::size_t kTemp = kRequired.size();
constexpr std::size_t kValues = kRequired.size() + 1;

// The field rules shared with the survey-log reader (csv_fields.hpp).
using csv::parse_number;
using csv::quote;
using csv::split;
using csv::trim;

[[nodiscard]] bool all_digits(std::string_view s) noexcept {
  if (s.empty()) return false;
  for (const char c : s)
    if (c < '0' || c > '9') return false;
  return true;
}

/// An optional sign followed by digits: the integer part of a number split by a decimal comma.
[[nodiscard]] bool integer_like(std::string_view s) noexcept {
  if (!s.empty() && (s.front() == '-' || s.front() == '+')) s.remove_prefix(1);
  return all_digits(s);
}

/// The exact (inclination, toolface) pair of a position. −0 is stored as +0 so that equal
/// numbers hash equally.
struct PositionKey {
  double inclination;
  double toolface;
  bool operator==(const PositionKey&) const = default;
};

struct PositionKeyHash {
  std::size_t operator()(const PositionKey& k) const noexcept {
    const auto a = std::bit_cast<std::uint64_t>(k.inclination);
    const auto b = std::bit_cast<std::uint64_t>(k.toolface);
    // Combine the two bit patterns, then a splitmix64 finaliser.
    std::uint64_t h = a ^ (b + 0x9E3779B97F4A7C15ULL + (a << 6) + (a >> 2));
    h ^= h >> 31;
    h *= 0xBF58476D1CE4E5B9ULL;
    h ^= h >> 27;
    return static_cast<std::size_t>(h);
  }
};

[[nodiscard]] std::string required_list() {
  std::string s;
  for (const auto name : kRequired) {
    if (!s.empty()) s += ", ";
    s += name;
  }
  return s;
}

/// Finds the required columns in the header fields; throws InputError on a missing or duplicated
/// required column, or on a line that holds numbers instead of names.
[[nodiscard]] std::array<std::size_t, kRequired.size()> map_header(
    const std::vector<std::string_view>& names, const std::string& source, long line) {
  constexpr auto kNone = static_cast<std::size_t>(-1);
  std::array<std::size_t, kRequired.size()> index{};
  index.fill(kNone);
  for (std::size_t i = 0; i < names.size(); ++i) {
    for (std::size_t r = 0; r < kRequired.size(); ++r) {
      if (names[i] != kRequired[r]) continue;
      if (index[r] != kNone)
        throw InputError(source, line, std::string(kRequired[r]),
                         "duplicated required column (fields " + std::to_string(index[r] + 1) +
                             " and " + std::to_string(i + 1) + " of the header)");
      index[r] = i;
    }
  }
  for (std::size_t r = 0; r < kRequired.size(); ++r) {
    if (index[r] != kNone) continue;
    // The header is missing a column: say why as precisely as we can.
    bool numeric = true;
    for (const auto f : names) {
      double v = 0;
      if (parse_number(f, v) != csv::NumberStatus::ok) numeric = false;
    }
    if (numeric)
      throw InputError(
          source, line, "",
          "no header row: the first line that is not a comment or blank holds numbers; "
          "it must name the columns " +
              required_list());
    std::string message =
        "missing required column (required: " + required_list() + "; the header has ";
    for (std::size_t i = 0; i < names.size(); ++i) message += (i ? ", " : "") + quote(names[i]);
    message += ")";
    for (const auto f : names) {
      if (csv::equals_ignore_case(f, kRequired[r])) {
        message += "; found " + quote(f) + ", but column names are case-sensitive";
        break;
      }
    }
    if (names.size() == 1 && (names[0].find(';') != std::string_view::npos ||
                              names[0].find('\t') != std::string_view::npos))
      message += "; the field separator must be a comma, not a semicolon or tab";
    throw InputError(source, line, std::string(kRequired[r]), message);
  }
  return index;
}

/// The message for a row whose field count differs from the header's.
[[nodiscard]] std::string field_count_message(const std::vector<std::string_view>& fields,
                                              std::size_t expected) {
  const std::size_t found = fields.size();
  std::string message = std::string(found < expected ? "too few" : "too many") +
                        " fields: expected " + std::to_string(expected) +
                        " (as in the header), found " + std::to_string(found);
  if (found == expected + 1 && fields.back().empty()) {
    // Not a decimal comma: every field is in place and the row ends with a comma.
    message +=
        "; the row ends with a comma (an empty last field): remove the trailing comma, or "
        "end the header with one too";
  } else if (found > expected && found - expected <= expected) {
    for (std::size_t i = 1; i < found; ++i) {
      if (integer_like(fields[i - 1]) && all_digits(fields[i])) {
        const std::string a(fields[i - 1]);
        const std::string b(fields[i]);
        message +=
            "; is '" + a + "," + b +
            "' one number written with a decimal comma? Write numbers with a decimal point (" + a +
            "." + b + ")";
        break;
      }
    }
  }
  return message;
}

/// The header's columns.
struct Header {
  std::vector<std::string> names;  // owned copies of the header's fields
  /// Per header field: the index in kRequired, kTemp for temperature_c, or −1 for an extra
  /// column.
  std::vector<int> role;
  bool has_temperature = false;  ///< a temperature_c column
  /// Per value (indexed as kRequired, then kTemp): its field (without a temperature_c column,
  /// kTemp's is 0 and unused).
  std::array<std::size_t, kValues> field{};
};

/// The most fields a row may have for the one-pass parse (csv::parse_plain_fields).
constexpr std::size_t kPlainFields = 12;

/// A row's values `v` (indexed as kRequired; −0 stored as +0) from its fields `all`, parsed in
/// one pass; false when one fails a range check (then the caller parses the row field by field,
/// which words the error).
[[nodiscard]] bool plain_row_values(const std::array<double, kPlainFields>& all,
                                    const Header& header, std::array<double, kValues>& v) noexcept {
  // x + 0.0 is x, but +0 for −0: equal keys must hash equally (temperature_c as parsed).
  for (std::size_t r = 0; r < kRequired.size(); ++r) v[r] = all[header.field[r]] + 0.0;
  bool plausible = v[kIncl] >= 0 && v[kIncl] <= 180;
  v[kTemp] = std::numeric_limits<double>::quiet_NaN();
  if (header.has_temperature) {
    v[kTemp] = all[header.field[kTemp]];
    plausible =
        plausible && v[kTemp] >= csv::min_temperature_c && v[kTemp] <= csv::max_temperature_c;
  }
  return plausible;
}

/// Parses one data line (a content line after the header) into the required values `v`
/// (indexed as kRequired; −0 stored as +0). Throws InputError naming line `line_no`.
void parse_row(std::string_view line, long line_no, const Header& header, const std::string& source,
               std::vector<std::string_view>& fields, std::array<double, kValues>& v) {
  // The usual row, numbers only: one pass, then the range checks (a row that fails one takes the
  // general path below, which words the error).
  if (std::array<double, kPlainFields> all;
      header.names.size() <= all.size() &&
      csv::parse_plain_fields(line, std::span(all.data(), header.names.size())) &&
      plain_row_values(all, header, v))
    return;
  split(line, fields);
  const std::vector<std::string>& header_names = header.names;
  if (fields.size() != header_names.size()) {
    const std::string column =
        fields.size() < header_names.size() ? header_names[fields.size()] : "";
    throw InputError(source, line_no, column, field_count_message(fields, header_names.size()));
  }

  // Parse the required fields (and temperature_c) left to right, so the first bad one in the
  // row is reported.
  v[kTemp] = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (header.role[i] < 0) continue;  // an extra column: ignored
    const auto r = static_cast<std::size_t>(header.role[i]);
    const std::string_view f = fields[i];
    const auto fail = [&](const std::string& message) {
      throw InputError(source, line_no, header_names[i], message);
    };
    if (r == kTemp) {
      if (std::string e = csv::temperature_error(f, v[kTemp]); !e.empty()) fail(e);
      continue;
    }
    if (const csv::NumberStatus status = parse_number(f, v[r]); status != csv::NumberStatus::ok)
      fail(csv::number_error(status, f));
    if (v[r] == 0) v[r] = 0;  // −0 → +0: equal keys must hash equally
    if (r == kIncl && (v[r] < 0 || v[r] > 180))
      fail("inclination " + quote(f) + " is out of range (0 to 180 degrees)");
  }
}

/// One piece's rows, parsed on a worker thread and added to their positions in file order on the
/// calling one. Consecutive rows at one (I, T) form a run: the calling thread looks the position
/// up once per run and adds the run's readings to the position's sums one by one, in file order
/// (the serial sums, bit for bit, for any thread count).
struct alignas(64) PieceRows {  // one cache line apart: written by different threads
  struct Row {
    Eigen::Vector3d reading;
    std::int32_t line;  // 0-based line within the piece (a piece is at most a chunk's lines)
  };
  struct Run {
    PositionKey key;
    std::uint32_t begin, end;  // its rows: rows[begin, end)
  };
  std::vector<Row> rows;
  std::vector<double> temperatures_c;  // per row, in a file with a temperature_c column
  std::vector<Run> runs;
  std::vector<std::string_view> comments;  // views into the chunk, copied at the commit
  long lines = 0;                          // lines of the piece (all kinds)
  long bad_line = -1;                      // 0-based line that failed to parse; −1: none
  std::string_view bad_text;
  std::exception_ptr error;

  /// Appends a row with values `v` at 0-based line `line` of the piece to its run.
  void add(const std::array<double, kValues>& v, long line, bool has_temperature) {
    const auto i = static_cast<std::uint32_t>(rows.size());
    rows.push_back({Eigen::Vector3d(v[kAx], v[kAy], v[kAz]), static_cast<std::int32_t>(line)});
    if (has_temperature) temperatures_c.push_back(v[kTemp]);
    const PositionKey key{v[kIncl], v[kTool]};
    if (runs.empty() || !(runs.back().key == key)) {
      runs.push_back({key, i, i + 1});
      return;
    }
    runs.back().end = i + 1;
  }
  [[nodiscard]] double temperature_c(std::size_t i) const noexcept {
    return temperatures_c.empty() ? std::numeric_limits<double>::quiet_NaN() : temperatures_c[i];
  }
};

/// The rows' fields that lie before a header's first field neither inclination_deg nor
/// toolface_deg: when a row's text up to there equals the row before it, so do their values
/// (rows at one position usually follow each other), and only the rest is parsed. 0 when the
/// key columns are not at the start or the last field is one of them.
[[nodiscard]] std::size_t key_prefix_fields(const Header& header) noexcept {
  const auto is_key = [&](std::size_t i) {
    return header.role[i] == kIncl || header.role[i] == kTool;
  };
  std::size_t n = 0;
  std::size_t keys = 0;
  while (n < header.role.size() && keys < 2) keys += is_key(n++) ? 1 : 0;
  return keys == 2 && n < header.role.size() ? n : 0;
}

/// Whether the bytes at `p` (at least key.size() + 1 of them) begin with `key`.
[[nodiscard]] bool same_bytes(const char* p, std::string_view key) noexcept {
  std::size_t i = 0;
  for (; i + 8 <= key.size(); i += 8) {
    std::uint64_t a = 0, b = 0;
    std::memcpy(&a, p + i, 8);
    std::memcpy(&b, key.data() + i, 8);
    if (a != b) return false;
  }
  for (; i < key.size(); ++i)
    if (p[i] != key[i]) return false;
  return true;
}

/// Parses the lines of one piece. A line that fails stops the piece: its text and exception are
/// kept for the calling thread, which knows the line's number.
void parse_piece(std::string_view text, const Header& header, const std::string& source,
                 std::vector<std::string_view>& fields, PieceRows& piece) noexcept {
  piece.rows.clear();
  piece.temperatures_c.clear();
  piece.runs.clear();
  piece.comments.clear();
  piece.lines = 0;
  piece.bad_line = -1;
  piece.error = nullptr;
  const std::size_t n = header.names.size();
  const bool one_pass = n <= kPlainFields;
  const std::size_t prefix = key_prefix_fields(header);
  std::array<double, kPlainFields> all{};
  std::array<double, kValues> v{};
  // The text of the last row parsed in one pass up to its first `prefix` fields (and comma).
  std::string_view key_text;
  try {
    const char* const end = text.data() + text.size();
    while (!text.empty()) {
      ++piece.lines;
      if (one_pass) {
        // The usual row, numbers only, in one pass over the bytes (its fields up to the key
        // columns' taken from the row before when their text is the same).
        const char* p = text.data();
        const char* next = nullptr;
        if (!key_text.empty() && text.size() > key_text.size() && same_bytes(p, key_text)) {
          next = csv::parse_plain_line(p + key_text.size(), end,
                                       std::span(all.data() + prefix, n - prefix));
        } else {
          next = csv::parse_plain_line(p, end, std::span(all.data(), n));
          if (next != nullptr && prefix > 0) {
            // The prefix's text: up to and including the comma after field `prefix`.
            const char* q = p;
            for (std::size_t f = 0; f < prefix; ++q)
              if (*q == ',') ++f;
            key_text = std::string_view(p, static_cast<std::size_t>(q - p));
          }
        }
        if (next != nullptr && plain_row_values(all, header, v)) {
          piece.add(v, piece.lines - 1, header.has_temperature);
          text.remove_prefix(static_cast<std::size_t>(next - p));
          continue;
        }
        key_text = {};
      }
      const std::string_view raw = csv::take_line(text);
      try {
        const csv::Line classified = csv::classify_line(raw, csv::worker_line_no, source);
        if (classified.kind == csv::Line::Kind::blank) continue;
        if (classified.kind == csv::Line::Kind::comment) {
          piece.comments.push_back(classified.text);
          continue;
        }
        parse_row(classified.text, csv::worker_line_no, header, source, fields, v);
        piece.add(v, piece.lines - 1, header.has_temperature);
      } catch (...) {
        piece.bad_line = piece.lines - 1;
        piece.bad_text = raw;
        piece.error = std::current_exception();
        return;
      }
    }
  } catch (...) {  // out of memory
    piece.bad_line = piece.lines;
    piece.bad_text = {};
    piece.error = std::current_exception();
  }
}

}  // namespace

TurntableData read_turntable_csv(std::istream& in, const std::string& source,
                                 std::optional<double> split_temperature_c) {
  TurntableData data;
  data.source = source;

  // The header: the first line that is neither a comment nor blank (comments before it kept).
  Header header;
  std::vector<std::string_view> fields;
  long line_no = 0;
  {
    std::string raw;
    bool have_header = false;
    while (!have_header && std::getline(in, raw)) {
      ++line_no;
      const csv::Line classified = csv::classify_line(raw, line_no, source);
      if (classified.kind == csv::Line::Kind::blank) continue;
      if (classified.kind == csv::Line::Kind::comment) {
        data.comments.emplace_back(classified.text);
        continue;
      }
      split(classified.text, fields);
      const auto col = map_header(fields, source, line_no);
      header.names.assign(fields.begin(), fields.end());
      header.role.assign(fields.size(), -1);
      for (std::size_t r = 0; r < kRequired.size(); ++r) {
        header.role[col[r]] = static_cast<int>(r);
        header.field[r] = col[r];
      }
      for (std::size_t i = 0; i < fields.size(); ++i) {
        if (fields[i] != csv::temperature_column) continue;
        for (std::size_t j = 0; j < i; ++j) {
          if (header.role[j] == static_cast<int>(kTemp)) {
            throw InputError(source, line_no, std::string(csv::temperature_column),
                             "duplicated column (fields " + std::to_string(j + 1) + " and " +
                                 std::to_string(i + 1) + " of the header)");
          }
        }
        header.role[i] = static_cast<int>(kTemp);
        header.field[kTemp] = i;
        header.has_temperature = data.has_temperature = true;
      }
      have_header = true;
    }
    if (in.bad())
      throw InputError(source, 0, "", "read error after line " + std::to_string(line_no));
    if (!have_header)
      throw InputError(source, 0, "",
                       "no header row (the file is empty or holds only comments and blank lines)");
  }
  const long header_line = line_no;

  // Accumulated sums while reading; turned into means at the end.
  // index_of: the last position of each exact (I, T); earlier_same_key: per position, the one
  // before it at the same (I, T) (−1: none), the chain searched when split_temperature_c is set.
  std::unordered_map<PositionKey, int, PositionKeyHash> index_of;
  std::vector<int> earlier_same_key;
  std::vector<Eigen::Vector3d> sums;
  const auto add_row = [&](const PositionKey& key, const Eigen::Vector3d& reading, double t_c,
                           long row_line) {
    ++data.row_count;
    const int next = static_cast<int>(data.positions.size());
    const auto [it, inserted] = index_of.try_emplace(key, next);
    int k = inserted ? -1 : it->second;
    if (k >= 0 && split_temperature_c && !std::isnan(t_c)) {
      // The position at this (I, T) whose rows so far average within the tolerance, or a new one.
      while (k >= 0) {
        const TurntablePosition& q = data.positions[static_cast<std::size_t>(k)];
        if (std::abs(t_c - q.temperature_sum_c / q.temperature_count) <= *split_temperature_c)
          break;
        k = earlier_same_key[static_cast<std::size_t>(k)];
      }
      if (k < 0) {
        earlier_same_key.push_back(it->second);
        it->second = next;
      }
    } else if (inserted) {
      earlier_same_key.push_back(-1);
    }
    if (k < 0) {
      TurntablePosition p;
      p.inclination_deg = key.inclination;
      p.toolface_deg = key.toolface;
      p.reading_count = 1;
      p.first_line = row_line;
      p.min_reading = reading;
      p.max_reading = reading;
      p.min_line.fill(row_line);
      p.max_line.fill(row_line);
      p.keep_reading(reading);
      p.add_temperature(t_c, row_line);
      data.positions.push_back(p);
      sums.push_back(reading);
    } else {
      TurntablePosition& p = data.positions[static_cast<std::size_t>(k)];
      ++p.reading_count;
      sums[static_cast<std::size_t>(k)] += reading;
      p.keep_reading(reading);
      p.add_temperature(t_c, row_line);
      for (int a = 0; a < 3; ++a) {
        const auto au = static_cast<std::size_t>(a);
        if (reading[a] < p.min_reading[a]) {
          p.min_reading[a] = reading[a];
          p.min_line[au] = row_line;
        }
        if (reading[a] > p.max_reading[a]) {
          p.max_reading[a] = reading[a];
          p.max_line[au] = row_line;
        }
      }
    }
  };
  // A run of rows at one (I, T) (PieceRows) as add_row() adds them one by one, when a row's
  // position depends on its (I, T) alone (not on the temperatures of the rows before it): one
  // look-up, the sums row by row. `line0`: the line of the piece's first line.
  // The position of the run before, and per position the one whose run came after it last
  // (−1: none yet): a file that sweeps the positions again in the same order needs no look-up.
  int last_k = -1;
  std::vector<int> followed_by;
  const auto key_of = [&](int k) {
    const TurntablePosition& p = data.positions[static_cast<std::size_t>(k)];
    return PositionKey{p.inclination_deg, p.toolface_deg};
  };
  const auto add_run = [&](const PieceRows& piece, const PieceRows::Run& run, long line0) {
    const PieceRows::Row* const rows = piece.rows.data();
    const auto count = static_cast<int>(run.end - run.begin);
    data.row_count += count;
    int k = last_k;
    if (k >= 0 && !(run.key == key_of(k))) {
      k = followed_by[static_cast<std::size_t>(last_k)];
      if (k < 0 || !(run.key == key_of(k))) k = -1;
    }
    if (k < 0) {
      const int next = static_cast<int>(data.positions.size());
      const auto [it, inserted] = index_of.try_emplace(run.key, next);
      k = it->second;
      if (inserted) {
        earlier_same_key.push_back(-1);
        TurntablePosition p;
        p.inclination_deg = run.key.inclination;
        p.toolface_deg = run.key.toolface;
        p.first_line = line0 + rows[run.begin].line;
        p.min_reading = p.max_reading = rows[run.begin].reading;
        p.min_line.fill(p.first_line);
        p.max_line.fill(p.first_line);
        data.positions.push_back(p);
        sums.push_back(rows[run.begin].reading);  // as add_row() starts a position's sum
        followed_by.push_back(-1);
      }
    }
    if (last_k >= 0) followed_by[static_cast<std::size_t>(last_k)] = k;
    last_k = k;
    TurntablePosition& p = data.positions[static_cast<std::size_t>(k)];
    std::size_t i = run.begin;
    if (p.reading_count == 0) ++i;  // a new position: its sum starts with the first reading
    p.reading_count += count;
    Eigen::Vector3d sum = sums[static_cast<std::size_t>(k)];
    Eigen::Vector3d low = rows[run.begin].reading;
    Eigen::Vector3d high = low;
    for (; i < run.end; ++i) {
      const Eigen::Vector3d& r = rows[i].reading;
      sum += r;
      low = low.cwiseMin(r);
      high = high.cwiseMax(r);
    }
    sums[static_cast<std::size_t>(k)] = sum;
    for (std::size_t r = run.begin; r < run.end && p.kept_reading_count < p.kept_reading_limit; ++r)
      p.keep_reading(rows[r].reading);
    // A value beyond the position's: the run's first row holding it (add_row()'s rule: the first
    // row in file order at the extreme).
    const auto first_row_at = [&](auto of, double value) {
      std::size_t r = run.begin;
      while (r + 1 < run.end && !(of(r) == value)) ++r;
      return r;
    };
    for (int a = 0; a < 3; ++a) {
      const auto au = static_cast<std::size_t>(a);
      const auto axis = [&](std::size_t r) { return rows[r].reading[a]; };
      if (low[a] < p.min_reading[a]) {
        const std::size_t r = first_row_at(axis, low[a]);
        p.min_reading[a] = axis(r);
        p.min_line[au] = line0 + rows[r].line;
      }
      if (high[a] > p.max_reading[a]) {
        const std::size_t r = first_row_at(axis, high[a]);
        p.max_reading[a] = axis(r);
        p.max_line[au] = line0 + rows[r].line;
      }
    }
    if (piece.temperatures_c.empty()) return;  // no temperature_c column
    const double* const t_c = piece.temperatures_c.data();
    double t_sum = p.temperature_sum_c;
    double t_low = t_c[run.begin];
    double t_high = t_low;
    for (std::size_t r = run.begin; r < run.end; ++r) {
      t_sum += t_c[r];
      t_low = std::min(t_low, t_c[r]);
      t_high = std::max(t_high, t_c[r]);
    }
    const auto temperature = [&](std::size_t r) { return t_c[r]; };
    if (p.temperature_count == 0 || t_low < p.min_temperature_c) {
      const std::size_t r = first_row_at(temperature, t_low);
      p.min_temperature_c = t_c[r];
      p.min_temperature_line = line0 + rows[r].line;
    }
    if (p.temperature_count == 0 || t_high > p.max_temperature_c) {
      const std::size_t r = first_row_at(temperature, t_high);
      p.max_temperature_c = t_c[r];
      p.max_temperature_line = line0 + rows[r].line;
    }
    p.temperature_count += count;
    p.temperature_sum_c = t_sum;
  };
  // With split_temperature_c and a temperature_c column, a row's position depends on the
  // temperatures of the rows before it: the rows are added one by one.
  const bool row_by_row = split_temperature_c.has_value() && data.has_temperature;

  // The data lines: parsed in pieces on several threads, averaged here in file order (the sums
  // are the serial ones, bit for bit, for any thread count).
  csv::PieceOptions options;
  options.threads = csv::reader_threads(0);
  struct alignas(64) WorkerFields {  // one cache line apart: each is written by its own thread
    std::vector<std::string_view> fields;
  };
  std::vector<WorkerFields> worker_fields(options.threads);
  std::vector<PieceRows> pieces(2 * options.pieces_per_chunk);
  const auto work = [&](unsigned worker, std::size_t slot, std::string_view text) {
    parse_piece(text, header, source, worker_fields[worker].fields, pieces[slot]);
  };
  const auto commit = [&](std::size_t first, std::size_t count) {
    for (std::size_t k = first; k < first + count; ++k) {
      const PieceRows& piece = pieces[k];
      for (const std::string_view c : piece.comments) data.comments.emplace_back(c);
      for (const PieceRows::Run& run : piece.runs) {
        if (!row_by_row) {
          add_run(piece, run, line_no + 1);
          continue;
        }
        for (std::size_t i = run.begin; i < run.end; ++i)
          add_row(run.key, piece.rows[i].reading, piece.temperature_c(i),
                  line_no + piece.rows[i].line + 1);
      }
      if (piece.error) {
        // The same parse again with the line's number, for the message; an error that does not
        // come back (out of memory) is thrown as it was.
        const long bad_line_no = line_no + piece.bad_line + 1;
        std::array<double, kValues> v{};
        const csv::Line classified = csv::classify_line(piece.bad_text, bad_line_no, source);
        if (classified.kind == csv::Line::Kind::content)
          parse_row(classified.text, bad_line_no, header, source, fields, v);
        std::rethrow_exception(piece.error);
      }
      line_no += piece.lines;
    }
  };
  if (!csv::read_pieces(in, options, work, commit))
    throw InputError(source, 0, "", "read error after line " + std::to_string(line_no));

  if (data.row_count == 0)
    throw InputError(source, header_line, "",
                     "no data rows (the header is the last line that is "
                     "not a comment or blank)");

  for (std::size_t i = 0; i < data.positions.size(); ++i)
    data.positions[i].mean_reading = sums[i] / static_cast<double>(data.positions[i].reading_count);
  for (TurntablePosition& p : data.positions) {
    if (p.temperature_count > 0) p.mean_temperature_c = p.temperature_sum_c / p.temperature_count;
  }
  return data;
}

TurntableData read_turntable_csv_file(const std::string& path,
                                      std::optional<double> split_temperature_c) {
  InputFile in(path);
  return read_turntable_csv(in.stream(), in.name(), split_temperature_c);
}

}  // namespace balcal::app
