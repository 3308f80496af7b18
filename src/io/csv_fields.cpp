#include "io/csv_fields.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <span>
#include <system_error>

#include "io/input_error.hpp"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace balcal::app::csv {
namespace {

[[nodiscard]] bool is_space(char c) noexcept { return c == ' ' || c == '\t'; }

/// A plain decimal at the start of [p, end): [-]digits[.digits] without an exponent, when its
/// digits as an integer w are at most 2⁵³ and it has at most 19 digits: then w and 10^decimals
/// are exact doubles and w / 10^decimals, one IEEE division, is the correctly rounded value, the
/// one std::from_chars gives (Clinger's fast path; leading zeros count as digits, so that w
/// cannot overflow). Returns the end of the number, or null for anything else (the caller then
/// asks std::from_chars).
[[nodiscard, gnu::always_inline]] inline const char* plain_decimal(const char* p,
                                                                   const char* const end,
                                                                   double& value) noexcept {
  static constexpr std::array<double, 23> kPow10{1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                                 1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                                 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
  const bool negative = p != end && *p == '-';
  if (negative) ++p;
  std::uint64_t w = 0;
  int digits = 0;    // at most 19: 19 decimal digits never overflow 64 bits
  int decimals = 0;  // digits after the point
  for (; p != end && static_cast<unsigned char>(*p - '0') <= 9; ++p, ++digits)
    w = 10 * w + static_cast<std::uint64_t>(*p - '0');
  if (p != end && *p == '.') {
    const char* const point = ++p;
    for (; p != end && static_cast<unsigned char>(*p - '0') <= 9; ++p)
      w = 10 * w + static_cast<std::uint64_t>(*p - '0');
    decimals = static_cast<int>(p - point);
    digits += decimals;
  }
  if (digits == 0 || digits > 19 || w > (std::uint64_t{1} << 53)) return nullptr;
  const double magnitude = static_cast<double>(w) / kPow10[static_cast<std::size_t>(decimals)];
  value = negative ? -magnitude : magnitude;
  return p;
}

/// The whole of `s` as a plain decimal (plain_decimal()).
[[nodiscard]] bool parse_plain_decimal(std::string_view s, double& value) noexcept {
  const char* const end = s.data() + s.size();
  return plain_decimal(s.data(), end, value) == end;
}

/// `s` without the leading and trailing characters `space` accepts.
template <class Space>
[[nodiscard]] std::string_view trim_if(std::string_view s, Space space) noexcept {
  while (!s.empty() && space(s.front())) s.remove_prefix(1);
  while (!s.empty() && space(s.back())) s.remove_suffix(1);
  return s;
}

}  // namespace

std::string_view trim(std::string_view s) noexcept { return trim_if(s, is_space); }

std::string_view trim_line(std::string_view s) noexcept {
  return trim_if(s, [](char c) { return is_space(c) || c == '\r' || c == '\n'; });
}

bool equals_ignore_case(std::string_view a, std::string_view b) noexcept {
  const auto lower = [](char c) {
    return c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c;
  };
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(),
                                            [&](char x, char y) { return lower(x) == lower(y); });
}

void split(std::string_view line, std::vector<std::string_view>& out) {
  out.clear();
  const char* const begin = line.data();
  const std::size_t n = line.size();
  const char* field = begin;
  const auto cut = [&](const char* comma) {
    out.push_back(trim(std::string_view(field, static_cast<std::size_t>(comma - field))));
    field = comma + 1;
  };
  std::size_t i = 0;
#if defined(__SSE2__)
  // 16 bytes at a time: the commas of a block as a bit mask (fields are short: a memchr call
  // per field, or a branch per byte, costs more).
  const __m128i comma = _mm_set1_epi8(',');
  for (; i + 16 <= n; i += 16) {
    const __m128i block = _mm_loadu_si128(reinterpret_cast<const __m128i*>(begin + i));
    auto mask = static_cast<unsigned>(_mm_movemask_epi8(_mm_cmpeq_epi8(block, comma)));
    for (; mask != 0; mask &= mask - 1)
      cut(begin + i + static_cast<std::size_t>(std::countr_zero(mask)));
  }
#endif
  for (; i < n; ++i)
    if (begin[i] == ',') cut(begin + i);
  out.push_back(trim(std::string_view(field, static_cast<std::size_t>(begin + n - field))));
}

bool parse_plain_fields(std::string_view line, std::span<double> out) noexcept {
  const char* p = line.data();
  const char* const end = p + line.size();
  for (std::size_t k = 0; k < out.size(); ++k) {
    p = plain_decimal(p, end, out[k]);
    if (p == nullptr) return false;
    if (k + 1 < out.size()) {
      if (p == end || *p != ',') return false;
      ++p;
    }
  }
  return p == end;
}

const char* parse_plain_line(const char* p, const char* const end, std::span<double> out) noexcept {
  for (std::size_t k = 0; k < out.size(); ++k) {
    p = plain_decimal(p, end, out[k]);
    if (p == nullptr || p == end) return k + 1 == out.size() ? p : nullptr;
    const char c = *p++;
    if (c == ',') {
      if (k + 1 < out.size()) continue;
      return nullptr;
    }
    if (k + 1 < out.size()) return nullptr;
    if (c == '\n') return p;
    return c == '\r' && p != end && *p == '\n' ? p + 1 : nullptr;
  }
  return nullptr;
}

std::string quote(std::string_view s) {
  constexpr std::size_t kMax = 40;
  // Appends only: GCC 12's -Wrestrict misfires on `"x" + std::string` at -O3.
  std::string q = "'";
  q.append(escape(s.substr(0, std::min(s.size(), kMax))));
  if (s.size() > kMax) q.append("...");
  q.append("'");
  return q;
}

std::string escape(std::string_view s) {
  std::string q;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c < 0x20 || c >= 0x7F) {  // control bytes and every non-ASCII byte (invisible or ambiguous)
      constexpr std::string_view hex = "0123456789ABCDEF";
      q += "\\x";
      q += hex[c >> 4];
      q += hex[c & 0xF];
    } else {
      q += static_cast<char>(c);
    }
  }
  return q;
}

Line classify_line(std::string_view raw, long line_no, const std::string& source) {
  std::string_view line = raw;
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  if (line_no == 1) {
    if (line.starts_with(bom)) {
      line.remove_prefix(bom.size());
    } else if (line.starts_with("\xFF\xFE") || line.starts_with("\xFE\xFF")) {
      throw InputError(source, 1, "", "the file is UTF-16 encoded; save it as UTF-8 or ASCII");
    }
    // Line 1 is the only place a wrong encoding or line end shows at once (docs/csv.md).
    if (line.size() >= 2 && (line[0] == '\0' || line[1] == '\0')) {
      throw InputError(source, 1, "",
                       "the file starts with NUL bytes: it looks UTF-16 encoded (without a "
                       "byte-order mark); save it as UTF-8 or ASCII");
    }
    if (line.find('\r') != std::string_view::npos) {
      throw InputError(source, 1, "",
                       "line 1 holds a carriage return (CR) inside it: the file's lines end with "
                       "CR only (old Mac line ends); convert them to LF or CRLF");
    }
  }
  const std::string_view content = trim(line);
  if (content.empty()) return {};
  if (content.front() == '#') return {Line::Kind::comment, line.substr(line.find('#') + 1)};
  return {Line::Kind::content, line};
}

NumberStatus parse_number(std::string_view s, double& value) noexcept {
  if (s.empty()) return NumberStatus::empty;
  if (parse_plain_decimal(s, value)) return NumberStatus::ok;
  std::string_view body = s;
  if (body.front() == '+') {
    body.remove_prefix(1);
    if (body.empty() || body.front() == '-' || body.front() == '+')
      return NumberStatus::not_a_number;
  }
  const char* last = body.data() + body.size();
  const auto [ptr, ec] = std::from_chars(body.data(), last, value, std::chars_format::general);
  if (ec == std::errc::invalid_argument || ptr != last) return NumberStatus::not_a_number;
  if (ec == std::errc::result_out_of_range) return NumberStatus::out_of_range;
  if (ec != std::errc{}) return NumberStatus::not_a_number;
  if (!std::isfinite(value)) return NumberStatus::non_finite;
  return NumberStatus::ok;
}

std::string number_error(NumberStatus status, std::string_view field) {
  switch (status) {
    case NumberStatus::ok: return {};
    case NumberStatus::empty: return "empty field (a number is required)";
    case NumberStatus::not_a_number: return "not a number: " + quote(field);
    case NumberStatus::non_finite:
      return "non-finite value " + quote(field) + " (NaN and infinity are not accepted)";
    case NumberStatus::out_of_range:
      return "number " + quote(field) + " is out of the range of a double";
  }
  return "not a number: " + quote(field);
}

std::string temperature_error(std::string_view field, double& value) {
  if (const NumberStatus status = parse_number(field, value); status != NumberStatus::ok)
    return number_error(status, field);
  if (value < min_temperature_c || value > max_temperature_c) {
    return "temperature " + quote(field) +
           " is out of range (-60 to 300 degC: a value in kelvin or degF, or a broken sensor?)";
  }
  return "";
}

}  // namespace balcal::app::csv
