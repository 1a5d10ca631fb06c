// parse_toml: TOML text in, a table or one ParseError naming the place out; non-ASCII characters
// are taken inside strings and comments and refused elsewhere (toml++ 3.3 misbehaves on some).

#include "dsrl/core/toml.h"

#include <gtest/gtest.h>

#include "dsrl/core/error.h"

namespace dsrl {
namespace {

std::string message_of(std::string_view text) {
  try {
    parse_toml(text, "f.toml");
  } catch (const ParseError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(ParseToml, NonAsciiOnlyInStringsAndComments) {
  const toml::table t = parse_toml(
      "name = \"Motor \xc3\xa9t\xc3\xa9\"  # comment \xcf\xa4\n"
      "path = 'r\xc3\xa9'\n"
      "doc = \"\"\"two\nlines \xc3\xa9 \\\" still\"\"\"\n"
      "raw = '''\xcf\xa4'''\n",
      "f.toml");
  EXPECT_EQ(t["name"].value_or(std::string()), "Motor \xc3\xa9t\xc3\xa9");
  EXPECT_EQ(t["doc"].value_or(std::string()), "two\nlines \xc3\xa9 \" still");
  EXPECT_EQ(message_of("a = 1\nb = \xcf\xa4\n"),
            "f.toml:2:5: TOML syntax error: a non-ASCII character outside a string or a comment");
  EXPECT_EQ(message_of("\"k\\\"\" = 1 \xc2\xa0\n"),
            "f.toml:1:11: TOML syntax error: a non-ASCII character outside a string or a comment");
  EXPECT_NE(message_of("[/").find("f.toml:1:2: TOML syntax error"), std::string::npos);
}

TEST(ParseToml, MultilineStringsEndAfterUpToTwoQuotesOfContent) {
  // TOML 1.0: a run of up to five quotes ends a multi-line string, the first ones its content.
  const toml::table t = parse_toml("a = \"\"\"x\"\"\"\"\"\nb = '''y''''' # \xc3\xa9\n", "f.toml");
  EXPECT_EQ(t["a"].value_or(std::string()), "x\"\"");
  EXPECT_EQ(t["b"].value_or(std::string()), "y''");
  // A closing run of seven quotes is refused (a fuzz finding: the walker took the last four for a
  // new string, so a non-ASCII byte after them reached toml++).
  EXPECT_EQ(message_of("a = \"\"\"x\"\"\"\"\"\"\" \xc3\xbf\n"),
            "f.toml:1:9: TOML syntax error: more than five quotes where a multi-line string ends");
}

TEST(ParseToml, NonAsciiNeverReachesTheLexerOutsideStrings) {
  // Fuzz findings on which toml++ 3.3 reached an unreachable point: each is one ParseError now.
  EXPECT_EQ(message_of("k = \"\"\"a\\\n  \xc3\xa9\"\"\"\n"),
            "f.toml:1:9: TOML syntax error: a non-ASCII character right after a line-ending "
            "backslash");
  EXPECT_EQ(message_of("d = [15, 20'\xef\xb2\xbfn]\n").rfind("f.toml:1:", 0), 0u);
}

TEST(ParseToml, BackslashBeforeNonAsciiIsNoEscape) {
  // The place is the backslash's (a fuzz finding: toml++ 3.3 crashed on it).
  EXPECT_EQ(message_of("k = \"a\\\xcd\xba\"\n"),
            "f.toml:1:7: TOML syntax error: a backslash before a non-ASCII character (not an "
            "escape)");
  EXPECT_EQ(message_of("k = \"\"\"\n\\\xcd\xba\"\"\"\n"),
            "f.toml:2:1: TOML syntax error: a backslash before a non-ASCII character (not an "
            "escape)");
  EXPECT_EQ(parse_toml("k = \"\\u00e9\"\n", "f.toml")["k"].value_or(std::string()), "\xc3\xa9");
}

TEST(TomlString, EscapesWhatABasicStringCannotHoldAndReadsBackExactly) {
  EXPECT_EQ(toml_string("a\"b\\c"), "\"a\\\"b\\\\c\"");
  EXPECT_EQ(toml_string("x\ny\tz"), "\"x\\ny\\tz\"");
  EXPECT_EQ(toml_string(std::string("\x01", 1)), "\"\\u0001\"");
  for (const std::string& text : {std::string("plain"), std::string("quote \" and \\ back"),
                                 std::string("lines\nand\ttabs\x1f"), std::string("\xc3\xa9 stays")}) {
    const toml::table t = parse_toml("k = " + toml_string(text) + "\n", "t.toml");
    EXPECT_EQ(t["k"].value_or(std::string()), text) << text;
  }
}

}  // namespace
}  // namespace dsrl
