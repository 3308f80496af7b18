#pragma once
/// \file json_writer.hpp
/// The app's one JSON writer: the `stats` and `design` reports, the calibration export and the
/// calibration file.

#include <cstddef>
#include <initializer_list>
#include <iosfwd>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "balcal/types.hpp"

namespace balcal::app {

/// One member of an object of numbers (JsonWriter::object()): a key and a number, or a whole
/// number written as JsonWriter::integer() writes it.
struct JsonNumber {
  JsonNumber(std::string_view k, double v) noexcept : key(k), value(v) {}
  JsonNumber(std::string_view k, long long v) noexcept : key(k), whole(v), is_whole(true) {}
  JsonNumber(std::string_view k, int v) noexcept : JsonNumber(k, static_cast<long long>(v)) {}
  JsonNumber(std::string_view k, std::size_t v) noexcept
      : JsonNumber(k, static_cast<long long>(v)) {}

  std::string_view key;
  double value = 0;
  long long whole = 0;
  bool is_whole = false;
};

/// Writes JSON with a 2-space indent, in the order of the calls (stable key order). Strings are
/// escaped per RFC 8259; non-finite numbers are written as null. Arrays begun with
/// `inline_array = true` print their elements on one line (for matrix rows).
/// Misuse (a value where a key is due, unbalanced end calls) is a programming error: asserted.
class JsonWriter {
 public:
  explicit JsonWriter(std::ostream& out) : out_(out) {}

  JsonWriter& begin_object();
  JsonWriter& end_object();
  JsonWriter& begin_array(bool inline_array = false);
  JsonWriter& end_array();
  /// The key of the next value; only inside an object.
  JsonWriter& key(std::string_view name);
  JsonWriter& string(std::string_view value);
  JsonWriter& number(double value);
  JsonWriter& integer(long long value);
  JsonWriter& boolean(bool value);
  JsonWriter& null();
  /// An object of these members, in this order (a counter, a statistic's figures).
  JsonWriter& object(std::initializer_list<JsonNumber> members);
  /// `values` as an array on one line.
  JsonWriter& numbers(std::span<const double> values);
  /// A 3×3 matrix as row-major nested arrays, one row per line.
  JsonWriter& matrix(const balcal::Matrix3<double>& m);

  /// `s` quoted and escaped as a JSON string.
  [[nodiscard]] static std::string quote(std::string_view s);

 private:
  struct Level {
    bool array = false;
    bool inline_array = false;
    int count = 0;
  };
  void before_value();
  void newline_indent();

  std::ostream& out_;
  std::vector<Level> stack_;
  bool key_pending_ = false;
};

}  // namespace balcal::app
