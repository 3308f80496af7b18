/// \file shortest_text.cpp
/// Shortest round-trip text of a number (shortest_text.hpp).

#include "shortest_text.hpp"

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

/// The 8 digits of v < 10⁸, zero-padded, at [out, out + 8): four independent pairs.
void put_8_digits(char* out, std::uint64_t v) noexcept {
  const std::uint64_t high = v / 10000;
  const std::uint64_t low = v % 10000;
  put_pair(out, high / 100);
  put_pair(out + 2, high % 100);
  put_pair(out + 4, low / 100);
  put_pair(out + 6, low % 100);
}

/// The 20 digits of v, zero-padded, at [out, out + 20).
void put_20_digits(char* out, std::uint64_t v) noexcept {
  const std::uint64_t top = v / 10000000000000000u;  // < 1845
  const std::uint64_t rest = v % 10000000000000000u;
  put_pair(out, top / 100);
  put_pair(out + 2, top % 100);
  put_8_digits(out + 4, rest / 100000000);
  put_8_digits(out + 12, rest % 100000000);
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
  std::array<char, 20> padded;
  put_20_digits(padded.data(), significand);
  const char* const digits = padded.data() + (20 - n);
  if (leading < -4 || leading >= 16) {
    *out++ = digits[0];
    if (n > 1) {
      *out++ = '.';
      std::memcpy(out, digits + 1, static_cast<std::size_t>(n - 1));
      out += n - 1;
    }
    *out++ = 'e';
    *out++ = leading < 0 ? '-' : '+';
    const int e = leading < 0 ? -leading : leading;
    const int e_digits = e >= 100 ? digit_count(static_cast<std::uint64_t>(e)) : 2;  // "e-05"
    std::array<char, 20> e_padded;
    put_20_digits(e_padded.data(), static_cast<std::uint64_t>(e));
    std::memcpy(out, e_padded.data() + (20 - e_digits), static_cast<std::size_t>(e_digits));
    return out + e_digits;
  }
  if (exponent >= 0) {  // 1234e5 -> 123400000
    std::memcpy(out, digits, static_cast<std::size_t>(n));
    std::memset(out + n, '0', static_cast<std::size_t>(exponent));
    return out + n + exponent;
  }
  const int integral = n + exponent;
  if (integral > 0) {  // 1234e-2 -> 12.34
    std::memcpy(out, digits, static_cast<std::size_t>(integral));
    out += integral;
    *out++ = '.';
    std::memcpy(out, digits + integral, static_cast<std::size_t>(n - integral));
    return out + (n - integral);
  }
  *out++ = '0';  // 1234e-6 -> 0.001234
  *out++ = '.';
  std::memset(out, '0', static_cast<std::size_t>(-integral));
  out += -integral;
  std::memcpy(out, digits, static_cast<std::size_t>(n));
  return out + n;
}

}  // namespace

char* write_shortest(char* out, double value) { return write_shortest_of(out, value); }
char* write_shortest(char* out, float value) { return write_shortest_of(out, value); }

}  // namespace balcal::app
