/// \file calibration_file.cpp
/// The calibration file: writer, a strict JSON reader (RFC 8259, no dependency) and the checks
/// that make a read-back correction as trustworthy as a computed one (docs/calibration-file.md).

#include "calibration/calibration_file.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <ctime>
#include <fstream>
#include <limits>
#include <ostream>
#include <sstream>

#include <fmt/format.h>

#include "balcal/version.hpp"
#include "calibration/calibration_export.hpp"
#include "io/input_error.hpp"
#include "io/sha256.hpp"
#include "report/report.hpp"

namespace balcal::app {

namespace {

// --- JSON reader --------------------------------------------------------------------------------

/// A parsed JSON value with the line it starts on (for messages).
struct Json {
  enum class Kind { null, boolean, number, string, array, object };
  Kind kind = Kind::null;
  bool boolean = false;
  double number = 0;
  std::string text;  ///< string value; for numbers, the literal as written
  std::vector<Json> items;
  std::vector<std::pair<std::string, Json>> members;
  long line = 0;

  [[nodiscard]] const Json* find(std::string_view key) const {
    for (const auto& [k, v] : members) {
      if (k == key) return &v;
    }
    return nullptr;
  }
};

[[nodiscard]] std::string_view kind_name(Json::Kind k) noexcept {
  switch (k) {
    case Json::Kind::null: return "null";
    case Json::Kind::boolean: return "a boolean";
    case Json::Kind::number: return "a number";
    case Json::Kind::string: return "a string";
    case Json::Kind::array: return "an array";
    case Json::Kind::object: return "an object";
  }
  return "a value";
}

class JsonParser {
 public:
  JsonParser(std::string_view text, const std::string& source) : text_(text), source_(source) {}

  Json parse_document() {
    if (text_.substr(0, 3) == "\xEF\xBB\xBF") pos_ = 3;
    Json v = parse_value(0);
    skip_space();
    if (pos_ != text_.size()) fail("unexpected text after the JSON document");
    return v;
  }

 private:
  [[noreturn]] void fail(const std::string& message) const {
    throw InputError(source_, line_, "", "not valid JSON: " + message);
  }

  void skip_space() {
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c == '\n') {
        ++line_;
      } else if (c != ' ' && c != '\t' && c != '\r') {
        return;
      }
      ++pos_;
    }
  }

  /// The members or items of an object or array, from its opening bracket past `close`:
  /// `element()` for each, the elements separated by commas; `what` names the container in the
  /// message.
  template <class Element>
  void parse_elements(char close, std::string_view what, Element element) {
    ++pos_;
    skip_space();
    if (peek() == close) {
      ++pos_;
      return;
    }
    while (true) {
      element();
      skip_space();
      if (peek() == ',') {
        ++pos_;
        continue;
      }
      if (peek() == close) {
        ++pos_;
        return;
      }
      fail(fmt::format("expected ',' or '{}' in {}", close, what));
    }
  }

  Json parse_value(int depth) {
    if (depth > 64) fail("nested deeper than 64 levels");
    skip_space();
    if (pos_ >= text_.size()) fail("unexpected end of file");
    Json v;
    v.line = line_;
    const char c = text_[pos_];
    if (c == '{') {
      v.kind = Json::Kind::object;
      parse_elements('}', "an object", [&] {
        skip_space();
        if (peek() != '"') fail("expected a quoted key");
        std::string key = parse_string();
        for (const auto& m : v.members) {
          if (m.first == key) fail("key '" + key + "' given twice");
        }
        skip_space();
        if (peek() != ':') fail("expected ':' after key '" + key + "'");
        ++pos_;
        Json member = parse_value(depth + 1);
        v.members.emplace_back(std::move(key), std::move(member));
      });
      return v;
    }
    if (c == '[') {
      v.kind = Json::Kind::array;
      parse_elements(']', "an array", [&] { v.items.push_back(parse_value(depth + 1)); });
      return v;
    }
    if (c == '"') {
      v.kind = Json::Kind::string;
      v.text = parse_string();
      return v;
    }
    if (literal("true")) {
      v.kind = Json::Kind::boolean;
      v.boolean = true;
      return v;
    }
    if (literal("false")) {
      v.kind = Json::Kind::boolean;
      return v;
    }
    if (literal("null")) return v;
    v.kind = Json::Kind::number;
    parse_number(v);
    return v;
  }

  [[nodiscard]] char peek() const { return pos_ < text_.size() ? text_[pos_] : '\0'; }

  bool literal(std::string_view word) {
    if (text_.substr(pos_, word.size()) != word) return false;
    pos_ += word.size();
    return true;
  }

  void parse_number(Json& v) {
    // RFC 8259: -?(0|[1-9][0-9]*)(\.[0-9]+)?([eE][+-]?[0-9]+)?
    const std::size_t start = pos_;
    const auto digits = [this] {
      const std::size_t from = pos_;
      while (pos_ < text_.size() && text_[pos_] >= '0' && text_[pos_] <= '9') ++pos_;
      return pos_ - from;
    };
    if (peek() == '-') ++pos_;
    const std::size_t int_start = pos_;
    const std::size_t int_digits = digits();
    if (int_digits == 0 || (int_digits > 1 && text_[int_start] == '0')) fail("bad number");
    if (peek() == '.') {
      ++pos_;
      if (digits() == 0) fail("bad number");
    }
    if (peek() == 'e' || peek() == 'E') {
      ++pos_;
      if (peek() == '+' || peek() == '-') ++pos_;
      if (digits() == 0) fail("bad number");
    }
    v.text = std::string(text_.substr(start, pos_ - start));
    const char* first = text_.data() + start;
    const char* last = text_.data() + pos_;
    const auto [ptr, ec] = std::from_chars(first, last, v.number);
    if (ec != std::errc() || ptr != last) fail("number out of range: " + v.text);
  }

  std::string parse_string() {
    ++pos_;  // the opening quote
    std::string s;
    while (true) {
      if (pos_ >= text_.size()) fail("unterminated string");
      const char c = text_[pos_++];
      if (c == '"') return s;
      if (static_cast<unsigned char>(c) < 0x20) fail("control character in a string");
      if (c != '\\') {
        s.push_back(c);
        continue;
      }
      if (pos_ >= text_.size()) fail("unterminated string");
      const char e = text_[pos_++];
      switch (e) {
        case '"': s.push_back('"'); break;
        case '\\': s.push_back('\\'); break;
        case '/': s.push_back('/'); break;
        case 'b': s.push_back('\b'); break;
        case 'f': s.push_back('\f'); break;
        case 'n': s.push_back('\n'); break;
        case 'r': s.push_back('\r'); break;
        case 't': s.push_back('\t'); break;
        case 'u': append_utf8(s, parse_code_point()); break;
        default: fail(std::string("bad escape \\") + e);
      }
    }
  }

  unsigned hex4() {
    if (pos_ + 4 > text_.size()) fail("bad \\u escape");
    unsigned v = 0;
    const auto [ptr, ec] = std::from_chars(text_.data() + pos_, text_.data() + pos_ + 4, v, 16);
    if (ec != std::errc() || ptr != text_.data() + pos_ + 4) fail("bad \\u escape");
    pos_ += 4;
    return v;
  }

  unsigned parse_code_point() {
    const unsigned hi = hex4();
    if (hi < 0xD800 || hi > 0xDFFF) return hi;
    if (hi > 0xDBFF || text_.substr(pos_, 2) != "\\u") fail("unpaired surrogate in \\u escape");
    pos_ += 2;
    const unsigned lo = hex4();
    if (lo < 0xDC00 || lo > 0xDFFF) fail("unpaired surrogate in \\u escape");
    return 0x10000 + ((hi - 0xD800) << 10) + (lo - 0xDC00);
  }

  static void append_utf8(std::string& s, unsigned cp) {
    if (cp < 0x80) {
      s.push_back(static_cast<char>(cp));
    } else if (cp < 0x800) {
      s.push_back(static_cast<char>(0xC0 | (cp >> 6)));
      s.push_back(static_cast<char>(0x80 | (cp & 0x3F)));
    } else if (cp < 0x10000) {
      s.push_back(static_cast<char>(0xE0 | (cp >> 12)));
      s.push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
      s.push_back(static_cast<char>(0x80 | (cp & 0x3F)));
    } else {
      s.push_back(static_cast<char>(0xF0 | (cp >> 18)));
      s.push_back(static_cast<char>(0x80 | ((cp >> 12) & 0x3F)));
      s.push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
      s.push_back(static_cast<char>(0x80 | (cp & 0x3F)));
    }
  }

  std::string_view text_;
  const std::string& source_;
  std::size_t pos_ = 0;
  long line_ = 1;
};

// --- Field access with messages ------------------------------------------------------------------

/// Reads typed fields of one JSON object, naming the field path in every message.
class Fields {
 public:
  Fields(const Json& object, const std::string& source, std::string path)
      : object_(object), source_(source), path_(std::move(path)) {
    if (object.kind != Json::Kind::object) fail(object, path_, "expected an object");
  }

  [[noreturn]] void fail(const Json& at, const std::string& field,
                         const std::string& message) const {
    throw InputError(source_, at.line, field, message);
  }

  [[nodiscard]] std::string name(std::string_view key) const {
    return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
  }

  const Json& get(std::string_view key, Json::Kind kind) const {
    const Json* v = object_.find(key);
    if (v == nullptr) fail(object_, name(key), "missing field");
    if (v->kind != kind)
      fail(*v, name(key),
           fmt::format("expected {}, found {}", kind_name(kind), kind_name(v->kind)));
    return *v;
  }

  [[nodiscard]] bool has(std::string_view key) const { return object_.find(key) != nullptr; }

  [[nodiscard]] std::string string(std::string_view key) const {
    return get(key, Json::Kind::string).text;
  }

  /// A finite number.
  [[nodiscard]] double number(std::string_view key) const {
    const Json& v = get(key, Json::Kind::number);
    if (!std::isfinite(v.number)) fail(v, name(key), "not a finite number");
    return v.number;
  }

  /// A number or null (NaN): error figures of sets too small for them.
  [[nodiscard]] double number_or_null(std::string_view key) const {
    const Json* v = object_.find(key);
    if (v != nullptr && v->kind == Json::Kind::null)
      return std::numeric_limits<double>::quiet_NaN();
    return number(key);
  }

  [[nodiscard]] const Json& object() const { return object_; }
  [[nodiscard]] const std::string& source() const { return source_; }
  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  const Json& object_;
  const std::string& source_;
  std::string path_;
};

balcal::Matrix3<double> read_matrix(const Fields& f, std::string_view key) {
  const Json& m = f.get(key, Json::Kind::array);
  const std::string field = f.name(key);
  if (m.items.size() != 3) f.fail(m, field, "expected 3 rows (row-major [[c00, c01, c02], ...])");
  balcal::Matrix3<double> out;
  for (int r = 0; r < 3; ++r) {
    const Json& row = m.items[static_cast<std::size_t>(r)];
    if (row.kind != Json::Kind::array || row.items.size() != 3)
      f.fail(row, field, fmt::format("row {}: expected an array of 3 numbers", r + 1));
    for (int c = 0; c < 3; ++c) {
      const Json& x = row.items[static_cast<std::size_t>(c)];
      if (x.kind != Json::Kind::number || !std::isfinite(x.number))
        f.fail(x, field, fmt::format("row {}, column {}: expected a finite number", r + 1, c + 1));
      out(r, c) = x.number;
    }
  }
  return out;
}

std::optional<balcal::CombineRule> parse_rule(std::string_view name) {
  // Every rule the core names (to_string gives "unknown" past the last one).
  for (int r = 0; r < 64; ++r) {
    const auto rule = static_cast<balcal::CombineRule>(r);
    const std::string_view n = balcal::to_string(rule);
    if (n == "unknown") break;
    if (n == name) return rule;
  }
  return std::nullopt;
}

void write_series(JsonWriter& json, const balcal::SeriesStats<double>& s) {
  json.object({{"count", s.count},
               {"mean", s.mean},
               {"peak_to_peak", s.peak_to_peak},
               {"std_dev", s.std_dev},
               {"max_abs", s.max_abs}});
}

balcal::SeriesStats<double> read_series(const Fields& parent, std::string_view key) {
  const Fields f(parent.get(key, Json::Kind::object), parent.source(), parent.name(key));
  balcal::SeriesStats<double> s;
  s.count = static_cast<int>(f.number("count"));
  s.mean = f.number_or_null("mean");
  s.peak_to_peak = f.number_or_null("peak_to_peak");
  s.std_dev = f.number_or_null("std_dev");
  s.max_abs = f.number_or_null("max_abs");
  return s;
}

bool same_bits(const balcal::Matrix3<double>& a, const balcal::Matrix3<double>& b) {
  for (int i = 0; i < 9; ++i) {
    if (!(a.data()[i] == b.data()[i]) || std::signbit(a.data()[i]) != std::signbit(b.data()[i]))
      return false;
  }
  return true;
}

/// Whether two corrections hold the same matrices, bit for bit.
bool same_correction(const balcal::Correction<double>& a, const balcal::Correction<double>& b) {
  bool same = a.group_count() == b.group_count() && same_bits(a.matrix(), b.matrix());
  for (int g = 0; same && g < a.group_count(); ++g)
    same = same_bits(a.group_matrix(g), b.group_matrix(g));
  return same;
}

/// Reads set `index`; with a temperature grid its temperature_c must be one of the grid's.
CalibrationFileSet read_set(const Json& value, const std::string& source, std::size_t index,
                            const std::string& file_rule, const std::vector<double>& grid_c) {
  const Fields set_fields(value, source, fmt::format("sets[{}]", index));
  CalibrationFileSet set;
  set.set_inclination_deg = set_fields.number("set_inclination_deg");
  if (!grid_c.empty()) {
    const double t = set_fields.number("temperature_c");
    if (std::find(grid_c.begin(), grid_c.end(), t) == grid_c.end())
      set_fields.fail(
          set_fields.get("temperature_c", Json::Kind::number), set_fields.name("temperature_c"),
          fmt::format("{} °C is not a temperature of temperature_grid_c", format_shortest(t)));
    set.temperature_c = t;
  }
  // The correction object is the stats report's (write_correction_json).
  const Fields f(set_fields.get("correction", Json::Kind::object), source,
                 set_fields.name("correction"));
  set.calibration_inclination_deg = f.number("calibration_inclination_deg");
  const std::string rule_name = f.string("rule");
  if (rule_name != file_rule)
    f.fail(f.get("rule", Json::Kind::string), f.name("rule"),
           "rule '" + rule_name + "' differs from the file's '" + file_rule + "'");
  const auto rule = parse_rule(rule_name);
  if (!rule)
    f.fail(f.get("rule", Json::Kind::string), f.name("rule"), "unknown rule '" + rule_name + "'");

  balcal::StoredMatrices<double> stored;
  stored.rule = *rule;
  stored.has_figures = true;
  stored.matrix = read_matrix(f, "matrix");
  stored.condition = f.number_or_null("condition");
  // Written for the sector and blend rules only; the other rules do not use them.
  stored.sector_origin_deg = f.has("sector_origin_deg") ? f.number("sector_origin_deg") : 0.0;
  if (stored.rule == balcal::CombineRule::blend)
    stored.blend_half_width_deg = f.number("blend_half_width_deg");
  const Json& groups = f.get("groups", Json::Kind::array);
  if (groups.items.size() > static_cast<std::size_t>(balcal::max_design_groups))
    f.fail(groups, f.name("groups"),
           fmt::format("{} groups, at most {}", groups.items.size(), balcal::max_design_groups));
  stored.group_count = static_cast<int>(groups.items.size());
  for (std::size_t g = 0; g < groups.items.size(); ++g) {
    const Fields gf(groups.items[g], source, fmt::format("{}.groups[{}]", f.path(), g));
    stored.groups[g] = read_matrix(gf, "matrix");
    stored.group_condition[g] = gf.number_or_null("condition");
    stored.group_relative_det[g] = gf.number_or_null("relative_det");
  }
  const balcal::CalibrationResult<double> checked = balcal::correction_from_matrices(stored);
  if (!checked.ok()) {
    throw InputError(
        source, value.line, f.path(),
        "the correction fails calibrate's checks: " +
            describe_calibration_failure(checked.status, checked.group, -1, checked.figure));
  }
  // The combined matrix is the groups' mean as calibrate computes it: a file whose mean and
  // groups disagree was edited by hand or damaged.
  if (stored.rule != balcal::CombineRule::least_squares &&
      !same_bits(checked.correction->matrix(), stored.matrix)) {
    f.fail(f.get("matrix", Json::Kind::array), f.name("matrix"),
           "differs from the mean of the group matrices (the file was edited or damaged)");
  }
  set.correction = *checked.correction;
  if (set_fields.has("in_sample") &&
      set_fields.object().find("in_sample")->kind != Json::Kind::null) {
    const Fields s(set_fields.get("in_sample", Json::Kind::object), source,
                   set_fields.name("in_sample"));
    balcal::ErrorStats<double> e;
    e.point_count = static_cast<int>(s.number("points"));
    e.inclination_error_deg = read_series(s, "inclination_error_deg");
    e.toolface_error_deg = read_series(s, "toolface_error_deg");
    set.in_sample = e;
  }
  return set;
}

}  // namespace

std::string utc_now_iso8601() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return buffer;
}

namespace {

/// A file's provenance and identity, without sets.
CalibrationFile file_header(Method method, const CalibrationFileInfo& info) {
  CalibrationFile file;
  file.balcal_version = balcal::version_string;
  file.method = std::string(method_name(method));
  file.unit = info.unit;
  file.serial = info.serial;
  file.created_utc = info.created_utc.empty() ? utc_now_iso8601() : info.created_utc;
  for (const std::string& s : info.sources) file.sources.push_back({s, sha256_file_hex(s)});
  return file;
}

/// Appends the sets `method` calibrated in `evaluation` to `file` (filed under `temperature_c`)
/// and sets the file's rule. Throws InputError when the method calibrated no set.
void append_sets(CalibrationFile& file, const Evaluation& evaluation, Method method,
                 std::optional<double> temperature_c) {
  const std::size_t m = evaluated_method_index(evaluation, method);
  std::size_t added = 0;
  for (std::size_t s = 0; s < evaluation.set_inclinations_deg.size(); ++s) {
    const MethodSetResult& r = evaluation.at(m, s);
    if (!r.available || !r.correction) continue;
    file.sets.push_back({r.set_inclination_deg, r.calibration_inclination_deg, *r.correction,
                         r.stats, temperature_c});
    ++added;
  }
  if (added == 0) {
    throw InputError(
        evaluation.source, 0, "",
        fmt::format("{} cannot calibrate any set{}: {}", method_name(method),
                    temperature_c ? fmt::format(" at {} °C", format_shortest(*temperature_c)) : "",
                    evaluation.at(m, 0).unavailable_reason));
  }
  file.rule = balcal::to_string(file.sets.front().correction.rule());
}

}  // namespace

CalibrationFile make_calibration_file(const Evaluation& evaluation, Method method,
                                      const CalibrationFileInfo& info) {
  CalibrationFile file = file_header(method, info);
  append_sets(file, evaluation, method, std::nullopt);
  return file;
}

CalibrationFile make_calibration_file(const std::vector<TemperatureEvaluation>& by_temperature,
                                      Method method, const CalibrationFileInfo& info,
                                      double tolerance_c) {
  if (by_temperature.size() > static_cast<std::size_t>(max_calibration_temperatures)) {
    throw InputError(by_temperature.front().evaluation.source, 0, "",
                     fmt::format("{} calibration temperatures, at most {} (a larger "
                                 "`temperature_tolerance_c` groups nearer temperatures together)",
                                 by_temperature.size(), max_calibration_temperatures));
  }
  CalibrationFile file = file_header(method, info);
  file.format_version = calibration_file_version_with_temperature;
  file.temperature_tolerance_c = tolerance_c;
  for (const TemperatureEvaluation& t : by_temperature) {
    file.temperature_grid_c.push_back(t.temperature_c);
    append_sets(file, t.evaluation, method, t.temperature_c);
  }
  return file;
}

CalibrationFile make_calibration_file(const balcal::Correction<double>& correction, Method method,
                                      const CalibrationFileInfo& info) {
  CalibrationFile file = file_header(method, info);
  file.sets.push_back({0.0, 0.0, correction, std::nullopt});
  file.rule = balcal::to_string(correction.rule());
  return file;
}

/// The "apply" field: how a reader applies the file's matrices.
constexpr std::string_view apply_text =
    "G = C*M with M = (ax, ay, az) the raw reading in 'unit'; matrices are row-major. One set: "
    "its C. Several: interpolate each group matrix linearly in inclination between the sets "
    "around the tool's inclination, solved iteratively from the mid-range matrices "
    "(balcal::solve(CorrectionTable, M)); outside the table, the end set's. Sector rule: the "
    "group whose toolface sector [origin + g*width, origin + (g+1)*width) holds the toolface "
    "of the combined matrix (mean of the groups) times M. Blend rule: within "
    "blend_half_width_deg of a sector edge the two neighbouring group matrices are blended "
    "(docs/methods.md).";

void write_calibration_file(std::ostream& out, const CalibrationFile& file) {
  JsonWriter json(out);
  json.begin_object();
  json.key("format").string(calibration_file_format);
  json.key("format_version").integer(file.format_version);
  json.key("balcal_version").string(file.balcal_version);
  json.key("method").string(file.method);
  json.key("rule").string(file.rule);
  json.key("unit").string(file.unit);
  if (!file.temperature_grid_c.empty()) {
    json.key("temperature_grid_c").numbers(file.temperature_grid_c);
    json.key("temperature_tolerance_c").number(file.temperature_tolerance_c);
    if (file.temperature_polynomial_degree > 0)
      json.key("temperature_polynomial_degree").integer(file.temperature_polynomial_degree);
  }
  std::string apply = std::string(apply_text);
  if (!file.temperature_grid_c.empty()) {
    apply +=
        " Temperature grid: the sets of each grid temperature (temperature_c, degrees C) form a "
        "table over inclination; ";
    apply += file.temperature_polynomial_degree == 0
                 ? "between two grid temperatures each group matrix is interpolated linearly in "
                   "temperature at the reading's temperature"
                 : "at the reading's temperature each group matrix element is the least-squares "
                   "polynomial of degree temperature_polynomial_degree over all grid "
                   "temperatures, in x = (t - (T_first + T_last)/2) / ((T_last - T_first)/2)";
    apply +=
        ", outside the grid the end temperature's (clamped; balcal::solve(TemperatureTable, M, "
        "t)).";
  }
  json.key("apply").string(apply);
  json.key("serial").string(file.serial);
  json.key("created_utc").string(file.created_utc);
  json.key("sources").begin_array();
  for (const CalibrationFileSource& s : file.sources) {
    json.begin_object();
    json.key("file").string(s.file);
    json.key("sha256").string(s.sha256);
    json.end_object();
  }
  json.end_array();
  json.key("sets").begin_array();
  for (const CalibrationFileSet& set : file.sets) {
    const balcal::Correction<double>& c = set.correction;
    json.begin_object();
    json.key("set_inclination_deg").number(set.set_inclination_deg);
    if (set.temperature_c) json.key("temperature_c").number(*set.temperature_c);
    json.key("correction");
    write_correction_json(json, c, set.calibration_inclination_deg);
    json.key("in_sample");
    if (set.in_sample) {
      json.begin_object();
      json.key("points").integer(set.in_sample->point_count);
      json.key("inclination_error_deg");
      write_series(json, set.in_sample->inclination_error_deg);
      json.key("toolface_error_deg");
      write_series(json, set.in_sample->toolface_error_deg);
      json.end_object();
    } else {
      json.null();
    }
    json.end_object();
  }
  json.end_array();
  json.end_object();
  out << '\n';
}

CalibrationFile parse_calibration_file(std::string_view text, const std::string& source) {
  const Json doc = JsonParser(text, source).parse_document();
  const Json* format = doc.find("format");
  if (doc.kind != Json::Kind::object || format == nullptr || format->kind != Json::Kind::string ||
      format->text != calibration_file_format) {
    throw InputError(source, doc.line, "format",
                     fmt::format("not a balcal calibration file (expected \"format\": \"{}\")",
                                 calibration_file_format));
  }
  const Fields f(doc, source, "");
  CalibrationFile file;
  const Json& version = f.get("format_version", Json::Kind::number);
  if (version.number != std::floor(version.number) || version.number < 1 || version.number > 1e9) {
    f.fail(version, "format_version", "unknown format version " + version.text);
  }
  file.format_version = static_cast<int>(version.number);
  if (file.format_version > calibration_file_version) {
    f.fail(version, "format_version",
           fmt::format("format version {} is newer than this balcal {} reads (version {}): use "
                       "a newer balcal",
                       file.format_version, balcal::version_string, calibration_file_version));
  }
  file.balcal_version = f.string("balcal_version");
  file.method = f.string("method");
  file.rule = f.string("rule");
  file.unit = f.string("unit");
  if (file.unit.empty()) f.fail(f.get("unit", Json::Kind::string), "unit", "empty unit");
  file.serial = f.string("serial");
  file.created_utc = f.string("created_utc");
  const Json& sources = f.get("sources", Json::Kind::array);
  for (std::size_t i = 0; i < sources.items.size(); ++i) {
    const Fields s(sources.items[i], source, fmt::format("sources[{}]", i));
    file.sources.push_back({s.string("file"), s.string("sha256")});
  }
  if (file.format_version >= 2 && f.has("temperature_grid_c")) {
    const Json& grid = f.get("temperature_grid_c", Json::Kind::array);
    if (grid.items.size() < 2 ||
        grid.items.size() > static_cast<std::size_t>(max_calibration_temperatures))
      f.fail(grid, "temperature_grid_c",
             fmt::format("{} temperatures: expected 2 to {}", grid.items.size(),
                         max_calibration_temperatures));
    for (std::size_t i = 0; i < grid.items.size(); ++i) {
      const Json& t = grid.items[i];
      if (t.kind != Json::Kind::number || !std::isfinite(t.number))
        f.fail(t, "temperature_grid_c", fmt::format("item {}: expected a finite number", i + 1));
      if (!file.temperature_grid_c.empty() && !(t.number > file.temperature_grid_c.back()))
        f.fail(t, "temperature_grid_c", "temperatures not strictly increasing");
      file.temperature_grid_c.push_back(t.number);
    }
    file.temperature_tolerance_c = f.number("temperature_tolerance_c");
    if (file.format_version >= 3) {
      const Json& degree = f.get("temperature_polynomial_degree", Json::Kind::number);
      const auto count = static_cast<double>(file.temperature_grid_c.size());
      if (degree.number != std::floor(degree.number) || degree.number < 1 ||
          degree.number > balcal::max_temperature_polynomial_degree || degree.number >= count)
        f.fail(degree, "temperature_polynomial_degree",
               fmt::format("expected a whole number from 1 to {} and below the {} grid "
                           "temperatures, got {}",
                           balcal::max_temperature_polynomial_degree, count, degree.text));
      file.temperature_polynomial_degree = static_cast<int>(degree.number);
    }
  }
  const Json& sets = f.get("sets", Json::Kind::array);
  if (sets.items.empty()) f.fail(sets, "sets", "no calibration set");
  for (std::size_t i = 0; i < sets.items.size(); ++i)
    file.sets.push_back(read_set(sets.items[i], source, i, file.rule, file.temperature_grid_c));
  for (const double t : file.temperature_grid_c) {
    if (std::none_of(file.sets.begin(), file.sets.end(),
                     [t](const CalibrationFileSet& s) { return *s.temperature_c == t; }))
      f.fail(f.get("temperature_grid_c", Json::Kind::array), "temperature_grid_c",
             fmt::format("no set at {} °C", format_shortest(t)));
  }
  return file;
}

CalibrationFile read_calibration_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, "", "cannot open the file for reading");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw std::runtime_error(path + ": read error");
  return parse_calibration_file(text.str(), path);
}

bool looks_like_calibration_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char c = 0;
  int seen = 0;
  while (in.get(c)) {
    const auto u = static_cast<unsigned char>(c);
    if (seen < 3 && (u == 0xEF || u == 0xBB || u == 0xBF)) {
      ++seen;
      continue;
    }
    if (c == ' ' || c == '\t' || c == '\r' || c == '\n') continue;
    return c == '{';
  }
  return false;
}

void require_unit(const CalibrationFile& file, const std::string& path,
                  const std::string& declared_unit) {
  if (declared_unit == file.unit) return;
  throw InputError(path, 0, "unit",
                   fmt::format("the calibration is for readings in '{}', the log is declared in "
                               "'{}' (`unit`; default {}): convert the log or give `unit` {}",
                               file.unit, declared_unit, default_reading_unit, file.unit));
}

namespace {

/// Adds set `i` of the file at `path` to `table`; the same calibration listed for several sets
/// (--cal-inclination X) joins once. `at` names the set's temperature in messages ("" without a
/// grid). Throws InputError naming the set.
void add_set(AppCorrectionTable& table, const CalibrationFileSet& s, std::size_t i,
             const std::string& path, const std::string& at) {
  const balcal::TableStatus status = table.add(s.calibration_inclination_deg, s.correction);
  if (status == balcal::TableStatus::duplicate_inclination) {
    int k = 0;
    while (table.inclination_deg(k) != s.calibration_inclination_deg) ++k;
    if (!same_correction(table.correction(k), s.correction)) {
      throw InputError(path, 0, fmt::format("sets[{}]", i),
                       fmt::format("two different corrections calibrated at {}{}°", at,
                                   format_shortest(s.calibration_inclination_deg)));
    }
    return;
  }
  if (status != balcal::TableStatus::ok) {
    throw InputError(path, 0, fmt::format("sets[{}]", i),
                     std::string("cannot join the correction table: ") + balcal::to_string(status));
  }
}

}  // namespace

std::unique_ptr<AppCorrectionTable> make_correction_table(const CalibrationFile& file,
                                                          const std::string& path) {
  if (!file.temperature_grid_c.empty()) {
    throw InputError(path, 0, "temperature_grid_c",
                     "the calibration has a temperature axis (a temperature grid): "
                     "make_temperature_table() reads it");
  }
  auto table = std::make_unique<AppCorrectionTable>();
  for (std::size_t i = 0; i < file.sets.size(); ++i) add_set(*table, file.sets[i], i, path, "");
  return table;
}

std::unique_ptr<AppTemperatureTable> make_temperature_table(const CalibrationFile& file,
                                                            const std::string& path) {
  if (file.temperature_grid_c.empty())
    throw InputError(path, 0, "temperature_grid_c", "the calibration has no temperature grid");
  auto table = std::make_unique<AppTemperatureTable>();
  for (const double t : file.temperature_grid_c) {
    // The grid temperature's sets as a table over inclination (large: not on the stack), then
    // that table's entries.
    const auto row = std::make_unique<AppCorrectionTable>();
    const std::string at = fmt::format("{} °C and ", format_shortest(t));
    for (std::size_t i = 0; i < file.sets.size(); ++i) {
      if (*file.sets[i].temperature_c == t) add_set(*row, file.sets[i], i, path, at);
    }
    for (int k = 0; k < row->size(); ++k) {
      const balcal::TemperatureTableStatus status =
          table->add(t, row->inclination_deg(k), row->correction(k));
      if (status != balcal::TemperatureTableStatus::ok) {
        throw InputError(path, 0, "temperature_grid_c",
                         fmt::format("{} °C: cannot join the temperature table: {}",
                                     format_shortest(t), balcal::to_string(status)));
      }
    }
  }
  if (file.temperature_polynomial_degree > 0) {
    const balcal::TemperatureFitStatus status =
        table->use_polynomial(file.temperature_polynomial_degree);
    if (status != balcal::TemperatureFitStatus::ok)
      throw InputError(path, 0, "temperature_polynomial_degree", balcal::to_string(status));
  }
  return table;
}

void set_temperature_polynomial(CalibrationFile& file, int degree, const std::string& field) {
  if (file.temperature_grid_c.empty()) {
    if (degree == 0) return;
    throw InputError(field, 0, "",
                     "a polynomial in temperature needs turntable data at two or more soak "
                     "temperatures (a temperature_c column), and this data has one or none");
  }
  const int count = static_cast<int>(file.temperature_grid_c.size());
  if (degree < 0 || degree > balcal::max_temperature_polynomial_degree || degree >= count) {
    throw InputError(field, 0, "",
                     fmt::format("a polynomial of degree {} needs at least {} calibration "
                                 "temperatures, and the data has {}",
                                 degree, degree + 1, count));
  }
  file.temperature_polynomial_degree = degree;
  file.format_version =
      degree > 0 ? calibration_file_version : calibration_file_version_with_temperature;
}

const CalibrationFileSet& nearest_set(const CalibrationFile& file, double inclination_deg) {
  return *std::min_element(
      file.sets.begin(), file.sets.end(),
      [inclination_deg](const CalibrationFileSet& a, const CalibrationFileSet& b) {
        return std::abs(a.calibration_inclination_deg - inclination_deg) <
               std::abs(b.calibration_inclination_deg - inclination_deg);
      });
}

}  // namespace balcal::app
