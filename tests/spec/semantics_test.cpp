// Robustness values computed by hand from paper Eq. 5 (and the cut-window rule), one row each.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "dsrl/core/error.h"
#include "dsrl/spec/evaluate.h"
#include "dsrl/spec/parser.h"
#include "spec/random_formula.h"
#include "dsrl/core/random.h"

namespace dsrl::spec {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
const std::vector<std::string> kNames = {"x", "y"};

// t:     0    1    2    3    4
// x:     1    3   -2  0.5    4
// y:     0   -1    2    2   -3
Trace example_trace() { return Trace(2, {1, 0, 3, -1, -2, 2, 0.5, 2, 4, -3}); }

struct Case {
  const char* formula;
  int t;
  double expected;
  const char* why;  // the hand computation
};

// Expected values below are from the definitions, not from running the code.
const Case kCases[] = {
    // predicates: rho(f < d) = d - f, > is the negation
    {"x > 2", 0, -1, "1 - 2"},
    {"x < 2", 0, 1, "2 - 1"},
    {"x >= 1", 0, 0, "1 - 1"},
    {"x <= 0", 0, -1, "0 - 1"},
    {"2 < x", 1, 1, "3 - 2"},
    {"y > -1", 1, 0, "-1 - -1"},
    // boolean operators
    {"!(x > 2)", 0, 1, "-(1 - 2)"},
    {"not x > 2", 1, -1, "-(3 - 2)"},
    {"x > 0.5 & y < -0.5", 0, -0.5, "min(0.5, -0.5 - 0)"},
    {"x > 0.5 and y < -0.5", 0, -0.5, "same with the word"},
    {"x > 0.5 | y < -0.5", 0, 0.5, "max(0.5, -0.5)"},
    {"x > 0.5 or y < -0.5", 0, 0.5, "same with the word"},
    {"x > 2 -> y > 1", 0, 1, "max(-(-1), -1)"},
    {"x > 2 implies y > 1", 1, -1, "max(-(1), -2)"},
    {"x > 0 & y > -2 & x < 10", 1, 1, "min(3, 1, 7)"},
    // F and G over [t+a, t+b]; x - 2 = [-1, 1, -4, -1.5, 2]
    {"F[0,4](x > 2)", 0, 2, "max of all"},
    {"F[1,2](x > 2)", 0, 1, "max(1, -4)"},
    {"eventually[1:2](x > 2)", 0, 1, "RTAMT spelling"},
    {"F[0,0](x > 2)", 1, 1, "the sample itself"},
    {"F[1,2](x > 2)", 2, 2, "max(-1.5, 2)"},
    {"G[0,4](x > 2)", 0, -4, "min of all"},
    {"G[0,1](x > 0)", 0, 1, "min(1, 3)"},
    {"always[0:1](x > 0)", 1, -2, "min(3, -2)"},
    // windows past the end are cut to the samples there are
    {"F[3,10](x > 2)", 0, 2, "max(-1.5, 2), t = 5..10 missing"},
    {"G[2,10](x < 5)", 0, 1, "min(7, 4.5, 1)"},
    {"F[5,9](x > 0)", 0, -kInf, "no sample: -inf"},
    {"G[5,9](x > 0)", 0, kInf, "no sample: +inf"},
    {"F[1,3](x > 0)", 4, -kInf, "t + 1 > 4"},
    {"G[0,3](x > 0)", 4, 4, "only t = 4"},
    // until; rho1 = 1 - y = [1, 2, -1, -1, 4], rho2 = x - 2 = [-1, 1, -4, -1.5, 2]
    {"(y < 1) U[0,4] (x > 2)", 0, 1, "max(-1, 1, -4, -1.5, -1): t'=1 gives min(1, min(1, 2))"},
    {"(y < 1) until[0:4] (x > 2)", 0, 1, "RTAMT spelling"},
    {"(y < 1) U[2,4] (x > 2)", 0, -1, "max(min(-4,-1), min(-1.5,-1), min(2,-1))"},
    {"(y < 1) U[0,0] (x > 2)", 0, -1, "min(-1, 1)"},
    {"(y < 1) U[0,2] (x > 2)", 2, -1, "max(min(-4,-1), min(-1.5,-1), min(2,-1))"},
    {"(y < 1) U[3,8] (x > 2)", 0, -1, "t' in {3, 4}: max(min(-1.5,-1), min(2,-1))"},
    {"(y < 1) U[6,8] (x > 2)", 0, -kInf, "no t'"},
    {"(x > -5) U[1,2] (y > 1)", 0, 1, "rho1 all > 1: max(min(-2,...), min(1, min(6,8,3)))"},
    // nesting; F[0,1](x > 2) at t = [1, 1, -1.5, 2, 2]
    {"G[0,2](F[0,1](x > 2))", 0, -1.5, "min(1, 1, -1.5)"},
    {"always[0:2](eventually[0:1](x > 1.5))", 0, -1, "F = [1.5, 1.5, -1]; min"},
    {"F[0,2](G[0,1](x > 0))", 0, 1, "G = [1, -2, -2]; max"},
    {"G[0,4](F[0,2](x > 2))", 0, 1, "F = [1, 1, 2, 2, 2] (cut); min"},
    {"F[0,4](G[0,3](x > -3))", 0, 7, "G = [1, 1, 1, 3.5, 7] (cut); max"},
    {"!F[0,4](x > 2)", 0, -2, "-(2)"},
    {"G[0,4](x > -3 -> F[0,1](y > 1))", 0, -4,
     "F = [-1, 1, 1, 1, -4], -(x+3) = [-4,-6,-1,-3.5,-7]; max = [-1,1,1,1,-4]; min"},
    {"F[1,3](x > 2 & y > 1)", 0, -1.5, "max(min(1,-2), min(-4,1), min(-1.5,1))"},
    {"(G[0,1](x > -3)) U[0,2] (F[0,1](y > 1))", 0, 1,
     "rho1 = [4, 1, 1], rho2 = [-1, 1, 1]; max(min(-1,4), min(1,1), min(1,1))"},
    {"G[1,3]((x > 0) U[0,1] (y > 1))", 0, -2,
     "U at 1: max(min(-2,3), min(1,min(3,-2))) = -2; at 2: max(min(1,-2), min(1,-2)) = -2; "
     "at 3: max(min(1,0.5), min(-4,0.5)) = 0.5; min"},
    // arithmetic
    {"abs(y) > 1.5", 1, -0.5, "|-1| - 1.5"},
    {"min(x, y) > 0", 1, -1, "min(3, -1)"},
    {"max(x, y) > 0", 1, 3, "max(3, -1)"},
    {"min(x, y, 0.5) < 1", 1, 2, "1 - min(3, -1, 0.5)"},
    {"x * y - x / 2 > -x^2", 1, 4.5, "(-3 - 1.5) - (-9)"},
    {"-x^2 < -2^2", 0, -3, "-4 - (-(1))"},
    {"2^3^2 > 0", 0, 512, "2^(3^2)"},
    {"x ** 2 > 0", 1, 9, "RTAMT power"},
    {"x - y - 1 > 0", 1, 3, "(3 - -1) - 1"},
    {"(x - 1.5)^2 + y^2 > 0.25", 3, 4.75, "(0.5 - 1.5)^2 + 2^2 - 0.25"},
    {"x / 0.5 > 1", 3, 0, "0.5/0.5 - 1"},
    // precedence: & binds tighter than |, ! tighter than &, -> is right-associative
    {"x > 2 | x < 0 & y > 1", 1, 1, "max(1, min(-3, -2)); (a|b)&c would give -2"},
    {"!x > 2 & y > 0", 1, -1, "min(-1, -1); !(a&b) would give 1"},
    {"x > 0 -> y > 0 -> x > 5", 2, 2, "max(2, max(-2, -7)); left-assoc would give -2"},
};

TEST(Robustness, HandComputedTable) {
  const Trace trace = example_trace();
  for (const Case& c : kCases) {
    SCOPED_TRACE(::testing::Message() << c.formula << " at t=" << c.t << " (" << c.why << ")");
    const Formula f = parse_formula(c.formula, kNames);
    const double value = robustness(f, trace, c.t);
    EXPECT_DOUBLE_EQ(value, c.expected);
  }
}

TEST(Robustness, SqrtOfSquaresIsTheDistance) {
  const Formula f = parse_formula("sqrt(x^2 + y^2) < 2", kNames);
  EXPECT_NEAR(robustness(f, example_trace(), 2), 2 - 2 * std::sqrt(2.0), 1e-15);  // |(-2, 2)| = 2√2
}

TEST(Robustness, SignalAtEveryStep) {
  const Formula f = parse_formula("F[0,1](x > 2)", kNames);
  const std::vector<double> expected = {1, 1, -1.5, 2, 2};  // the last two cut at the end
  EXPECT_EQ(robustness_signal(f, example_trace()), expected);
}

TEST(Robustness, NaNPoisonsEveryWindowItIsIn) {
  const Trace trace = example_trace();
  // sqrt(y) is NaN where y < 0: t = 1 and t = 4.
  EXPECT_TRUE(std::isnan(robustness(parse_formula("sqrt(y) > 0", kNames), trace, 1)));
  EXPECT_TRUE(std::isnan(robustness(parse_formula("F[0,4](sqrt(y) > 0)", kNames), trace)));
  EXPECT_TRUE(std::isnan(robustness(parse_formula("G[0,1](sqrt(y) > 0) | x > 0", kNames), trace)));
  EXPECT_DOUBLE_EQ(robustness(parse_formula("F[2,3](sqrt(y) > 1)", kNames), trace),
                   std::sqrt(2.0) - 1);
}

TEST(Robustness, DivisionByZeroIsInfinite) {
  EXPECT_EQ(robustness(parse_formula("x / 0 > 0", kNames), example_trace()), kInf);
}

TEST(Robustness, ChecksItsArguments) {
  const Formula f = parse_formula("x > 0", kNames);
  EXPECT_THROW(robustness(f, example_trace(), 5), InvalidArgument);
  EXPECT_THROW(robustness(f, example_trace(), -1), InvalidArgument);
  EXPECT_THROW(robustness(f, Trace(2, {})), InvalidArgument);
  const std::vector<std::string> three = {"a", "b", "c"};
  EXPECT_THROW(robustness(parse_formula("c > 0", three), example_trace()), InvalidArgument);
  EXPECT_THROW(Trace(2, {1, 2, 3}), InvalidArgument);
  EXPECT_THROW(Trace(0, {}), InvalidArgument);
}

TEST(Formula, HorizonAddsUpperBounds) {
  const auto h = [](const char* text) { return horizon(parse_formula(text, kNames)); };
  EXPECT_EQ(h("x > 0"), 0);
  EXPECT_EQ(h("F[2,5](x > 0)"), 5);
  EXPECT_EQ(h("G[0,2](F[1,3](x > 0))"), 5);
  EXPECT_EQ(h("(x > 0) U[1,4] (G[0,2](y > 0))"), 6);
  EXPECT_EQ(h("F[0,15](x > 2) & G[0,10](y > 0)"), 15);
  EXPECT_EQ(h("!G[0,7](x > 0) -> F[0,1](y > 0)"), 7);
}

TEST(Formula, FactoriesCheckArguments) {
  const Formula p = Formula::predicate(Expr::signal(0, "x"), Comparison::Greater, Expr::number(0));
  EXPECT_THROW(Formula::eventually(3, 2, p), InvalidArgument);
  EXPECT_THROW(Formula::always(-1, 2, p), InvalidArgument);
  EXPECT_THROW(Formula::until(0, kMaxBound + 1, p, p), InvalidArgument);
  EXPECT_THROW(Formula::conjunction({p}), InvalidArgument);
  EXPECT_THROW(Expr::number(kInf), InvalidArgument);
  EXPECT_THROW(Expr::signal(-1, "x"), InvalidArgument);
  EXPECT_THROW(Expr::signal(0, "2x"), InvalidArgument);
  // Horizons add up: two nested bounds of kMaxBound exceed it.
  EXPECT_THROW(Formula::always(0, kMaxBound, Formula::eventually(0, kMaxBound, p)), InvalidArgument);
  Formula deep = p;
  EXPECT_THROW(
      {
        for (int i = 0; i < kMaxDepth + 1; ++i) deep = Formula::negation(deep);
      },
      InvalidArgument);
}

TEST(Formula, ConjunctionsFlatten) {
  const Formula a = parse_formula("x > 0 & (y > 0 & x < 1)", kNames);
  const Formula b = parse_formula("(x > 0 & y > 0) & x < 1", kNames);
  EXPECT_EQ(a, b);
  EXPECT_EQ(a.operands().size(), 3u);
  EXPECT_EQ(to_string(a), "x > 0 & y > 0 & x < 1");
}

TEST(Formula, BuiltByHandEqualsParsed) {
  const Expr x = Expr::signal(0, "x");
  const Formula built = Formula::eventually(
      0, 15, Formula::predicate(Expr::binary(ExprKind::Sub, x, Expr::number(1.57)), Comparison::Greater,
                                Expr::unary(ExprKind::Neg, Expr::number(2))));
  EXPECT_EQ(built, parse_formula("F[0,15](x - 1.57 > -2)", kNames));
  EXPECT_EQ(to_string(built), "F[0,15](x - 1.57 > -2)");
}

// Eq. 5 read literally, recursively, with the cut rule: the reference for the offline evaluator.
double nmin(double a, double b) { return std::isnan(a) || std::isnan(b) ? NAN : std::min(a, b); }
double nmax(double a, double b) { return std::isnan(a) || std::isnan(b) ? NAN : std::max(a, b); }

double direct_expr(const Expr& e, const Trace& trace, int t) {
  const auto ops = e.operands();
  const auto arg = [&](std::size_t i) { return direct_expr(ops[i], trace, t); };
  switch (e.kind()) {
    case ExprKind::Number: return e.value();
    case ExprKind::Signal: return trace.at(t, e.signal_index());
    case ExprKind::Neg: return -arg(0);
    case ExprKind::Abs: return std::fabs(arg(0));
    case ExprKind::Sqrt: return std::sqrt(arg(0));
    case ExprKind::Add: return arg(0) + arg(1);
    case ExprKind::Sub: return arg(0) - arg(1);
    case ExprKind::Mul: return arg(0) * arg(1);
    case ExprKind::Div: return arg(0) / arg(1);
    case ExprKind::Pow: return std::pow(arg(0), arg(1));
    case ExprKind::Min: return nmin(arg(0), arg(1));
    case ExprKind::Max: return nmax(arg(0), arg(1));
  }
  return NAN;
}

double direct(const Formula& f, const Trace& trace, int t) {
  const int last = trace.steps() - 1;
  const auto ops = f.operands();
  switch (f.kind()) {
    case FormulaKind::Predicate: {
      const double l = direct_expr(f.left(), trace, t), r = direct_expr(f.right(), trace, t);
      const bool less = f.comparison() == Comparison::Less || f.comparison() == Comparison::LessEqual;
      return less ? r - l : l - r;
    }
    case FormulaKind::Not: return -direct(ops[0], trace, t);
    case FormulaKind::And:
    case FormulaKind::Or: {
      double r = direct(ops[0], trace, t);
      for (std::size_t i = 1; i < ops.size(); ++i) {
        const double x = direct(ops[i], trace, t);
        r = f.kind() == FormulaKind::And ? nmin(r, x) : nmax(r, x);
      }
      return r;
    }
    case FormulaKind::Implies: return nmax(-direct(ops[0], trace, t), direct(ops[1], trace, t));
    case FormulaKind::Eventually:
    case FormulaKind::Always: {
      const bool ev = f.kind() == FormulaKind::Eventually;
      double r = ev ? -kInf : kInf;
      for (int u = t + f.lower(); u <= std::min(t + f.upper(), last); ++u)
        r = ev ? nmax(r, direct(ops[0], trace, u)) : nmin(r, direct(ops[0], trace, u));
      return r;
    }
    case FormulaKind::Until: {
      double best = -kInf;
      for (int u = t + f.lower(); u <= std::min(t + f.upper(), last); ++u) {
        double m = direct(ops[1], trace, u);
        for (int w = t; w <= u; ++w) m = nmin(m, direct(ops[0], trace, w));
        best = nmax(best, m);
      }
      return best;
    }
  }
  return NAN;
}

TEST(Robustness, OfflineEqualsTheLiteralDefinition) {
  Rng rng(11);
  for (int i = 0; i < 1500; ++i) {
    const Formula f = testing::random_formula(rng, 4, 3);
    const Trace trace = testing::random_trace(rng, 1 + testing::pick(rng, 10));
    const std::vector<double> all = robustness_signal(f, trace);
    for (int t = 0; t < trace.steps(); ++t) {
      const double expected = direct(f, trace, t);
      const double got = all[static_cast<std::size_t>(t)];
      ASSERT_TRUE(got == expected || (std::isnan(got) && std::isnan(expected)))
          << to_string(f) << " at t=" << t << ": " << got << " vs " << expected;
    }
  }
}

}  // namespace
}  // namespace dsrl::spec
