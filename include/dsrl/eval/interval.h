#pragma once
// Confidence intervals for a binomial rate (a deadline-safe rate measured on N test points).
//
// Wilson's score interval is the default: it never leaves [0, 1], is not degenerate at 0 or N
// successes, and its coverage is close to nominal already at N = 30. Clopper-Pearson (the "exact"
// interval, inverted binomial tails) is offered for callers that want coverage >= nominal for
// every true rate; it is wider.

#include <string>
#include <string_view>
#include <vector>

namespace dsrl::eval {

struct Interval {
  double lo = 0.0;
  double hi = 1.0;
  friend bool operator==(const Interval&, const Interval&) = default;
};

enum class IntervalMethod { wilson, clopper_pearson };

/// "wilson", "clopper-pearson".
std::string to_string(IntervalMethod method);
/// @throws InvalidArgument listing the valid names.
IntervalMethod parse_interval_method(std::string_view name);

/// The standard normal quantile Phi^{-1}(p). @throws InvalidArgument unless 0 < p < 1.
double normal_quantile(double p);

/// The regularised incomplete beta function I_x(a, b). @throws InvalidArgument unless a, b > 0
/// and 0 <= x <= 1.
double incomplete_beta(double a, double b, double x);

/// Wilson's score interval for `successes` out of `trials` at two-sided `confidence`.
/// @throws InvalidArgument unless 0 <= successes <= trials, trials >= 1, 0 < confidence < 1.
Interval wilson_interval(long successes, long trials, double confidence = 0.95);

/// The Clopper-Pearson interval (Beta quantiles), same preconditions as wilson_interval.
Interval clopper_pearson_interval(long successes, long trials, double confidence = 0.95);

Interval binomial_interval(long successes, long trials, double confidence, IntervalMethod method);

}  // namespace dsrl::eval
