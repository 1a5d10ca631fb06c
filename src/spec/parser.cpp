#include "dsrl/spec/parser.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <optional>
#include <unordered_map>
#include <utility>
#include <vector>

#include "dsrl/core/error.h"

namespace dsrl::spec {

namespace {

constexpr std::array<std::string_view, 22> kReserved = {
    "not",  "and",  "or",   "implies", "iff",  "xor",    "until", "since", "eventually", "always", "once",
    "historically", "next", "prev", "rise", "fall", "abs", "sqrt", "exp",  "pow",   "min",        "max"};
// Parser recursion per nesting level is about a dozen frames; this keeps it far from the stack limit.
constexpr int kMaxNesting = 200;

bool is_alpha(char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_'; }
bool is_digit(char c) { return c >= '0' && c <= '9'; }

// The micro sign (U+00B5) and the Greek small mu (U+03BC) in UTF-8, each followed by 's'.
constexpr std::string_view kMicroSign = "\xC2\xB5s";
constexpr std::string_view kGreekMu = "\xCE\xBCs";

/// Seconds per unit, or 0 if `word` is not a time unit.
double unit_seconds(std::string_view word) {
  if (word == "s") return 1.0;
  if (word == "ms") return 1e-3;
  if (word == "us" || word == kMicroSign || word == kGreekMu) return 1e-6;
  if (word == "ns") return 1e-9;
  return 0.0;
}

enum class Tok {
  End, Number, Ident, Unit, LParen, RParen, LBracket, RBracket, Comma, Colon,
  Plus, Minus, Star, Slash, Caret, Less, LessEq, Greater, GreaterEq, Equal, NotEqual,
  Bang, Amp, Bar, Arrow, DoubleArrow
};

struct Token {
  Tok kind = Tok::End;
  int pos = 0;  // byte offset
  std::string_view text;
};

/// A parsed piece: either an arithmetic expression or a formula (parentheses hold either).
struct Item {
  std::optional<Expr> expr;
  std::optional<Formula> formula;
  int begin = 0;  // byte offsets of the piece's text
  int end = 0;
  int next = 0;  // offset of the token after it
};

/// One interval bound as written: a number and an optional unit.
struct Bound {
  Token number;
  std::string_view unit;  // empty: none
  int end = 0;            // byte offset after the bound
};

class Parser {
 public:
  Parser(std::string_view text, std::span<const std::string> names, const ParseOptions& options)
      : text_(text), options_(options) {
    for (std::size_t i = 0; i < names.size(); ++i) signals_.emplace(names[i], static_cast<int>(i));
    names_ = names;
    lex();
  }

  Formula parse() {
    Item item = parse_binary();
    if (item.expr) need_formula(item);
    if (tok().kind == Tok::RParen) fail(tok().pos, "found ')' without a matching '('");
    if (tok().kind != Tok::End)
      fail(tok().pos, fmt::format("expected '&', '|', '->', '<->', 'xor', 'U', 'S' or the end of the "
                                  "formula, found {}",
                                  describe(tok())));
    return *item.formula;
  }

 private:
  // ---- errors ----

  [[noreturn]] void fail(int pos, const std::string& what) const {
    int line = 1;
    int line_start = 0;
    for (int i = 0; i < pos && i < static_cast<int>(text_.size()); ++i) {
      if (text_[static_cast<std::size_t>(i)] == '\n') {
        ++line;
        line_start = i + 1;
      }
    }
    const int column = pos - line_start + 1;
    const std::string where =
        line > 1 ? fmt::format("line {}, column {}", line, column) : fmt::format("column {}", column);
    throw ParseError(fmt::format("{}: {}", where, what), line, column);
  }

  static std::string printable(std::string_view s) {
    if (s == kMicroSign || s == kGreekMu) return "µs";
    std::string out;
    for (char c : s) {
      const auto u = static_cast<unsigned char>(c);
      if (u < 0x20 || u >= 0x7f) {
        out += fmt::format("\\x{:02x}", u);
      } else {
        out += c;
      }
    }
    return out;
  }

  static std::string describe(const Token& t) {
    if (t.kind == Tok::End) return "the end of the formula";
    return fmt::format("'{}'", printable(t.text));
  }

  std::string snippet(const Item& item) const {
    std::string_view s = text_.substr(static_cast<std::size_t>(item.begin),
                                      static_cast<std::size_t>(item.end - item.begin));
    if (s.size() > 40) return printable(s.substr(0, 37)) + "...";
    return printable(s);
  }

  Formula need_formula(const Item& item) const {
    if (item.formula) return *item.formula;
    const std::string s = snippet(item);
    fail(item.next, fmt::format("expected a comparison (<, <=, >, >=, ==, !==) after '{}': signals "
                                "and expressions are real-valued, not formulas (write e.g. '{} > 0')",
                                s, s));
  }

  Expr need_expr(const Item& item) const {
    if (item.expr) return *item.expr;
    fail(item.begin,
         fmt::format("expected a numeric expression, found the formula '{}'", snippet(item)));
  }

  // Factories reject formulas that are too deep or whose horizon is too large; report where.
  template <class Make>
  auto build(int pos, Make&& make) const {
    try {
      return make();
    } catch (const InvalidArgument& e) {
      fail(pos, e.what());
    }
  }

  struct NestingGuard {
    NestingGuard(Parser& p, int pos) : parser(p) {
      if (++parser.nesting_ > kMaxNesting)
        parser.fail(pos, fmt::format("formula is nested too deeply (more than {} levels)", kMaxNesting));
    }
    ~NestingGuard() { --parser.nesting_; }
    NestingGuard(const NestingGuard&) = delete;
    NestingGuard& operator=(const NestingGuard&) = delete;
    Parser& parser;
  };

  // ---- lexer ----

  void lex() {
    const int n = static_cast<int>(text_.size());
    int i = 0;
    const auto at = [&](int k) { return k < n ? text_[static_cast<std::size_t>(k)] : '\0'; };
    while (true) {
      while (i < n && (at(i) == ' ' || at(i) == '\t' || at(i) == '\n' || at(i) == '\r')) ++i;
      if (i >= n) break;
      const int start = i;
      const char c = at(i);
      const std::string_view rest = text_.substr(static_cast<std::size_t>(i));
      Tok kind = Tok::End;
      if (is_digit(c) || (c == '.' && is_digit(at(i + 1)))) {
        while (is_digit(at(i))) ++i;
        if (at(i) == '.') {
          ++i;
          while (is_digit(at(i))) ++i;
        }
        if ((at(i) == 'e' || at(i) == 'E') &&
            (is_digit(at(i + 1)) || ((at(i + 1) == '+' || at(i + 1) == '-') && is_digit(at(i + 2))))) {
          i += 2;
          while (is_digit(at(i))) ++i;
        }
        kind = Tok::Number;
      } else if (is_alpha(c)) {
        while (is_alpha(at(i)) || is_digit(at(i))) ++i;
        kind = Tok::Ident;
      } else if (rest.starts_with(kMicroSign) || rest.starts_with(kGreekMu)) {
        i += 3;
        kind = Tok::Unit;
      } else {
        const char d = at(i + 1);
        ++i;
        switch (c) {
          case '(': kind = Tok::LParen; break;
          case ')': kind = Tok::RParen; break;
          case '[': kind = Tok::LBracket; break;
          case ']': kind = Tok::RBracket; break;
          case ',': kind = Tok::Comma; break;
          case ':': kind = Tok::Colon; break;
          case '+': kind = Tok::Plus; break;
          case '/': kind = Tok::Slash; break;
          case '^': kind = Tok::Caret; break;
          case '*':
            kind = d == '*' ? Tok::Caret : Tok::Star;  // ** as a power, as in Python
            if (d == '*') ++i;
            break;
          case '-':
            kind = d == '>' ? Tok::Arrow : Tok::Minus;
            if (d == '>') ++i;
            break;
          case '<':
            if (d == '-' && at(i + 1) == '>') {
              kind = Tok::DoubleArrow;
              i += 2;
            } else {
              kind = d == '=' ? Tok::LessEq : Tok::Less;
              if (d == '=') ++i;
            }
            break;
          case '>':
            kind = d == '=' ? Tok::GreaterEq : Tok::Greater;
            if (d == '=') ++i;
            break;
          case '&':
            kind = Tok::Amp;
            if (d == '&') ++i;
            break;
          case '|':
            kind = Tok::Bar;
            if (d == '|') ++i;
            break;
          case '!':
            if (d == '=') {
              if (at(i + 1) != '=')
                fail(start, "'!=' is not an operator: write '!==' for 'not equal' (RTAMT's spelling)");
              kind = Tok::NotEqual;
              i += 2;
            } else {
              kind = Tok::Bang;
            }
            break;
          case '=':
            if (d != '=') fail(start, "'=' is not an operator: write '==' for 'equal'");
            kind = Tok::Equal;
            ++i;
            break;
          default:
            fail(start, fmt::format("unexpected character '{}'",
                                    printable(text_.substr(static_cast<std::size_t>(start), 1))));
        }
      }
      tokens_.push_back({kind, start, text_.substr(static_cast<std::size_t>(start),
                                                   static_cast<std::size_t>(i - start))});
    }
    tokens_.push_back({Tok::End, n, {}});
  }

  const Token& tok() const { return tokens_[index_]; }
  const Token& peek() const { return tokens_[std::min(index_ + 1, tokens_.size() - 1)]; }
  int prev_end() const {
    const Token& t = tokens_[index_ - 1];
    return t.pos + static_cast<int>(t.text.size());
  }
  void advance() {
    if (index_ + 1 < tokens_.size()) ++index_;
  }
  bool is_word(std::string_view w) const { return tok().kind == Tok::Ident && tok().text == w; }

  Item make_formula(Formula f, int begin) const {
    Item item;
    item.formula = std::move(f);
    item.begin = begin;
    item.end = prev_end();
    item.next = tok().pos;
    return item;
  }
  Item make_expr(Expr e, int begin) const {
    Item item;
    item.expr = std::move(e);
    item.begin = begin;
    item.end = prev_end();
    item.next = tok().pos;
    return item;
  }

  // ---- formulas ----

  bool at_implies() const { return tok().kind == Tok::Arrow || is_word("implies"); }
  bool at_iff() const { return tok().kind == Tok::DoubleArrow || is_word("iff"); }
  bool at_xor() const { return is_word("xor"); }
  bool at_or() const { return tok().kind == Tok::Bar || is_word("or"); }
  bool at_and() const { return tok().kind == Tok::Amp || is_word("and"); }
  // After a complete operand no signal can follow, so the letters are always operators there.
  bool at_until() const { return is_word("until") || is_word("U"); }
  bool at_since() const { return is_word("since") || is_word("S"); }

  static bool starts_operand(const Token& t) {
    return t.kind == Tok::Number || t.kind == Tok::Ident || t.kind == Tok::LParen ||
           t.kind == Tok::Bang || t.kind == Tok::Minus;
  }

  // A one-letter prefix operator (F, G, O, H, X, Y) may also be a signal's name: it is the
  // operator when an interval follows (if it takes one), or when it names no signal and an
  // operand follows.
  bool at_letter(std::string_view letter, bool takes_interval) const {
    if (!is_word(letter)) return false;
    if (takes_interval && peek().kind == Tok::LBracket) return true;
    return !signals_.contains(std::string(letter)) && starts_operand(peek());
  }

  Item parse_binary() {
    const int begin = tok().pos;
    Item left = parse_or();
    const bool implies = at_implies(), iff = at_iff(), exclusive = at_xor();
    if (!implies && !iff && !exclusive) return left;
    Formula lhs = need_formula(left);
    advance();
    NestingGuard guard(*this, tok().pos);
    Formula rhs = need_formula(parse_binary());
    return make_formula(build(begin,
                              [&] {
                                if (implies) return Formula::implication(lhs, rhs);
                                if (iff) return Formula::iff(lhs, rhs);
                                return Formula::exclusive_or(lhs, rhs);
                              }),
                        begin);
  }

  Item parse_or() {
    return parse_associative(&Parser::at_or, &Parser::parse_and, &Formula::disjunction);
  }

  Item parse_and() {
    return parse_associative(&Parser::at_and, &Parser::parse_until, &Formula::conjunction);
  }

  // One level of an associative operator: operands from `next`, joined while `at_operator`.
  Item parse_associative(bool (Parser::*at_operator)() const, Item (Parser::*next)(),
                         Formula (*combine)(std::vector<Formula>)) {
    const int begin = tok().pos;
    Item first = (this->*next)();
    if (!(this->*at_operator)()) return first;
    std::vector<Formula> operands{need_formula(first)};
    while ((this->*at_operator)()) {
      advance();
      operands.push_back(need_formula((this->*next)()));
    }
    return make_formula(build(begin, [&] { return combine(std::move(operands)); }), begin);
  }

  Item parse_until() {
    const int begin = tok().pos;
    Item left = parse_unary_formula();
    const bool since = at_since();
    if (!since && !at_until()) return left;
    Formula lhs = need_formula(left);
    const std::string name(tok().text);
    advance();
    const auto [lower, upper] = parse_interval(name, /*optional=*/since);
    const int a = lower, b = upper;  // clang 14 lambdas cannot capture structured bindings
    NestingGuard guard(*this, tok().pos);
    Formula rhs = need_formula(parse_until());
    return make_formula(build(begin,
                              [&] {
                                if (!since) return Formula::until(a, b, lhs, rhs);
                                if (b == kUnbounded) return Formula::since(lhs, rhs);
                                return Formula::since(a, b, lhs, rhs);
                              }),
                        begin);
  }

  Item parse_unary_formula() {
    const int begin = tok().pos;
    const std::string name(tok().text);
    const auto operand = [&] {
      NestingGuard guard(*this, begin);
      advance();
      return need_formula(parse_unary_formula());
    };
    if (tok().kind == Tok::Bang || is_word("not")) {
      Formula f = operand();
      return make_formula(build(begin, [&] { return Formula::negation(f); }), begin);
    }
    if (is_word("next") || is_word("prev") || at_letter("X", false) || at_letter("Y", false)) {
      const bool next = name == "next" || name == "X";
      Formula f = operand();
      return make_formula(build(begin, [&] { return next ? Formula::next(f) : Formula::previous(f); }),
                          begin);
    }
    if (is_word("rise") || is_word("fall")) return parse_edge(name);
    const bool future =
        is_word("eventually") || is_word("always") || at_letter("F", true) || at_letter("G", true);
    const bool past =
        is_word("once") || is_word("historically") || at_letter("O", true) || at_letter("H", true);
    if (future || past) {
      advance();
      const auto [lower, upper] = parse_interval(name, /*optional=*/past);
      const int a = lower, b = upper;  // clang 14 lambdas cannot capture structured bindings
      NestingGuard guard(*this, begin);
      Formula f = need_formula(parse_unary_formula());
      const auto make = [&] {
        if (name == "F" || name == "eventually") return Formula::eventually(a, b, f);
        if (name == "G" || name == "always") return Formula::always(a, b, f);
        const bool once = name == "O" || name == "once";
        if (b == kUnbounded) return once ? Formula::once(f) : Formula::historically(f);
        return once ? Formula::once(a, b, f) : Formula::historically(a, b, f);
      };
      return make_formula(build(begin, make), begin);
    }
    return parse_comparison();
  }

  // rise(φ) and fall(φ) take their operand in parentheses, as in RTAMT.
  Item parse_edge(const std::string& name) {
    const int begin = tok().pos;
    advance();
    if (tok().kind != Tok::LParen)
      fail(tok().pos, fmt::format("expected '(' after '{}', found {}", name, describe(tok())));
    const int open = tok().pos;
    advance();
    NestingGuard guard(*this, open);
    Formula f = need_formula(parse_binary());
    if (tok().kind != Tok::RParen)
      fail(tok().pos, fmt::format("expected ')' to close the '(' at column {}, found {}", open + 1,
                                  describe(tok())));
    advance();
    return make_formula(build(begin, [&] { return name == "rise" ? Formula::rise(f) : Formula::fall(f); }),
                        begin);
  }

  // [a,b] or [a:b] in steps or durations; absent (if optional): [0, kUnbounded).
  std::pair<int, int> parse_interval(const std::string& op, bool optional) {
    if (tok().kind != Tok::LBracket) {
      if (optional) return {0, kUnbounded};
      fail(tok().pos, fmt::format("expected '[' after '{}': future operators need a bounded interval, "
                                  "e.g. {}[0,5] (only once, historically and since may be unbounded)",
                                  op, op));
    }
    const int open = tok().pos;
    advance();
    const Bound lower = parse_bound();
    if (tok().kind != Tok::Comma && tok().kind != Tok::Colon)
      fail(tok().pos, fmt::format("expected ',' or ':' between the interval bounds, found {}",
                                  describe(tok())));
    advance();
    const Bound upper = parse_bound();
    if (tok().kind != Tok::RBracket)
      fail(tok().pos, fmt::format("expected ']' to close the interval opened at column {}, found {}",
                                  open + 1, describe(tok())));
    advance();
    if (!lower.unit.empty() && upper.unit.empty())
      fail(upper.number.pos,
           fmt::format("interval bound '{}' needs a time unit, as the lower bound '{}' has",
                       printable(upper.number.text), bound_text(lower)));
    // As in RTAMT, a lower bound without a unit takes the upper bound's: [0:2s] is [0s:2s].
    const std::string_view unit = upper.unit;
    if (!unit.empty() && options_.sampling_period <= 0) {
      const Bound& with_unit = lower.unit.empty() ? upper : lower;
      fail(with_unit.number.pos,
           fmt::format("interval bound '{}' is a duration: converting it to steps needs the sampling "
                       "period, and none was given",
                       bound_text(with_unit)));
    }
    const int a = steps(lower, unit), b = steps(upper, unit);
    if (b < a)
      fail(open, fmt::format("interval [{},{}] is empty: the upper bound must not be below the "
                             "lower bound",
                             bound_text(lower), bound_text(upper)));
    return {a, b};
  }

  std::string bound_text(const Bound& bound) const {
    return printable(text_.substr(static_cast<std::size_t>(bound.number.pos),
                                  static_cast<std::size_t>(bound.end - bound.number.pos)));
  }

  Bound parse_bound() {
    Bound bound;
    bound.number = tok();
    if (bound.number.kind != Tok::Number)
      fail(bound.number.pos, fmt::format("expected a non-negative interval bound (a number of steps, or a "
                                         "duration such as 2s), found {}",
                                         describe(bound.number)));
    advance();
    if ((tok().kind == Tok::Ident && unit_seconds(tok().text) > 0) || tok().kind == Tok::Unit) {
      bound.unit = tok().text;
      advance();
    }
    bound.end = prev_end();
    return bound;
  }

  // The bound in steps; `unit` is the interval's unit (empty: steps).
  int steps(const Bound& bound, std::string_view unit) const {
    const Token& t = bound.number;
    if (unit.empty()) {
      if (!std::all_of(t.text.begin(), t.text.end(), is_digit))
        fail(t.pos, fmt::format("interval bound '{}' is not an integer: a bound without a unit counts "
                                "time steps (write a duration with its unit, e.g. {}s, and give the "
                                "sampling period)",
                                printable(t.text), printable(t.text)));
      long long value = 0;
      const auto [ptr, ec] = std::from_chars(t.text.data(), t.text.data() + t.text.size(), value);
      if (ec != std::errc() || value > kMaxBound)
        fail(t.pos, fmt::format("interval bound '{}' is too large (at most {})", printable(t.text),
                                kMaxBound));
      return static_cast<int>(value);
    }
    const std::string text = fmt::format("{}{}", printable(t.text), printable(unit));
    double value = 0.0;
    const auto [ptr, ec] = std::from_chars(t.text.data(), t.text.data() + t.text.size(), value);
    if (ec != std::errc() || !std::isfinite(value))
      fail(t.pos, fmt::format("interval bound '{}' is out of range", text));
    const double count = value * unit_seconds(unit) / options_.sampling_period;
    if (!(count <= kMaxBound))
      fail(t.pos, fmt::format("interval bound '{}' is too large: {} steps of {} s (at most {})", text,
                              count, options_.sampling_period, kMaxBound));
    const double whole = std::round(count);
    // Decimal durations and periods are not exact in binary; allow for rounding, nothing more.
    if (std::fabs(count - whole) > std::max(1e-9, 1e-12 * count))
      fail(t.pos, fmt::format("interval bound '{}' is not a whole number of sampling periods ({} s): "
                              "it is {} steps",
                              text, options_.sampling_period, count));
    return static_cast<int>(whole);
  }

  // ---- expressions ----

  static bool is_comparison(Tok k) {
    return k == Tok::Less || k == Tok::LessEq || k == Tok::Greater || k == Tok::GreaterEq ||
           k == Tok::Equal || k == Tok::NotEqual;
  }

  static Comparison comparison(Tok k) {
    switch (k) {
      case Tok::Less: return Comparison::Less;
      case Tok::LessEq: return Comparison::LessEqual;
      case Tok::Greater: return Comparison::Greater;
      case Tok::GreaterEq: return Comparison::GreaterEqual;
      case Tok::Equal: return Comparison::Equal;
      default: return Comparison::NotEqual;
    }
  }

  Item parse_comparison() {
    const int begin = tok().pos;
    Item left = parse_additive();
    if (!is_comparison(tok().kind)) return left;
    Expr lhs = need_expr(left);
    const Comparison c = comparison(tok().kind);
    advance();
    Expr rhs = need_expr(parse_additive());
    if (is_comparison(tok().kind))
      fail(tok().pos, "comparisons do not chain: write 'a < x & x < b' instead of 'a < x < b'");
    return make_formula(build(begin, [&] { return Formula::predicate(lhs, c, rhs); }), begin);
  }

  Item parse_additive() {
    return parse_left_binary(&Parser::parse_multiplicative, Tok::Plus, ExprKind::Add, Tok::Minus,
                             ExprKind::Sub);
  }

  Item parse_multiplicative() {
    return parse_left_binary(&Parser::parse_unary_minus, Tok::Star, ExprKind::Mul, Tok::Slash,
                             ExprKind::Div);
  }

  // One level of left-associative arithmetic: operands from `next`, joined by either operator.
  Item parse_left_binary(Item (Parser::*next)(), Tok first_token, ExprKind first_kind,
                         Tok second_token, ExprKind second_kind) {
    const int begin = tok().pos;
    Item left = (this->*next)();
    while (tok().kind == first_token || tok().kind == second_token) {
      Expr lhs = need_expr(left);
      const ExprKind kind = tok().kind == first_token ? first_kind : second_kind;
      advance();
      Expr rhs = need_expr((this->*next)());
      left = make_expr(build(begin, [&] { return Expr::binary(kind, lhs, rhs); }), begin);
    }
    return left;
  }

  Item parse_unary_minus() {
    const int begin = tok().pos;
    if (tok().kind != Tok::Minus) return parse_power();
    advance();
    NestingGuard guard(*this, tok().pos);
    Expr operand = need_expr(parse_unary_minus());
    return make_expr(build(begin, [&] { return Expr::unary(ExprKind::Neg, operand); }), begin);
  }

  Item parse_power() {
    const int begin = tok().pos;
    Item base = parse_primary();
    if (tok().kind != Tok::Caret) return base;
    Expr lhs = need_expr(base);
    advance();
    NestingGuard guard(*this, tok().pos);
    Expr exponent = need_expr(parse_unary_minus());
    return make_expr(build(begin, [&] { return Expr::binary(ExprKind::Pow, lhs, exponent); }), begin);
  }

  Item parse_primary() {
    const Token t = tok();
    switch (t.kind) {
      case Tok::Number: {
        double value = 0.0;
        const auto [ptr, ec] = std::from_chars(t.text.data(), t.text.data() + t.text.size(), value);
        if (ec != std::errc() || ptr != t.text.data() + t.text.size() || !std::isfinite(value))
          fail(t.pos, fmt::format("number '{}' is out of range", printable(t.text)));
        advance();
        return make_expr(Expr::number(value), t.pos);
      }
      case Tok::LParen: {
        advance();
        NestingGuard guard(*this, t.pos);
        Item inner = parse_binary();
        if (tok().kind != Tok::RParen)
          fail(tok().pos, fmt::format("expected ')' to close the '(' at column {}, found {}",
                                      t.pos + 1, describe(tok())));
        advance();
        inner.begin = t.pos;
        inner.end = prev_end();
        inner.next = tok().pos;
        return inner;
      }
      case Tok::Ident:
        return parse_identifier();
      default:
        fail(t.pos, fmt::format("expected a formula or an expression (a number, a signal, a "
                                "function or '('), found {}",
                                describe(t)));
    }
  }

  Item parse_identifier() {
    const Token t = tok();
    const std::string name(t.text);
    if (name == "abs" || name == "sqrt" || name == "exp" || name == "pow" || name == "min" || name == "max")
      return parse_call(name);
    if (is_reserved_word(name))
      fail(t.pos, fmt::format("expected a formula or an expression, found the keyword '{}'", name));
    const auto found = signals_.find(name);
    if (found == signals_.end()) {
      std::string known;
      for (std::size_t i = 0; i < names_.size() && i < 12; ++i)
        known += fmt::format("{}{}", i > 0 ? ", " : "", names_[i]);
      if (names_.size() > 12) known += ", ...";
      fail(t.pos, fmt::format("unknown signal '{}' ({})", name,
                              names_.empty() ? std::string("no signals are defined")
                                             : "signals: " + known));
    }
    advance();
    return make_expr(Expr::signal(found->second, name), t.pos);
  }

  Item parse_call(const std::string& name) {
    const int begin = tok().pos;
    advance();
    if (tok().kind != Tok::LParen)
      fail(tok().pos, fmt::format("expected '(' after '{}', found {}", name, describe(tok())));
    const int open = tok().pos;
    advance();
    NestingGuard guard(*this, open);
    std::vector<Expr> args{need_expr(parse_binary())};
    while (tok().kind == Tok::Comma) {
      advance();
      args.push_back(need_expr(parse_binary()));
    }
    if (tok().kind != Tok::RParen)
      fail(tok().pos, fmt::format("expected ',' or ')' in the arguments of '{}' (opened at column "
                                  "{}), found {}",
                                  name, open + 1, describe(tok())));
    const bool unary = name == "abs" || name == "sqrt" || name == "exp";
    if (unary && args.size() != 1)
      fail(begin, fmt::format("'{}' takes one argument, found {}", name, args.size()));
    if (name == "pow" && args.size() != 2)
      fail(begin, fmt::format("'pow' takes two arguments (base, exponent), found {}", args.size()));
    if (!unary && args.size() < 2)
      fail(begin, fmt::format("'{}' takes two or more arguments, found {}", name, args.size()));
    advance();
    return make_expr(build(begin,
                           [&] {
                             if (unary) {
                               const ExprKind kind = name == "abs"    ? ExprKind::Abs
                                                     : name == "sqrt" ? ExprKind::Sqrt
                                                                      : ExprKind::Exp;
                               return Expr::unary(kind, args[0]);
                             }
                             if (name == "pow") return Expr::binary(ExprKind::Pow, args[0], args[1]);
                             const ExprKind kind = name == "min" ? ExprKind::Min : ExprKind::Max;
                             Expr folded = args[0];
                             for (std::size_t i = 1; i < args.size(); ++i)
                               folded = Expr::binary(kind, folded, args[i]);
                             return folded;
                           }),
                     begin);
  }

  std::string_view text_;
  ParseOptions options_;
  std::span<const std::string> names_;
  std::unordered_map<std::string, int> signals_;
  std::vector<Token> tokens_;
  std::size_t index_ = 0;
  int nesting_ = 0;
};

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

}  // namespace

bool is_reserved_word(std::string_view word) {
  return std::find(kReserved.begin(), kReserved.end(), word) != kReserved.end();
}

void check_signal_names(std::span<const std::string> names) {
  for (std::size_t i = 0; i < names.size(); ++i) {
    const std::string& name = names[i];
    const bool identifier = !name.empty() && is_alpha(name[0]) &&
                            std::all_of(name.begin(), name.end(),
                                        [](char c) { return is_alpha(c) || is_digit(c); });
    require(identifier, fmt::format("signal name '{}' is not an identifier (letters, digits and "
                                    "'_', not starting with a digit)",
                                    name));
    require(!is_reserved_word(name), fmt::format("signal name '{}' is a reserved word", name));
    for (std::size_t j = 0; j < i; ++j)
      require(names[j] != name, fmt::format("signal name '{}' appears twice", name));
  }
}

Formula parse_formula(std::string_view text, std::span<const std::string> signal_names,
                      const ParseOptions& options) {
  require(std::isfinite(options.sampling_period) && options.sampling_period >= 0,
          "the sampling period must be a finite number of seconds >= 0, got {}", options.sampling_period);
  check_signal_names(signal_names);
  return Parser(text, signal_names, options).parse();
}

std::vector<std::string> state_signal_names(int dimension) {
  require(dimension >= 0, fmt::format("state dimension {} is negative", dimension));
  std::vector<std::string> names;
  names.reserve(static_cast<std::size_t>(dimension));
  for (int i = 1; i <= dimension; ++i) names.push_back(fmt::format("x{}", i));
  return names;
}

double parse_duration(std::string_view text) {
  const std::string_view s = trim(text);
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  const std::string_view unit = trim(s.substr(static_cast<std::size_t>(ptr - s.data())));
  const double scale = unit.empty() ? 1.0 : unit_seconds(unit);
  const double seconds = value * scale;
  require(ec == std::errc() && scale > 0 && std::isfinite(seconds) && seconds > 0,
          "'{}' is not a duration: write a positive number of seconds, or a number with a unit "
          "(s, ms, us, µs, ns), e.g. 0.1 or 100ms",
          text);
  return seconds;
}

Semantics parse_semantics(std::string_view text) {
  if (text == "paper") return Semantics::Paper;
  if (text == "rtamt") return Semantics::Rtamt;
  throw InvalidArgument(fmt::format("semantics '{}' is not one of: paper, rtamt", text));
}

}  // namespace dsrl::spec
