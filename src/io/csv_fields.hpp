#pragma once
/// \file csv_fields.hpp
/// The field rules shared by the app's CSV readers (the turntable reader, the survey-log reader
/// of `balcal apply`): docs/csv.md. Fields are split at every comma and trimmed of spaces and
/// tabs; numbers are parsed locale-independently; text quoted in messages is shortened and its
/// control bytes escaped.

#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace balcal::app::csv {

/// The UTF-8 byte-order mark, skipped at the start of a file.
inline constexpr std::string_view bom = "\xEF\xBB\xBF";

/// `s` without leading and trailing spaces and tabs.
[[nodiscard]] std::string_view trim(std::string_view s) noexcept;
/// `s` without leading and trailing spaces, tabs, '\r' and '\n': a line from getline(), which
/// leaves a CRLF file's '\r' on it (model files).
[[nodiscard]] std::string_view trim_line(std::string_view s) noexcept;

/// ASCII case-insensitive equality (column, format and method names).
[[nodiscard]] bool equals_ignore_case(std::string_view a, std::string_view b) noexcept;

/// Splits `line` at every comma into trimmed fields (views into `line`), reusing `out`.
void split(std::string_view line, std::vector<std::string_view>& out);

/// The text quoted for a message: at most 40 characters, control bytes and every byte beyond
/// ASCII (a non-breaking space, a byte-order mark) as \xNN, so nothing in it is invisible.
[[nodiscard]] std::string quote(std::string_view s);

/// `s` whole, with the bytes quote() escapes as \xNN (for names from a file put in a message).
[[nodiscard]] std::string escape(std::string_view s);

/// A raw line of a file, as the readers see it (docs/csv.md).
struct Line {
  enum class Kind { blank, comment, content } kind = Kind::blank;
  /// content: the line without its line end (CR) and, on line 1, without a UTF-8 byte-order
  /// mark; comment: everything after the '#', as written; blank: empty.
  std::string_view text;
};

/// Classifies line `line_no` (1-based) of `source`. Throws InputError for a UTF-16 byte-order
/// mark on line 1 (the readers take UTF-8 or ASCII).
[[nodiscard]] Line classify_line(std::string_view raw, long line_no, const std::string& source);

enum class NumberStatus { ok, empty, not_a_number, non_finite, out_of_range };

/// Parses the whole of a trimmed field as a double, locale-independently (std::from_chars).
/// One leading '+' is accepted; "nan"/"inf"/"infinity" parse but are reported non-finite.
[[nodiscard]] NumberStatus parse_number(std::string_view s, double& value) noexcept;

/// The fast path of a data line whose fields are all numbers: true when `line` is exactly
/// out.size() comma-separated plain decimals ([-]digits[.digits], no spaces, no exponent, at
/// most 19 digits), then out holds them, each the value parse_number() gives. False for any
/// other line (the reader then splits and parses it field by field, which also words the error).
[[nodiscard]] bool parse_plain_fields(std::string_view line, std::span<double> out) noexcept;

/// parse_plain_fields() on the line that starts at `p` in [p, end), found in the same pass: when
/// it is exactly out.size() comma-separated plain decimals followed by its line end ('\n', a
/// CR LF, or `end`), out holds them and the return is the start of the next line; else null
/// (the caller then takes the line apart as usual). Such a line is a content line
/// (classify_line) whose text parse_plain_fields() accepts, with the same values.
[[nodiscard]] const char* parse_plain_line(const char* p, const char* end,
                                           std::span<double> out) noexcept;

/// The message for a field that did not parse (docs/csv.md), empty for NumberStatus::ok.
[[nodiscard]] std::string number_error(NumberStatus status, std::string_view field);

/// The optional column of the sensor temperature, °C (docs/csv.md), in turntable files and
/// survey logs.
inline constexpr std::string_view temperature_column = "temperature_c";
/// The temperatures a reading may carry, °C: beyond them a value is a unit mix-up (kelvin,
/// °F) or a broken sensor, not a downhole temperature.
inline constexpr double min_temperature_c = -60;
inline constexpr double max_temperature_c = 300;

/// Parses a temperature_c field: the message for a field that is not a number or lies outside
/// [min_temperature_c, max_temperature_c], empty when `value` holds it.
[[nodiscard]] std::string temperature_error(std::string_view field, double& value);

}  // namespace balcal::app::csv
