#pragma once
// Signal temporal logic formulas as small immutable values (in the style of Spot's `formula`).
//
// A Formula or Expr is a handle over shared, immutable nodes: copying one is cheap and never
// changes the formula. Predicates compare two arithmetic expressions over real-valued signals,
// which are referred to by index into the trace's columns (the name is kept for printing).
// Temporal operators are bounded and count discrete time steps: F[a,b], G[a,b], U[a,b] with
// integers 0 <= a <= b. Conjunctions and disjunctions are n-ary and flattened on construction,
// so `a & (b & c)` and `(a & b) & c` are the same formula.
//
// Semantics (robustness) live in evaluate.h (offline) and monitor.h (online); the grammar in
// parser.h and docs/STL.md.

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace dsrl::spec {

/// Largest interval bound and largest horizon a formula may have.
inline constexpr int kMaxBound = 1'000'000'000;
/// Deepest nesting of nodes (formula plus expression levels); keeps every recursion shallow.
inline constexpr int kMaxDepth = 512;
/// Most nodes a formula may have when shared sub-terms are counted once per use.
inline constexpr std::int64_t kMaxSize = 1'000'000;

enum class ExprKind { Number, Signal, Neg, Abs, Sqrt, Add, Sub, Mul, Div, Pow, Min, Max };

namespace detail {
struct ExprNode;
struct FormulaNode;
}  // namespace detail

/// An arithmetic expression over signals. Evaluation follows IEEE double arithmetic: x/0 is
/// ±inf, sqrt of a negative number is NaN (robustness then is NaN, see evaluate.h).
class Expr {
 public:
  /// A finite constant. @throws InvalidArgument if value is not finite.
  static Expr number(double value);
  /// Column `index` of the trace, printed as `name`. @throws InvalidArgument if index < 0 or
  /// name is not an identifier.
  static Expr signal(int index, std::string name);
  /// kind is Neg, Abs or Sqrt. Negating a Number folds into a Number.
  static Expr unary(ExprKind kind, Expr operand);
  /// kind is Add, Sub, Mul, Div, Pow, Min or Max.
  static Expr binary(ExprKind kind, Expr left, Expr right);

  ExprKind kind() const;
  /// Precondition: kind() == Number.
  double value() const;
  /// Precondition: kind() == Signal.
  int signal_index() const;
  /// Precondition: kind() == Signal.
  const std::string& signal_name() const;
  /// One operand for Neg/Abs/Sqrt, two for the binary kinds, none otherwise.
  std::span<const Expr> operands() const;
  int depth() const;
  std::int64_t size() const;
  /// Largest signal index used, -1 if none.
  int max_signal_index() const;

  const detail::ExprNode* node() const { return node_.get(); }

 private:
  explicit Expr(std::shared_ptr<const detail::ExprNode> node) : node_(std::move(node)) {}
  std::shared_ptr<const detail::ExprNode> node_;
};

enum class Comparison { Less, LessEqual, Greater, GreaterEqual };

enum class FormulaKind { Predicate, Not, And, Or, Implies, Eventually, Always, Until };

/// An STL formula. Factories check their arguments and throw InvalidArgument.
class Formula {
 public:
  static Formula predicate(Expr left, Comparison comparison, Expr right);
  static Formula negation(Formula operand);
  /// At least two operands; nested conjunctions are flattened into one.
  static Formula conjunction(std::vector<Formula> operands);
  /// At least two operands; nested disjunctions are flattened into one.
  static Formula disjunction(std::vector<Formula> operands);
  static Formula implication(Formula premise, Formula conclusion);
  /// F[a,b] operand. @throws InvalidArgument unless 0 <= a <= b <= kMaxBound.
  static Formula eventually(int a, int b, Formula operand);
  /// G[a,b] operand. @throws InvalidArgument unless 0 <= a <= b <= kMaxBound.
  static Formula always(int a, int b, Formula operand);
  /// left U[a,b] right. @throws InvalidArgument unless 0 <= a <= b <= kMaxBound.
  static Formula until(int a, int b, Formula left, Formula right);

  FormulaKind kind() const;
  /// Sub-formulas: one for Not/F/G, two for Implies and Until (left, right), >= 2 for And/Or,
  /// none for a Predicate.
  std::span<const Formula> operands() const;
  /// Interval of F/G/U. Precondition: a temporal kind.
  int lower() const;
  int upper() const;
  /// Precondition: kind() == Predicate.
  const Expr& left() const;
  const Expr& right() const;
  Comparison comparison() const;

  /// Samples needed beyond t to know the value at t: 0 for a predicate; F/G/U add their upper
  /// bound to their operands' horizon; boolean operators take the largest.
  int horizon() const;
  int depth() const;
  std::int64_t size() const;
  /// Largest signal index used, -1 if none.
  int max_signal_index() const;

  const detail::FormulaNode* node() const { return node_.get(); }

 private:
  explicit Formula(std::shared_ptr<const detail::FormulaNode> node) : node_(std::move(node)) {}
  std::shared_ptr<const detail::FormulaNode> node_;
};

/// Canonical text: parse_formula(to_string(f)) == f (given the same signal names). Prefix and
/// temporal operators always parenthesise their operand, e.g. `F[0,15](x1 > 2) & !(x2 < 0)`;
/// numbers are printed in the shortest form that reads back to the same double.
std::string to_string(const Formula& formula);
std::string to_string(const Expr& expr);
std::string to_string(Comparison comparison);

/// See Formula::horizon().
inline int horizon(const Formula& formula) { return formula.horizon(); }

/// Structural equality (numbers compared with ==, signals by index and name).
bool operator==(const Expr& a, const Expr& b);
bool operator==(const Formula& a, const Formula& b);

}  // namespace dsrl::spec
