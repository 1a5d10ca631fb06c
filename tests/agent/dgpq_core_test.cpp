#include "dsrl/agent/dgpq_core.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "dsrl/core/error.h"
#include "dsrl/core/random.h"

namespace dsrl::agent {
namespace {

Vector vec(std::initializer_list<double> values) {
  Vector v(static_cast<int>(values.size()));
  int i = 0;
  for (double x : values) v[i++] = x;
  return v;
}

TEST(LipschitzEnvelope, EmptyIsVmax) {
  LipschitzEnvelope e(2, 3.0, 7.5, 10);
  EXPECT_DOUBLE_EQ(e.value(vec({0.0, 0.0})), 7.5);
  EXPECT_DOUBLE_EQ(e.value(vec({100.0, -3.0})), 7.5);
}

TEST(LipschitzEnvelope, ConesByHand) {
  LipschitzEnvelope e(2, 2.0, 10.0, 10);
  ASSERT_EQ(e.add(vec({0.0, 0.0}), 1.0), LipschitzEnvelope::AddResult::added);
  EXPECT_DOUBLE_EQ(e.value(vec({0.0, 0.0})), 1.0);
  EXPECT_DOUBLE_EQ(e.value(vec({3.0, 4.0})), 10.0);  // the cone gives 1 + 2 * 5 = 11: capped
  EXPECT_DOUBLE_EQ(e.value(vec({0.0, 1.5})), 4.0);
  ASSERT_EQ(e.add(vec({1.0, 0.0}), -0.5), LipschitzEnvelope::AddResult::added);
  // At (0.5, 0): min(1 + 1, -0.5 + 1) = 0.5. The first cone is not redundant (1 < -0.5 + 2).
  EXPECT_DOUBLE_EQ(e.value(vec({0.5, 0.0})), 0.5);
  EXPECT_DOUBLE_EQ(e.value(vec({0.0, 0.0})), 1.0);
  EXPECT_EQ(e.size(), 2);
  // A cone at (0, 0) with value -1.5 makes the old (0, 0) point redundant (-1.5 <= 1) but not the
  // one at (1, 0) (-1.5 + 2 = 0.5 > -0.5).
  ASSERT_EQ(e.add(vec({0.0, 0.0}), -1.5), LipschitzEnvelope::AddResult::added);
  EXPECT_EQ(e.size(), 2);
  EXPECT_DOUBLE_EQ(e.value(vec({1.0, 0.0})), -0.5);
  EXPECT_DOUBLE_EQ(e.value(vec({0.0, 0.0})), -1.5);
}

TEST(LipschitzEnvelope, MatchesBruteForceAndPrunesOnlyRedundantPoints) {
  Rng rng(5);
  const int dim = 3;
  const double L = 1.7;
  const double vmax = 4.0;
  LipschitzEnvelope e(dim, L, vmax, 1000);
  std::vector<Vector> points;
  std::vector<double> values;
  for (int n = 0; n < 200; ++n) {
    Vector s(dim);
    for (int i = 0; i < dim; ++i) s[i] = rng.uniform(-2.0, 2.0);
    const double mu = rng.uniform(-5.0, 5.0);
    e.add(s, mu);
    points.push_back(s);
    values.push_back(mu);
  }
  EXPECT_LT(e.size(), 200);  // some cones were redundant
  for (int trial = 0; trial < 500; ++trial) {
    Vector x(dim);
    for (int i = 0; i < dim; ++i) x[i] = rng.uniform(-3.0, 3.0);
    double brute = vmax;
    for (std::size_t j = 0; j < points.size(); ++j)
      brute = std::min(brute, values[j] + L * (points[j] - x).norm());
    EXPECT_NEAR(e.value(x), brute, 1e-12);
  }
}

TEST(LipschitzEnvelope, NotLowerAndFull) {
  LipschitzEnvelope e(1, 1.0, 10.0, 2);
  EXPECT_EQ(e.add(vec({0.0}), 12.0), LipschitzEnvelope::AddResult::not_lower);
  EXPECT_EQ(e.add(vec({0.0}), 0.0), LipschitzEnvelope::AddResult::added);
  EXPECT_EQ(e.add(vec({0.5}), 0.6), LipschitzEnvelope::AddResult::not_lower);  // Q̂(0.5) = 0.5
  EXPECT_EQ(e.size(), 1);
  EXPECT_EQ(e.add(vec({5.0}), 0.0), LipschitzEnvelope::AddResult::added);
  EXPECT_EQ(e.add(vec({-5.0}), 0.0), LipschitzEnvelope::AddResult::full);
  EXPECT_DOUBLE_EQ(e.value(vec({-5.0})), 5.0);
  // A point that dominates an old one replaces it even when the store is full.
  EXPECT_EQ(e.add(vec({5.0}), -1.0), LipschitzEnvelope::AddResult::added);
  EXPECT_EQ(e.size(), 2);
  EXPECT_THROW(e.add(vec({0.0, 1.0}), 0.0), InvalidArgument);
  EXPECT_THROW(LipschitzEnvelope(1, -1.0, 1.0, 1), InvalidArgument);
}

// sf2 = 1, sn2 = 0.1: after m observations at the same s the GP variance there is
// 0.1 / (0.1 + m) and the posterior mean of a constant residual y is m y / (m + 0.1).
DgpqParameters hand_parameters() {
  DgpqParameters p;
  p.epsilon1 = 0.5;
  p.lipschitz = 2.0;
  p.variance_tolerance = 0.02;  // crossed at m = 5: 0.1/5.1 = 0.0196 <= 0.02 < 0.1/4.1
  p.gamma = 1.0;
  p.v_max = 10.0;
  p.gp.length_scale = 1.0;
  p.gp.signal_variance = 1.0;
  p.gp.noise_variance = 0.1;
  p.gp.budget = 20;
  return p;
}

TEST(Dgpq, DelayedUpdateFiresWhenVarianceCrossesTolerance) {
  Dgpq agent(1, 2, hand_parameters());
  const Vector s = vec({0.0});
  const Vector other = vec({3.0});
  // Some data in the other action's GP, to see that the update resets every GP.
  agent.observe(other, 1, -1.0, other, true);
  EXPECT_EQ(agent.gp(1).observations(), 1);
  for (int m = 1; m <= 4; ++m) {
    const auto outcome = agent.observe(s, 0, 0.0, s, true);
    EXPECT_TRUE(outcome.gp_updated);
    EXPECT_FALSE(outcome.delayed_update);
    EXPECT_DOUBLE_EQ(outcome.target, 0.0);
    EXPECT_NEAR(agent.gp_variance(s, 0), 0.1 / (0.1 + m), 1e-12);
    EXPECT_NEAR(agent.gp_mean(s, 0), 10.0 - m * 10.0 / (m + 0.1), 1e-10);
  }
  const auto outcome = agent.observe(s, 0, 0.0, s, true);
  EXPECT_TRUE(outcome.delayed_update);
  EXPECT_EQ(agent.delayed_updates(), 1);
  // mu_GP = 10 - 5 * 10 / 5.1; the new point is mu_GP + eps1.
  const double expected = 10.0 - 50.0 / 5.1 + 0.5;
  EXPECT_NEAR(agent.q_value(s, 0), expected, 1e-10);
  EXPECT_NEAR(agent.q_value(vec({1.0}), 0), expected + 2.0, 1e-10);
  EXPECT_DOUBLE_EQ(agent.q_value(s, 1), 10.0);
  // Reset: both GPs are back at the prior, whose mean is the new Q̂.
  EXPECT_EQ(agent.gp(0).size(), 0);
  EXPECT_EQ(agent.gp(1).observations(), 0);
  EXPECT_NEAR(agent.gp_mean(s, 0), expected, 1e-10);
  EXPECT_DOUBLE_EQ(agent.gp_variance(s, 0), 1.0);
}

TEST(Dgpq, NoUpdateWhenTheDropIsSmall) {
  // Targets 9.5: the GP mean converges towards 9.5, never more than 2 eps1 = 1 below Q̂ = 10.
  Dgpq agent(1, 1, hand_parameters());
  const Vector s = vec({0.0});
  for (int m = 1; m <= 5; ++m) {
    const auto outcome = agent.observe(s, 0, 9.5, s, true);
    EXPECT_TRUE(outcome.gp_updated);
    EXPECT_FALSE(outcome.delayed_update);
  }
  // The variance is now below tolerance: further samples at s are ignored (the "delay").
  const auto outcome = agent.observe(s, 0, 9.5, s, true);
  EXPECT_FALSE(outcome.gp_updated);
  EXPECT_EQ(agent.gp(0).observations(), 5);
  EXPECT_DOUBLE_EQ(agent.q_value(s, 0), 10.0);
  EXPECT_EQ(agent.delayed_updates(), 0);
}

TEST(Dgpq, BellmanTargetBootstrapsFromTheEnvelope) {
  DgpqParameters p = hand_parameters();
  p.gamma = 0.9;
  Dgpq agent(1, 2, p);
  const Vector s = vec({0.0});
  const Vector next = vec({1.0});
  EXPECT_DOUBLE_EQ(agent.observe(s, 0, -1.0, next, false).target, -1.0 + 0.9 * 10.0);
  EXPECT_DOUBLE_EQ(agent.observe(s, 0, -1.0, next, true).target, -1.0);
}

TEST(Dgpq, GreedyBreaksTiesUniformlyAndReproducibly) {
  Dgpq agent(1, 3, hand_parameters());
  const Vector s = vec({0.0});
  Rng rng(42);
  std::array<int, 3> counts{};
  std::vector<int> first;
  for (int i = 0; i < 3000; ++i) {
    const int a = agent.greedy_action(s, rng);
    ++counts[a];
    if (i < 20) first.push_back(a);
  }
  for (int c : counts) EXPECT_NEAR(c, 1000, 100);
  Rng again(42);
  for (int a : first) EXPECT_EQ(agent.greedy_action(s, again), a);
  // Lower Q̂ for actions 0 and 2 at s: action 1 is the unique maximum, no draw needed.
  for (int a : {0, 2}) {
    for (int m = 0; m < 5; ++m) agent.observe(s, a, 0.0, s, true);
  }
  EXPECT_LT(agent.q_value(s, 0), 10.0);
  EXPECT_LT(agent.q_value(s, 2), 10.0);
  Rng untouched(1);
  const auto before = untouched.state();
  EXPECT_EQ(agent.greedy_action(s, untouched), 1);
  EXPECT_EQ(untouched.state(), before);
}

TEST(Dgpq, RejectsBadInput) {
  DgpqParameters p = hand_parameters();
  EXPECT_THROW(Dgpq(0, 2, p), InvalidArgument);
  EXPECT_THROW(Dgpq(1, 0, p), InvalidArgument);
  p.epsilon1 = 0.0;
  EXPECT_THROW(Dgpq(1, 2, p), InvalidArgument);
  p = hand_parameters();
  p.gamma = 1.5;
  EXPECT_THROW(Dgpq(1, 2, p), InvalidArgument);
  Dgpq agent(1, 2, hand_parameters());
  EXPECT_THROW(agent.q_value(vec({0.0}), 2), InvalidArgument);
  EXPECT_THROW(agent.q_value(vec({0.0, 1.0}), 0), InvalidArgument);
  EXPECT_THROW(agent.observe(vec({0.0}), 0, std::nan(""), vec({0.0}), true), InvalidArgument);
}

}  // namespace
}  // namespace dsrl::agent
