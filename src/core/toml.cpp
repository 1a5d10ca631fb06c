#include "dsrl/core/toml.h"

#include <fmt/format.h>

#include <string>

#include "dsrl/core/error.h"

namespace dsrl {

namespace {

[[noreturn]] void syntax_error(std::string_view source, int line, int column,
                               std::string_view problem) {
  throw ParseError(fmt::format("{}:{}:{}: TOML syntax error: {}", source, line, column, problem),
                   line, column);
}

void check_escape(std::string_view text, std::size_t backslash, std::string_view source, int line,
                  int column) {
  if (backslash + 1 < text.size() && static_cast<unsigned char>(text[backslash + 1]) >= 0x80)
    syntax_error(source, line, column,
                 "a backslash before a non-ASCII character (not an escape)");
  // A line-ending backslash makes toml++ test what follows the blank space for whitespace.
  std::size_t next = backslash + 1;
  const std::string_view blank = " \t\r\n";
  while (next < text.size() && blank.find(text[next]) != std::string_view::npos) ++next;
  if (next > backslash + 1 && next < text.size() && static_cast<unsigned char>(text[next]) >= 0x80)
    syntax_error(source, line, column,
                 "a non-ASCII character right after a line-ending backslash");
}

toml::table parse_or_throw(std::string_view text, std::string_view source) {
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    const auto& where = e.source().begin;
    syntax_error(source, static_cast<int>(where.line), static_cast<int>(where.column),
                 e.description());
  }
}

// A run of 3 to 5 quotes closes a multi-line string: up to two of them belong to its content (TOML
// 1.0). Leaves i on the run's last quote; a longer run is refused as TOML refuses it.
void close_multiline(std::string_view text, std::size_t& i, int& column, std::string_view source,
                     int line) {
  std::size_t run = 0;
  while (i + run < text.size() && text[i + run] == text[i]) ++run;
  if (run > 5)
    syntax_error(source, line, column, "more than five quotes where a multi-line string ends");
  i += run - 1;
  column += static_cast<int>(run) - 1;
}

// Walks the text as TOML's lexer would for strings and comments, and rejects a byte >= 0x80
// anywhere else. Escapes inside basic strings are skipped so that \" does not end one; a backslash
// before a non-ASCII byte is never a TOML escape and is rejected here too (toml++ 3.3 reaches an
// unreachable point on it).
void check_ascii_outside_strings(std::string_view text, std::string_view source) {
  enum class In { code, comment, basic, literal, basic3, literal3 } in = In::code;
  int line = 1, column = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    ++column;
    if (c == '\n') {
      ++line;
      column = 0;
      if (in == In::comment || in == In::basic || in == In::literal) in = In::code;
      continue;
    }
    const bool triple = i + 2 < text.size() && text[i + 1] == c && text[i + 2] == c;
    switch (in) {
      case In::code:
        if (static_cast<unsigned char>(c) >= 0x80)
          syntax_error(source, line, column,
                       "a non-ASCII character outside a string or a comment");
        if (c == '#') in = In::comment;
        if (c == '"') in = triple ? In::basic3 : In::basic;
        if (c == '\'') in = triple ? In::literal3 : In::literal;
        if (triple && (c == '"' || c == '\'')) i += 2, column += 2;
        break;
      case In::comment: break;
      case In::basic:
        if (c == '\\') check_escape(text, i, source, line, column), ++i, ++column;
        else if (c == '"') in = In::code;
        break;
      case In::literal:
        if (c == '\'') in = In::code;
        break;
      case In::basic3:
        if (c == '\\') {
          check_escape(text, i, source, line, column);
          ++i, ++column;
        } else if (c == '"' && triple) {
          close_multiline(text, i, column, source, line), in = In::code;
        }
        break;
      case In::literal3:
        if (c == '\'' && triple) close_multiline(text, i, column, source, line), in = In::code;
        break;
    }
  }
}

}  // namespace

toml::table parse_toml(std::string_view text, std::string_view source) {
  check_ascii_outside_strings(text, source);
  // toml++ 3.3 tests code points for whitespace wherever it is outside a string or a comment, its
  // error paths included, and reaches an unreachable point on some non-ASCII ones. A copy with
  // every non-ASCII byte replaced by 'x' has the same structure; only once it parses does toml++
  // see the text itself, and then it meets those bytes inside strings and comments only.
  std::string ascii(text);
  bool non_ascii = false;
  for (char& c : ascii)
    if (static_cast<unsigned char>(c) >= 0x80) c = 'x', non_ascii = true;
  if (non_ascii) parse_or_throw(ascii, source);
  return parse_or_throw(text, source);
}

std::string toml_string(std::string_view text) {
  std::string out = "\"";
  for (char c : text) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          out += fmt::format("\\u{:04x}", static_cast<int>(c));
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

}  // namespace dsrl
