#include "dsrl/spec/parser.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "dsrl/core/error.h"
#include "dsrl/core/random.h"
#include "spec/random_formula.h"

namespace dsrl::spec {
namespace {

const std::vector<std::string> kNames = {"x1", "x2", "x3"};

struct Canonical {
  const char* text;
  const char* canonical;
};

const Canonical kCanonical[] = {
    {"F[0,15](x1 > 2) & G[0,15](sqrt((x1-1.57)^2 + x2^2 + x3^2) > 0.2)",
     "F[0,15](x1 > 2) & G[0,15](sqrt((x1 - 1.57)^2 + x2^2 + x3^2) > 0.2)"},
    {"always[0:2](eventually[0:1](x1 > 1.5))", "G[0,2](F[0,1](x1 > 1.5))"},
    {"(x2 < 1) U[1,3] (x1 > 2.5)", "(x2 < 1) U[1,3] (x1 > 2.5)"},
    {"(x2 < 1) until[1:3] (x1 > 2.5)", "(x2 < 1) U[1,3] (x1 > 2.5)"},
    {"!x1 > 0 | x2 > 0", "!(x1 > 0) | x2 > 0"},
    {"x1 > 0 -> x2 > 0", "x1 > 0 -> x2 > 0"},
    {"not x1 > 0 and x2 > 0 or x3 > 0 implies x1 < 1",
     "((!(x1 > 0) & x2 > 0) | x3 > 0) -> x1 < 1"},
    {"x1 > 0 && x2 > 0 || x3 > 0", "(x1 > 0 & x2 > 0) | x3 > 0"},
    {"x1 > 0 | x2 > 0 & x3 > 0", "x1 > 0 | (x2 > 0 & x3 > 0)"},
    {"x1 > 0 & x2 < 1 U[0,1] x3 > 2", "x1 > 0 & ((x2 < 1) U[0,1] (x3 > 2))"},
    {"x1 > 0 U[0,1] x2 > 0 U[1,2] x3 > 0", "(x1 > 0) U[0,1] ((x2 > 0) U[1,2] (x3 > 0))"},
    {"!x1 > 0 U[0,1] x2 > 0", "(!(x1 > 0)) U[0,1] (x2 > 0)"},
    {"x1 > 0 -> x2 > 0 -> x3 > 0", "x1 > 0 -> (x2 > 0 -> x3 > 0)"},
    {"(x1 > 0 -> x2 > 0) -> x3 > 0", "(x1 > 0 -> x2 > 0) -> x3 > 0"},
    {"F [ 0 , 5 ] ( x1>2 )", "F[0,5](x1 > 2)"},
    {"F[0,5] x1 > 2", "F[0,5](x1 > 2)"},
    {"G[0,3] F[1,2] x1 > 0", "G[0,3](F[1,2](x1 > 0))"},
    {"G[0,3] !F[1,2] x1 > 0 & x2 > 0", "G[0,3](!(F[1,2](x1 > 0))) & x2 > 0"},
    {"-x1 > -(x2 + 1)", "-x1 > -(x2 + 1)"},
    {"x1 - (x2 - x3) > x1 - x2 - x3", "x1 - (x2 - x3) > x1 - x2 - x3"},
    {"x1 / (x2 * x3) > x1 / x2 * x3", "x1 / (x2 * x3) > x1 / x2 * x3"},
    {"(x1^2)^3 > x1^2^3", "(x1^2)^3 > x1^2^3"},
    {"(-x1)^2 > -x1^2", "(-x1)^2 > -x1^2"},
    {"2^-x1 > 0", "2^-x1 > 0"},
    {"(-2)^2 > -2^2", "(-2)^2 > -2^2"},
    {"x1 ** 2 >= 0", "x1^2 >= 0"},
    {"abs(x1) + min(x2, x3, 1) > max(x1,x2)", "abs(x1) + min(min(x2, x3), 1) > max(x1, x2)"},
    {"x1 > 1e5", "x1 > 100000"},
    {"x1 > .5", "x1 > 0.5"},
    {"x1 <= 2.50", "x1 <= 2.5"},
    {"x1 - -2 > 0", "x1 - -2 > 0"},
    {"((x1 > 0))", "x1 > 0"},
    {"(x1) > (2)", "x1 > 2"},
    {"x1 * -x2 > 0", "x1 * -x2 > 0"},
    {"F[0,1](x1 > 0) & (F[0,1](x2 > 0) & x3 > 0)", "F[0,1](x1 > 0) & F[0,1](x2 > 0) & x3 > 0"},
};

TEST(Parser, CanonicalForms) {
  for (const Canonical& c : kCanonical) {
    SCOPED_TRACE(c.text);
    const Formula f = parse_formula(c.text, kNames);
    EXPECT_EQ(to_string(f), c.canonical);
    EXPECT_EQ(parse_formula(to_string(f), kNames), f);
  }
}

TEST(Parser, ResolvesSignalsToIndices) {
  const Formula f = parse_formula("x3 - x1 > 0", kNames);
  EXPECT_EQ(f.left().operands()[0].signal_index(), 2);
  EXPECT_EQ(f.left().operands()[1].signal_index(), 0);
  EXPECT_EQ(f.max_signal_index(), 2);
}

TEST(Parser, SingleLetterOperatorsCanBeSignalNames) {
  const std::vector<std::string> names = {"F", "G", "U"};
  const Formula f = parse_formula("F > 0 U[0,1] G[1,2](U < 1)", names);
  EXPECT_EQ(to_string(f), "(F > 0) U[0,1] (G[1,2](U < 1))");
  EXPECT_EQ(parse_formula(to_string(f), names), f);
}

TEST(Parser, RejectsBadSignalNames) {
  const std::vector<std::string> twice = {"x", "x"};
  const std::vector<std::string> reserved = {"and"};
  const std::vector<std::string> digit = {"1x"};
  EXPECT_THROW(parse_formula("x > 0", twice), InvalidArgument);
  EXPECT_THROW(parse_formula("x > 0", reserved), InvalidArgument);
  EXPECT_THROW(parse_formula("x > 0", digit), InvalidArgument);
}

struct Bad {
  std::string text;
  int column;
  const char* message;
};

const std::vector<Bad>& bad_formulas() {
  static const std::vector<Bad> cases = {
      {"", 1, "expected a formula or an expression"},
      {"F[0,15](x1 > 2", 15, "expected ')' to close the '(' at column 8, found the end of the formula"},
      {"(x1 > 2", 8, "expected ')' to close the '(' at column 1"},
      {"x9 > 0", 1, "unknown signal 'x9' (signals: x1, x2, x3)"},
      {"x1 > 0 & y > 1", 10, "unknown signal 'y'"},
      {"F[3,2](x1 > 0)", 2, "interval [3,2] is empty"},
      {"F[0,1.5](x1 > 0)", 5, "interval bound '1.5' is not an integer"},
      {"G[0,-1](x1 > 0)", 5, "expected a non-negative integer interval bound, found '-'"},
      {"F(x1 > 0)", 2, "expected '[' after 'F'"},
      {"eventually(x1 > 0)", 11, "expected '[' after 'eventually'"},
      {"x1 > 0 U x2 > 0", 10, "expected '[' after 'U'"},
      {"F[0 5](x1>0)", 5, "expected ',' or ':' between the interval bounds, found '5'"},
      {"F[0,5(x1>0)", 6, "expected ']' to close the interval opened at column 2"},
      {"F[0,99999999999](x1>0)", 5, "too large"},
      {"!x1 | x2 > 0", 5, "expected a comparison (<, <=, >, >=) after 'x1'"},
      {"x1", 3, "expected a comparison (<, <=, >, >=) after 'x1'"},
      {"x1 + 2 & x2 > 0", 8, "after 'x1 + 2'"},
      {"x1 > 0 &", 9, "expected a formula or an expression"},
      {"x1 > 0 x2 > 0", 8, "expected '&', '|', '->', 'U' or the end of the formula, found 'x2'"},
      {"x1 > 0)", 7, "found ')' without a matching '('"},
      {"x1 = 0", 4, "'=' is not supported"},
      {"x1 == 0", 4, "'=' is not supported"},
      {"x1 != 0", 4, "'!=' is not supported"},
      {"x1 > 0 # c", 8, "unexpected character '#'"},
      {"x1 > \x01", 6, "unexpected character '\\x01'"},
      {"1 < x1 < 2", 8, "comparisons do not chain"},
      {"(x1 > 0) + 1 > 2", 1, "expected a numeric expression, found the formula '(x1 > 0)'"},
      {"x1 > (x2 > 0)", 6, "expected a numeric expression"},
      {"abs(x1 > 0) > 0", 5, "expected a numeric expression"},
      {"sqrt(x1, x2) > 0", 1, "'sqrt' takes one argument, found 2"},
      {"min(x1) > 0", 1, "'min' takes two or more arguments"},
      {"sqrt x1 > 0", 6, "expected '(' after 'sqrt'"},
      {"max(x1 x2) > 0", 8, "expected ',' or ')' in the arguments of 'max'"},
      {"x1 > 1e999", 6, "number '1e999' is out of range"},
      {"x1 > 0 and and x2 > 0", 12, "found the keyword 'and'"},
      {"x1 > 0 & F[0,600000000](G[0,600000000](x1 > 0))", 10, "horizon"},
      {std::string(300, '(') + "x1 > 0" + std::string(300, ')'), 201, "nested too deeply"},
      {std::string(300, '!') + "x1 > 0", 201, "nested too deeply"},
  };
  return cases;
}

TEST(Parser, ErrorsSayWhereAndWhat) {
  for (const Bad& c : bad_formulas()) {
    SCOPED_TRACE(c.text);
    try {
      parse_formula(c.text, kNames);
      ADD_FAILURE() << "accepted";
    } catch (const ParseError& e) {
      EXPECT_EQ(e.column(), c.column);
      EXPECT_EQ(e.line(), 1);
      const std::string message = e.what();
      EXPECT_EQ(message.rfind("column " + std::to_string(c.column) + ": ", 0), 0u) << message;
      EXPECT_NE(message.find(c.message), std::string::npos) << message;
    }
  }
}

TEST(Parser, ErrorsOnLaterLinesGiveTheLine) {
  try {
    parse_formula("x1 > 0\n& x5 > 0", kNames);
    FAIL() << "accepted";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.line(), 2);
    EXPECT_EQ(e.column(), 3);
    EXPECT_EQ(std::string(e.what()), "line 2, column 3: unknown signal 'x5' (signals: x1, x2, x3)");
  }
}

TEST(Parser, LongChainsAreFine) {
  std::string text = "x1 > 0";
  for (int i = 0; i < 2000; ++i) text += " & x2 > " + std::to_string(i);
  const Formula f = parse_formula(text, kNames);
  EXPECT_EQ(f.operands().size(), 2001u);
}

TEST(Parser, RoundTripsRandomFormulas) {
  Rng rng(7);
  const auto& names = testing::random_signal_names();
  for (int i = 0; i < 3000; ++i) {
    const Formula f = testing::random_formula(rng, 5, 6);
    const std::string text = to_string(f);
    SCOPED_TRACE(text);
    const Formula g = parse_formula(text, names);
    ASSERT_EQ(g, f);
    ASSERT_EQ(to_string(g), text);
  }
}

}  // namespace
}  // namespace dsrl::spec
