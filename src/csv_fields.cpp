#include "csv_fields.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <system_error>

#include "input_error.hpp"

namespace balcal::app::csv {
namespace {

[[nodiscard]] bool is_space(char c) noexcept { return c == ' ' || c == '\t'; }

}  // namespace

std::string_view trim(std::string_view s) noexcept {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

void split(std::string_view line, std::vector<std::string_view>& out) {
  out.clear();
  for (;;) {
    const auto comma = line.find(',');
    out.push_back(trim(line.substr(0, comma)));
    if (comma == std::string_view::npos) return;
    line.remove_prefix(comma + 1);
  }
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

}  // namespace balcal::app::csv
