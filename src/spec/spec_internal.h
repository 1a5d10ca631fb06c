#pragma once
// Node layouts and numeric helpers shared by the formula, evaluator and monitor sources.

#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "dsrl/core/error.h"
#include "dsrl/spec/formula.h"

namespace dsrl::spec::detail {

struct ExprNode {
  ExprKind kind = ExprKind::Number;
  double value = 0.0;
  int signal = -1;
  std::string name;
  std::vector<Expr> operands;
  int depth = 1;
  std::int64_t size = 1;
  int max_signal = -1;
};

struct FormulaNode {
  FormulaKind kind = FormulaKind::Predicate;
  std::vector<Formula> operands;
  int a = 0;
  int b = 0;
  Comparison comparison = Comparison::Less;
  std::vector<Expr> sides;  // predicate: {left, right}
  int horizon = 0;
  int depth = 1;
  std::int64_t size = 1;
  int max_signal = -1;
};

inline constexpr double kInf = std::numeric_limits<double>::infinity();
inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// min/max that propagate NaN whichever side it is on, so that the result does not depend on
// the order in which a window is scanned (the online and offline evaluators scan differently).
inline double nan_min(double a, double b) { return (a < b || a != a) ? a : b; }
inline double nan_max(double a, double b) { return (a > b || a != a) ? a : b; }

/// Robustness of `left <cmp> right` from the two side values (paper Eq. 5: rho(f < d) = d - f).
inline double compare_robustness(Comparison comparison, double left, double right) {
  switch (comparison) {
    case Comparison::Less:
    case Comparison::LessEqual:
      return right - left;
    case Comparison::Greater:
    case Comparison::GreaterEqual:
      return left - right;
  }
  return kNaN;
}

/// Value of a single-operand or two-operand expression kind; the one definition both evaluators
/// use, so that they agree bit for bit.
inline double apply_unary(ExprKind kind, double x) {
  switch (kind) {
    case ExprKind::Neg:
      return -x;
    case ExprKind::Abs:
      return std::fabs(x);
    case ExprKind::Sqrt:
      return std::sqrt(x);
    default:
      DSRL_ASSERT(false);
  }
  return kNaN;
}

inline double apply_binary(ExprKind kind, double x, double y) {
  switch (kind) {
    case ExprKind::Add:
      return x + y;
    case ExprKind::Sub:
      return x - y;
    case ExprKind::Mul:
      return x * y;
    case ExprKind::Div:
      return x / y;
    case ExprKind::Pow:
      return std::pow(x, y);
    case ExprKind::Min:
      return nan_min(x, y);
    case ExprKind::Max:
      return nan_max(x, y);
    default:
      DSRL_ASSERT(false);
  }
  return kNaN;
}

/// An expression flattened to postfix code with a preallocated stack: evaluation allocates
/// nothing and does not chase pointers.
class ExprProgram {
 public:
  ExprProgram() = default;
  explicit ExprProgram(const Expr& expr);

  double evaluate(std::span<const double> sample);

 private:
  struct Op {
    ExprKind kind;
    double value;
    int signal;
    bool square;  // Pow by the constant 2, computed as x * x
  };
  void emit(const Expr& expr, int height);
  std::vector<Op> code_;
  std::vector<double> stack_;
  int max_height_ = 0;
};

/// Sliding-window extremum (max if `maximum`, else min) over x[j] for consecutive query times:
/// windows whose two ends never move backwards, as F/G windows [t+a, min(t+b, end)] do as t
/// grows. Monotone deque of indices (Lemire); NaN is tracked apart, since it has no order.
/// Storage is given by the caller so the online monitor allocates nothing per step.
class SlidingExtremum {
 public:
  SlidingExtremum(std::span<int> storage, bool maximum) : ring_(storage), maximum_(maximum) {}

  /// Restart with no element; `next` is the first index that push() will be given.
  void clear(int next);
  /// Adds x[j] for every j in [next, hi] (x indexed from `base`), then drops indices below lo.
  /// Returns the extremum over [lo, hi], the identity (-inf for max, +inf for min) if empty.
  double query(const double* x, int base, int lo, int hi);

 private:
  std::span<int> ring_;
  bool maximum_;
  int head_ = 0;
  int count_ = 0;
  int next_ = 0;
  int last_nan_ = -1;
};

/// Distinct nodes of `root` (shared sub-formulas once), children before parents, root last.
/// The pointers stay valid while `root` lives.
std::vector<const Formula*> post_order(const Formula& root);

}  // namespace dsrl::spec::detail
