#include "dsrl/eval/interval.h"

#include <gtest/gtest.h>

#include <cmath>

#include "dsrl/core/error.h"

namespace dsrl::eval {
namespace {

TEST(NormalQuantile, MatchesTables) {
  EXPECT_NEAR(normal_quantile(0.975), 1.959963984540054, 1e-12);
  EXPECT_NEAR(normal_quantile(0.5), 0.0, 1e-15);
  EXPECT_NEAR(normal_quantile(0.995), 2.575829303548901, 1e-12);
  EXPECT_NEAR(normal_quantile(0.01), -2.326347874040841, 1e-12);
  EXPECT_THROW(normal_quantile(0.0), InvalidArgument);
  EXPECT_THROW(normal_quantile(1.0), InvalidArgument);
}

TEST(IncompleteBeta, ClosedForms) {
  // I_x(1, 1) = x; I_x(a, 1) = x^a; I_x(1, b) = 1 - (1 - x)^b; I_x(2, 2) = 3x^2 - 2x^3.
  EXPECT_NEAR(incomplete_beta(1, 1, 0.3), 0.3, 1e-14);
  EXPECT_NEAR(incomplete_beta(3, 1, 0.7), 0.343, 1e-14);
  EXPECT_NEAR(incomplete_beta(1, 4, 0.2), 1 - std::pow(0.8, 4), 1e-14);
  EXPECT_NEAR(incomplete_beta(2, 2, 0.9), 3 * 0.81 - 2 * 0.729, 1e-14);
  EXPECT_THROW(incomplete_beta(0, 1, 0.5), InvalidArgument);
  EXPECT_THROW(incomplete_beta(1, 1, 1.5), InvalidArgument);
}

// Wilson: centre (p + z^2/2n) / (1 + z^2/n), half-width z/(1 + z^2/n) sqrt(p(1-p)/n + z^2/4n^2).
TEST(Wilson, HandComputedValues) {
  const double z = 1.959963984540054;
  // 5 of 10: centre exactly 1/2; half = z / (10 + z^2) * sqrt(2.5 + z^2 / 4).
  const double half = z / (10 + z * z) * std::sqrt(2.5 + z * z / 4);
  const Interval a = wilson_interval(5, 10);
  EXPECT_NEAR(a.lo, 0.5 - half, 1e-12);
  EXPECT_NEAR(a.hi, 0.5 + half, 1e-12);
  EXPECT_NEAR(a.lo, 0.2366, 1e-4);  // the textbook value
  // 0 of 10: [0, z^2 / (n + z^2)].
  const Interval b = wilson_interval(0, 10);
  EXPECT_EQ(b.lo, 0.0);
  EXPECT_NEAR(b.hi, z * z / (10 + z * z), 1e-12);
  // N of N mirrors 0 of N.
  const Interval c = wilson_interval(10, 10);
  EXPECT_EQ(c.hi, 1.0);
  EXPECT_NEAR(c.lo, 1.0 - b.hi, 1e-12);
  // 865 of 1000 (Table I's DS at T = 15): p = 0.865, z^2/n small.
  const double p = 0.865, n = 1000;
  const double centre = (p + z * z / (2 * n)) / (1 + z * z / n);
  const double h = z / (1 + z * z / n) * std::sqrt(p * (1 - p) / n + z * z / (4 * n * n));
  const Interval d = wilson_interval(865, 1000);
  EXPECT_NEAR(d.lo, centre - h, 1e-12);
  EXPECT_NEAR(d.hi, centre + h, 1e-12);
}

TEST(Wilson, NarrowsWithConfidenceAndRejectsBadInput) {
  const Interval wide = wilson_interval(30, 50, 0.99);
  const Interval narrow = wilson_interval(30, 50, 0.80);
  EXPECT_LT(wide.lo, narrow.lo);
  EXPECT_GT(wide.hi, narrow.hi);
  EXPECT_THROW(wilson_interval(11, 10), InvalidArgument);
  EXPECT_THROW(wilson_interval(-1, 10), InvalidArgument);
  EXPECT_THROW(wilson_interval(0, 0), InvalidArgument);
  EXPECT_THROW(wilson_interval(1, 10, 1.0), InvalidArgument);
}

TEST(ClopperPearson, HandComputedValues) {
  // 0 of n: hi = 1 - (alpha/2)^(1/n); n of n: lo = (alpha/2)^(1/n).
  const Interval a = clopper_pearson_interval(0, 10);
  EXPECT_EQ(a.lo, 0.0);
  EXPECT_NEAR(a.hi, 1 - std::pow(0.025, 0.1), 1e-10);
  const Interval b = clopper_pearson_interval(20, 20);
  EXPECT_NEAR(b.lo, std::pow(0.025, 1.0 / 20), 1e-10);
  EXPECT_EQ(b.hi, 1.0);
  // 1 of 2: lo solves 1 - (1 - p)^2 = 0.025, hi solves p^2 = 0.975.
  const Interval c = clopper_pearson_interval(1, 2);
  EXPECT_NEAR(c.lo, 1 - std::sqrt(0.975), 1e-10);
  EXPECT_NEAR(c.hi, std::sqrt(0.975), 1e-10);
  // 5 of 10, the textbook [0.1871, 0.8129], and wider than Wilson.
  const Interval d = clopper_pearson_interval(5, 10);
  EXPECT_NEAR(d.lo, 0.1871, 1e-4);
  EXPECT_NEAR(d.hi, 0.8129, 1e-4);
  EXPECT_LT(d.lo, wilson_interval(5, 10).lo);
}

TEST(IntervalMethod, NamesRoundTrip) {
  EXPECT_EQ(parse_interval_method("wilson"), IntervalMethod::wilson);
  EXPECT_EQ(parse_interval_method(to_string(IntervalMethod::clopper_pearson)),
            IntervalMethod::clopper_pearson);
  EXPECT_THROW(parse_interval_method("wald"), InvalidArgument);
}

}  // namespace
}  // namespace dsrl::eval
