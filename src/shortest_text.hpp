#pragma once
/// \file shortest_text.hpp
/// The app's one text form of a number: the shortest decimal that reads back to the same double
/// (or float), fmt's "{}" byte for byte — fixed notation when the leading digit's decimal
/// exponent is in [−4, 16), else d.ddde±XX — with Dragonbox's digits (fmt's to_decimal) written
/// straight into the caller's buffer.

#include <cstddef>

namespace balcal::app {

/// Room a caller leaves for one number ("-2.2250738585072014e-308" is 24 bytes).
inline constexpr std::size_t max_shortest_chars = 32;

/// Writes the shortest text of `value` at `out` and returns its end. The digits are stored 8 at a
/// time: bytes after the end, within max_shortest_chars of `out`, may be overwritten too (the
/// caller leaves max_shortest_chars bytes of room). Non-finite values are written as fmt writes
/// them ("nan", "inf", "-inf").
char* write_shortest(char* out, double value);
char* write_shortest(char* out, float value);

}  // namespace balcal::app
