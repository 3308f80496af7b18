/// \file shortest_text.cpp
/// Shortest round-trip text of a number (shortest_text.hpp).

#include "io/shortest_text.hpp"

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>

#include <fmt/format.h>

namespace balcal::app {
namespace {

/// "00" "01" ... "99": two digits at a time.
constexpr std::array<char, 200> kDigitPairs = [] {
  std::array<char, 200> t{};
  for (int i = 0; i < 100; ++i) {
    t[static_cast<std::size_t>(2 * i)] = static_cast<char>('0' + i / 10);
    t[static_cast<std::size_t>(2 * i + 1)] = static_cast<char>('0' + i % 10);
  }
  return t;
}();

constexpr std::array<std::uint64_t, 20> kPow10 = [] {
  std::array<std::uint64_t, 20> t{};
  t[0] = 1;
  for (std::size_t i = 1; i < t.size(); ++i) t[i] = 10 * t[i - 1];
  return t;
}();

/// Decimal digits of v ≥ 1 (log10 from the bit width, then one comparison).
[[nodiscard]] int digit_count(std::uint64_t v) noexcept {
  const int guess = (static_cast<int>(std::bit_width(v)) * 1233) >> 12;  // ≈ log10(2)·bits
  return guess + (v >= kPow10[static_cast<std::size_t>(guess)] ? 1 : 0);
}

void put_pair(char* out, std::uint64_t v) noexcept {
  std::memcpy(out, &kDigitPairs[static_cast<std::size_t>(2 * v)], 2);
}

/// The 8 digits of v < 10⁸, zero-padded, as ASCII in one word, the first digit in the lowest
/// byte: computed side by side (two halves of 4 digits, then pairs, then single digits).
[[nodiscard]] std::uint64_t ascii_8_digits(std::uint64_t v) noexcept {
  const std::uint64_t halves = v / 10000 | (v % 10000) << 32;
  const std::uint64_t high2 = (halves * 10486 >> 20) & 0x0000007F0000007FULL;  // /100 each half
  const std::uint64_t pairs = (halves - 100 * high2) << 16 | high2;
  const std::uint64_t tens = (pairs * 103 >> 10) & 0x000F000F000F000FULL;  // /10 in each pair
  return (tens | (pairs - 10 * tens) << 8) + 0x3030303030303030ULL;
}

/// The 8 digits of v < 10⁸, zero-padded, at [out, out + 8).
void put_8_digits(char* out, std::uint64_t v) noexcept {
  const std::uint64_t text = ascii_8_digits(v);
  std::memcpy(out, &text, 8);
}

/// The m ≤ 8 digits of x < 10^m, zero-padded, at [out, out + m); writes 8 bytes. Returns them
/// as ASCII, the first in the lowest byte.
std::uint64_t put_head(char* out, std::uint64_t x, int m) noexcept {
  const std::uint64_t text = ascii_8_digits(x) >> (8 * (8 - m));
  std::memcpy(out, &text, 8);
  return text;
}

/// The m ≤ 8 digits of x < 10^m, zero-padded, at [out, out + m).
void put_short(char* out, std::uint64_t x, int m) noexcept {
  char* end = out + m;
  for (; m >= 2; m -= 2, x /= 100) {
    end -= 2;
    put_pair(end, x % 100);
  }
  if (m == 1) end[-1] = static_cast<char>('0' + x);
}

/// The n digits of v (n = digit_count(v)) at [out, out + n), 8 at a time, written where they
/// belong; writes up to 8 bytes more (scratch, at most max_shortest_chars in all). Returns the
/// first min(n, 8) digits as ASCII, the first in the lowest byte.
std::uint64_t put_digits(char* out, std::uint64_t v, int n) noexcept {
  if (n <= 8) return put_head(out, v, n);
  int m = n - 8;  // digits before the last 8
  std::uint64_t first = 0;
  if (n > 16) {
    m = n - 16;
    first = put_head(out, v / 10000000000000000u, m);
    v %= 10000000000000000u;
    const std::uint64_t next = ascii_8_digits(v / 100000000);
    std::memcpy(out + m, &next, 8);
    put_8_digits(out + m + 8, v % 100000000);
    return first | next << (8 * m);
  }
  first = put_head(out, v / 100000000, m);
  const std::uint64_t last = ascii_8_digits(v % 100000000);
  std::memcpy(out + m, &last, 8);
  return m == 8 ? first : first | last << (8 * m);
}

template <class Scalar>
char* write_shortest_of(char* out, Scalar value) {
  if (!std::isfinite(value)) return fmt::format_to(out, "{}", value);
  if (std::signbit(value)) {
    *out++ = '-';
    value = -value;
  }
  if (value == 0) {
    *out++ = '0';
    return out;
  }
  const auto decimal = fmt::detail::dragonbox::to_decimal(value);
  const auto significand = static_cast<std::uint64_t>(decimal.significand);
  const int n = digit_count(significand);
  const int exponent = decimal.exponent;  // value = significand · 10^exponent
  const int leading = exponent + n - 1;   // decimal exponent of the leading digit
  if (leading < -4 || leading >= 16) {    // d.ddde±XX
    out[0] = static_cast<char>(put_digits(out + 1, significand, n));
    if (n > 1) out[1] = '.';
    out += n > 1 ? n + 1 : 1;
    *out++ = 'e';
    *out++ = leading < 0 ? '-' : '+';
    const int e = leading < 0 ? -leading : leading;
    const int e_digits = e >= 100 ? digit_count(static_cast<std::uint64_t>(e)) : 2;  // "e-05"
    put_short(out, static_cast<std::uint64_t>(e), e_digits);
    return out + e_digits;
  }
  if (exponent >= 0) {  // 1234e5 -> 123400000
    put_digits(out, significand, n);
    std::memset(out + n, '0', static_cast<std::size_t>(exponent));
    return out + n + exponent;
  }
  const int integral = n + exponent;
  if (integral > 0) {  // 1234e-2 -> 12.34: the digits one place on, the integral ones moved back
    std::uint64_t first = put_digits(out + 1, significand, n);
    if (integral <= 8) {  // from the register: bytes read back from a wider store would wait
      for (int i = 0; i < integral; ++i, first >>= 8) out[i] = static_cast<char>(first);
    } else {
      for (int i = 0; i < integral; ++i) out[i] = out[i + 1];
    }
    out[integral] = '.';
    return out + n + 1;
  }
  *out++ = '0';  // 1234e-6 -> 0.001234
  *out++ = '.';
  std::memset(out, '0', static_cast<std::size_t>(-integral));
  out += -integral;
  put_digits(out, significand, n);
  return out + n;
}

}  // namespace

char* write_shortest(char* out, double value) { return write_shortest_of(out, value); }
char* write_shortest(char* out, float value) { return write_shortest_of(out, value); }

std::string format_fixed(double value, int decimals) {
  if (!std::isfinite(value)) return "n/a";
  std::string s = fmt::format("{:.{}f}", value, decimals);
  if (s.front() == '-' && s.find_first_not_of("0.", 1) == std::string::npos) s.erase(0, 1);
  return s;
}

std::string format_shortest(double value, std::string_view non_finite) {
  if (!std::isfinite(value)) return std::string(non_finite);
  std::array<char, max_shortest_chars> text{};
  return std::string(text.data(), write_shortest(text.data(), value));
}

}  // namespace balcal::app
