/// \file text_table.cpp
/// Text and markdown tables of the reports (text_table.hpp).

#include "report/text_table.hpp"

#include <algorithm>
#include <ostream>

#include <fmt/format.h>

#include "io/shortest_text.hpp"

namespace balcal::app {

std::size_t display_width(std::string_view s) noexcept {
  return static_cast<std::size_t>(std::count_if(
      s.begin(), s.end(), [](char c) { return (static_cast<unsigned char>(c) & 0xC0) != 0x80; }));
}

std::string one_line(std::string_view s) {
  std::string r(s);
  for (char& c : r) {
    if (static_cast<unsigned char>(c) < 0x20) c = ' ';
  }
  return r;
}

void TextTable::column(std::string name, bool left) {
  header.push_back(std::move(name));
  left_aligned.resize(header.size() - 1, false);
  left_aligned.push_back(left);
}

void TextTable::row(std::vector<std::string> cells) { rows.push_back({std::move(cells), {}}); }

namespace {

bool is_left(const TextTable& t, std::size_t c) {
  return c < t.left_aligned.size() && t.left_aligned[c];
}

}  // namespace

void write_text_table(std::ostream& out, const TextTable& t) {
  std::vector<std::size_t> widths(t.header.size(), 0);
  for (std::size_t c = 0; c < t.header.size(); ++c) widths[c] = display_width(t.header[c]);
  for (const TextTable::Row& row : t.rows) {
    for (std::size_t c = 0; c < row.cells.size() && c < widths.size(); ++c) {
      widths[c] = std::max(widths[c], display_width(row.cells[c]));
    }
  }
  out << t.title << '\n';
  const auto write_line = [&](const std::vector<std::string>& cells, std::string_view span) {
    std::string line;
    for (std::size_t c = 0; c < cells.size() && c < widths.size(); ++c) {
      const std::size_t w = display_width(cells[c]);
      const std::string pad(w < widths[c] ? widths[c] - w : 0, ' ');
      line += "  ";
      if (is_left(t, c)) {
        line.append(cells[c]).append(pad);
      } else {
        line.append(pad).append(cells[c]);
      }
    }
    if (!span.empty()) line.append("  ").append(span);
    if (t.trim_line_ends) {
      while (!line.empty() && line.back() == ' ') line.pop_back();
    }
    out << line << '\n';
  };
  write_line(t.header, {});
  for (const TextTable::Row& row : t.rows) write_line(row.cells, row.span);
  for (const std::string& note : t.notes) out << "  " << note << '\n';
  out << '\n';
}

void write_markdown_table(std::ostream& out, const TextTable& t) {
  const auto cell = [&](std::string_view s) {
    if (!t.escape_markdown) return std::string(s);
    std::string r;
    for (char c : one_line(s)) {
      if (c == '|') r += '\\';
      r += c;
    }
    return r;
  };
  out << "### " << t.title << "\n\n|";
  for (const std::string& h : t.header) out << ' ' << cell(h) << " |";
  out << "\n|";
  for (std::size_t c = 0; c < t.header.size(); ++c) out << (is_left(t, c) ? "---|" : "---:|");
  out << '\n';
  for (const TextTable::Row& row : t.rows) {
    out << '|';
    std::size_t c = 0;
    for (; c < row.cells.size(); ++c) out << ' ' << cell(row.cells[c]) << " |";
    if (!row.span.empty()) {
      out << ' ' << cell(row.span) << " |";
      ++c;
    }
    for (; c < t.header.size(); ++c) out << "  |";
    out << '\n';
  }
  if (!t.notes.empty()) {
    out << '\n';
    for (const std::string& note : t.notes) out << "- " << cell(note) << '\n';
  }
  out << '\n';
}

std::string inclination_text(double inclination_deg) { return format_fixed(inclination_deg, 3); }

std::string at_temperature(std::optional<double> temperature_c) {
  return temperature_c ? fmt::format(" at {} °C", format_shortest(*temperature_c)) : "";
}

}  // namespace balcal::app
