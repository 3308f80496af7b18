#pragma once
/// \file text_table.hpp
/// The aligned text and GitHub-markdown tables of the reports (`balcal stats`, report.hpp, and
/// `balcal design`, design_report.hpp; docs/output.md, docs/design.md).

#include <cstddef>
#include <iosfwd>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace balcal::app {

/// Display width of UTF-8 text: its code points (the reports use no wide characters).
[[nodiscard]] std::size_t display_width(std::string_view s) noexcept;

/// One line of text: control characters (newlines in a reason) become spaces.
[[nodiscard]] std::string one_line(std::string_view s);

/// A set or calibration inclination in a report cell, degrees with 3 decimals ("0.612").
[[nodiscard]] std::string inclination_text(double inclination_deg);

/// " at 25 °C" for a title or label, "" without a temperature.
[[nodiscard]] std::string at_temperature(std::optional<double> temperature_c);

/// A table: a title, a header, rows of cells or rows whose first cell is followed by one message
/// spanning the rest, and notes below. Columns are right-aligned unless marked left-aligned.
struct TextTable {
  struct Row {
    std::vector<std::string> cells;
    std::string span;  ///< non-empty: cells holds the first cell only, span fills the rest
  };
  std::string title;
  std::vector<std::string> header;
  std::vector<bool> left_aligned;  ///< per column; a column past its end is right-aligned
  std::vector<Row> rows;
  std::vector<std::string> notes;
  /// Text: trailing spaces of the header and row lines are cut.
  bool trim_line_ends = false;
  /// Markdown: cells and notes made one line with "|" escaped (otherwise written as they are).
  bool escape_markdown = true;

  /// Appends a column.
  void column(std::string name, bool left = false);
  /// Appends a row of cells, one per column.
  void row(std::vector<std::string> cells);
};

/// The title line, the columns two spaces apart and padded to their widest cell, the notes
/// indented by two spaces, and a blank line.
void write_text_table(std::ostream& out, const TextTable& table);

/// A "### " title, the table with its alignment row, the notes as a list, and a blank line.
void write_markdown_table(std::ostream& out, const TextTable& table);

}  // namespace balcal::app
