#pragma once
/// \file input_error.hpp
/// The one exception type for bad input files. The app prints what() and exits with code 2.

#include <stdexcept>
#include <string>

namespace balcal::app {

/// Bad input data. what() reads "FILE:LINE: column 'NAME': MESSAGE" (line and column when known),
/// or "METHOD: MESSAGE" style text for errors that are not tied to one line. Bad settings of the
/// app's plain option structs (and functions) are named by their member (e.g. "trials",
/// "set_tolerance_deg") as the file, or in backquotes within a message ("a smaller
/// `set_tolerance_deg` keeps low sets"): apps/ turns them into the command's option names
/// (naming_options(), apps/common.hpp).
class InputError : public std::runtime_error {
 public:
  /// `line` 0 = not tied to a line; `column` empty = not tied to a column.
  InputError(const std::string& file, long line, const std::string& column,
             const std::string& message)
      : std::runtime_error(format(file, line, column, message)),
        file_(file),
        line_(line),
        column_(column),
        message_(message) {}

  [[nodiscard]] const std::string& file() const noexcept { return file_; }
  [[nodiscard]] long line() const noexcept { return line_; }
  [[nodiscard]] const std::string& column() const noexcept { return column_; }
  /// What is wrong, without the file, line and column.
  [[nodiscard]] const std::string& message() const noexcept { return message_; }

 private:
  static std::string format(const std::string& file, long line, const std::string& column,
                            const std::string& message) {
    // Appends only: GCC 12's -Wrestrict misfires on `s += "x" + std::string` at -O3.
    std::string s = file;
    if (line > 0) s.append(":").append(std::to_string(line));
    s.append(": ");
    if (!column.empty()) s.append("column '").append(column).append("': ");
    s.append(message);
    return s;
  }

  std::string file_;
  long line_;
  std::string column_;
  std::string message_;
};

}  // namespace balcal::app
