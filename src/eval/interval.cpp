#include "dsrl/eval/interval.h"

#include <fmt/format.h>

#include <cmath>

#include "dsrl/core/error.h"

namespace dsrl::eval {

std::string to_string(IntervalMethod method) {
  return method == IntervalMethod::wilson ? "wilson" : "clopper-pearson";
}

IntervalMethod parse_interval_method(std::string_view name) {
  if (name == "wilson") return IntervalMethod::wilson;
  if (name == "clopper-pearson") return IntervalMethod::clopper_pearson;
  throw InvalidArgument(
      fmt::format("unknown interval method '{}' (valid: wilson, clopper-pearson)", name));
}

double normal_quantile(double p) {
  require(p > 0.0 && p < 1.0, fmt::format("normal_quantile: p must be in (0, 1) (got {})", p));
  // Acklam's rational approximation (relative error < 1.2e-9), then one Halley step on
  // Phi(x) - p with erfc, which brings it to double precision.
  static constexpr double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,
                                 -2.759285104469687e+02, 1.383577518672690e+02,
                                 -3.066479806614716e+01, 2.506628277459239e+00};
  static constexpr double b[] = {-5.447609879822406e+01, 1.615858368580409e+02,
                                 -1.556989798598866e+02, 6.680131188771972e+01,
                                 -1.328068155288572e+01};
  static constexpr double c[] = {-7.784894002430293e-03, -3.223964580411365e-01,
                                 -2.400758277161838e+00, -2.549732539343734e+00,
                                 4.374664141464968e+00,  2.938163982698783e+00};
  static constexpr double d[] = {7.784695709041462e-03, 3.224671290700398e-01,
                                 2.445134137142996e+00, 3.754408661907416e+00};
  constexpr double p_low = 0.02425;
  double x = 0.0;
  if (p < p_low) {
    const double q = std::sqrt(-2.0 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  } else if (p <= 1.0 - p_low) {
    const double q = p - 0.5;
    const double r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1.0);
  } else {
    const double q = std::sqrt(-2.0 * std::log(1.0 - p));
    x = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  }
  const double e = 0.5 * std::erfc(-x / std::sqrt(2.0)) - p;
  const double u = e * std::sqrt(2.0 * M_PI) * std::exp(x * x / 2.0);
  return x - u / (1.0 + x * u / 2.0);
}

namespace {

// Lentz's continued fraction for the incomplete beta (Numerical Recipes, betacf).
double beta_continued_fraction(double a, double b, double x) {
  constexpr double tiny = 1e-300;
  constexpr double eps = 1e-15;
  const double qab = a + b;
  const double qap = a + 1.0;
  const double qam = a - 1.0;
  double c = 1.0;
  double d = 1.0 - qab * x / qap;
  if (std::abs(d) < tiny) d = tiny;
  d = 1.0 / d;
  double h = d;
  for (int m = 1; m <= 10000; ++m) {
    const int m2 = 2 * m;
    double aa = m * (b - m) * x / ((qam + m2) * (a + m2));
    d = 1.0 + aa * d;
    if (std::abs(d) < tiny) d = tiny;
    c = 1.0 + aa / c;
    if (std::abs(c) < tiny) c = tiny;
    d = 1.0 / d;
    h *= d * c;
    aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
    d = 1.0 + aa * d;
    if (std::abs(d) < tiny) d = tiny;
    c = 1.0 + aa / c;
    if (std::abs(c) < tiny) c = tiny;
    d = 1.0 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1.0) < eps) break;
  }
  return h;
}

// The p-quantile of Beta(a, b) by bisection on I_x(a, b): monotone in x, so bisection is safe and
// 200 halvings reach the resolution of a double.
double beta_quantile(double p, double a, double b) {
  double lo = 0.0;
  double hi = 1.0;
  for (int i = 0; i < 200 && hi - lo > 1e-16; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (incomplete_beta(a, b, mid) < p) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return 0.5 * (lo + hi);
}

void check_counts(long successes, long trials, double confidence) {
  require(trials >= 1, fmt::format("binomial interval: trials must be >= 1 (got {})", trials));
  require(successes >= 0 && successes <= trials,
          fmt::format("binomial interval: successes must be in [0, {}] (got {})", trials,
                      successes));
  require(confidence > 0.0 && confidence < 1.0,
          fmt::format("binomial interval: confidence must be in (0, 1) (got {})", confidence));
}

}  // namespace

double incomplete_beta(double a, double b, double x) {
  require(a > 0.0 && b > 0.0,
          fmt::format("incomplete_beta: a and b must be > 0 (got {}, {})", a, b));
  require(x >= 0.0 && x <= 1.0, fmt::format("incomplete_beta: x must be in [0, 1] (got {})", x));
  if (x == 0.0) return 0.0;
  if (x == 1.0) return 1.0;
  const double log_front = std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) +
                           a * std::log(x) + b * std::log1p(-x);
  const double front = std::exp(log_front);
  // The continued fraction converges fast for x < (a + 1) / (a + b + 2); use the symmetry
  // I_x(a, b) = 1 - I_{1-x}(b, a) on the other side.
  if (x < (a + 1.0) / (a + b + 2.0)) return front * beta_continued_fraction(a, b, x) / a;
  return 1.0 - front * beta_continued_fraction(b, a, 1.0 - x) / b;
}

Interval wilson_interval(long successes, long trials, double confidence) {
  check_counts(successes, trials, confidence);
  const double z = normal_quantile(0.5 + confidence / 2.0);
  const double n = static_cast<double>(trials);
  const double p = static_cast<double>(successes) / n;
  const double z2 = z * z;
  const double centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
  const double half = z / (1.0 + z2 / n) * std::sqrt(p * (1.0 - p) / n + z2 / (4.0 * n * n));
  // At 0 or N successes the formula gives exactly 0 or 1 up to rounding; pin it.
  const double lo = successes == 0 ? 0.0 : std::max(0.0, centre - half);
  const double hi = successes == trials ? 1.0 : std::min(1.0, centre + half);
  return {lo, hi};
}

Interval clopper_pearson_interval(long successes, long trials, double confidence) {
  check_counts(successes, trials, confidence);
  const double alpha = 1.0 - confidence;
  const double k = static_cast<double>(successes);
  const double n = static_cast<double>(trials);
  const double lo = successes == 0 ? 0.0 : beta_quantile(alpha / 2.0, k, n - k + 1.0);
  const double hi = successes == trials ? 1.0 : beta_quantile(1.0 - alpha / 2.0, k + 1.0, n - k);
  return {lo, hi};
}

Interval binomial_interval(long successes, long trials, double confidence, IntervalMethod method) {
  return method == IntervalMethod::wilson ? wilson_interval(successes, trials, confidence)
                                          : clopper_pearson_interval(successes, trials, confidence);
}

}  // namespace dsrl::eval
