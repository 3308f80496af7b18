#include "io/json_writer.hpp"

#include <cassert>
#include <ostream>

#include <fmt/format.h>

#include "io/shortest_text.hpp"

namespace balcal::app {

void JsonWriter::newline_indent() {
  out_ << '\n';
  for (std::size_t i = 0; i < stack_.size(); ++i) out_ << "  ";
}

void JsonWriter::before_value() {
  if (stack_.empty()) return;
  if (key_pending_) {
    key_pending_ = false;
    return;
  }
  Level& level = stack_.back();
  assert(level.array && "JsonWriter: a value inside an object needs a key");
  if (level.count > 0) out_ << ',';
  if (level.inline_array) {
    if (level.count > 0) out_ << ' ';
  } else {
    newline_indent();
  }
  ++level.count;
}

JsonWriter& JsonWriter::begin_object() {
  before_value();
  out_ << '{';
  stack_.push_back({false, false, 0});
  return *this;
}

JsonWriter& JsonWriter::end_object() {
  assert(!stack_.empty() && !stack_.back().array && !key_pending_);
  const Level level = stack_.back();
  stack_.pop_back();
  if (level.count > 0) newline_indent();
  out_ << '}';
  return *this;
}

JsonWriter& JsonWriter::begin_array(bool inline_array) {
  const bool parent_inline = !stack_.empty() && stack_.back().inline_array;
  before_value();
  out_ << '[';
  stack_.push_back({true, inline_array || parent_inline, 0});
  return *this;
}

JsonWriter& JsonWriter::end_array() {
  assert(!stack_.empty() && stack_.back().array);
  const Level level = stack_.back();
  stack_.pop_back();
  if (level.count > 0 && !level.inline_array) newline_indent();
  out_ << ']';
  return *this;
}

JsonWriter& JsonWriter::key(std::string_view name) {
  assert(!stack_.empty() && !stack_.back().array && !key_pending_);
  Level& level = stack_.back();
  if (level.count > 0) out_ << ',';
  newline_indent();
  out_ << quote(name) << ": ";
  ++level.count;
  key_pending_ = true;
  return *this;
}

JsonWriter& JsonWriter::string(std::string_view value) {
  before_value();
  out_ << quote(value);
  return *this;
}

JsonWriter& JsonWriter::number(double value) {
  before_value();
  out_ << format_shortest(value, "null");
  return *this;
}

JsonWriter& JsonWriter::integer(long long value) {
  before_value();
  out_ << value;
  return *this;
}

JsonWriter& JsonWriter::boolean(bool value) {
  before_value();
  out_ << (value ? "true" : "false");
  return *this;
}

JsonWriter& JsonWriter::null() {
  before_value();
  out_ << "null";
  return *this;
}

JsonWriter& JsonWriter::object(std::initializer_list<JsonNumber> members) {
  begin_object();
  for (const JsonNumber& m : members) {
    key(m.key);
    if (m.is_whole)
      integer(m.whole);
    else
      number(m.value);
  }
  return end_object();
}

JsonWriter& JsonWriter::numbers(std::span<const double> values) {
  begin_array(true);
  for (const double v : values) number(v);
  return end_array();
}

JsonWriter& JsonWriter::matrix(const balcal::Matrix3<double>& m) {
  begin_array();
  for (int r = 0; r < 3; ++r) {
    begin_array(true);
    for (int c = 0; c < 3; ++c) number(m(r, c));
    end_array();
  }
  return end_array();
}

std::string JsonWriter::quote(std::string_view s) {
  std::string r = "\"";
  for (char c : s) {
    switch (c) {
      case '"': r += "\\\""; break;
      case '\\': r += "\\\\"; break;
      case '\b': r += "\\b"; break;
      case '\f': r += "\\f"; break;
      case '\n': r += "\\n"; break;
      case '\r': r += "\\r"; break;
      case '\t': r += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          r += fmt::format("\\u{:04x}", static_cast<unsigned>(static_cast<unsigned char>(c)));
        } else {
          r += c;
        }
    }
  }
  return r + '"';
}

}  // namespace balcal::app
