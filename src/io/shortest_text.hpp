#pragma once
/// \file shortest_text.hpp
/// The app's one text form of a number: the shortest decimal that reads back to the same double
/// (or float), fmt's "{}" byte for byte — fixed notation when the leading digit's decimal
/// exponent is in [−4, 16), else d.ddde±XX — with Dragonbox's digits (fmt's to_decimal) written
/// straight into the caller's buffer.
/// Also the two string forms built on it: format_shortest() and format_fixed() (fixed decimals).

#include <cstddef>
#include <string>
#include <string_view>

namespace balcal::app {

/// Room a caller leaves for one number ("-2.2250738585072014e-308" is 24 bytes).
inline constexpr std::size_t max_shortest_chars = 32;

/// Writes the shortest text of `value` at `out` and returns its end. The digits are stored 8 at a
/// time: bytes after the end, within max_shortest_chars of `out`, may be overwritten too (the
/// caller leaves max_shortest_chars bytes of room). Non-finite values are written as fmt writes
/// them ("nan", "inf", "-inf").
char* write_shortest(char* out, double value);
char* write_shortest(char* out, float value);

/// Shortest representation that reads back to the same double (write_shortest(), fmt's "{}");
/// `non_finite` when the value is NaN or infinite.
[[nodiscard]] std::string format_shortest(double value, std::string_view non_finite = "");
/// `value` with `decimals` fixed decimals; "n/a" when not finite; "-0.00000" printed as "0.00000".
[[nodiscard]] std::string format_fixed(double value, int decimals);

}  // namespace balcal::app
