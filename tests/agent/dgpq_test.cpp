// DGPQ on environments: the PAC numbers of Theorem V.4, the training loop's determinism, learning
// the chain task, and input checks.

#include "dsrl/agent/dgpq.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "dsrl/core/error.h"
#include "dsrl/env/env.h"
#include "dsrl/task/registry.h"

namespace dsrl::agent {
namespace {

env::Env chain_env(int length) {
  env::EnvConfig c;
  c.reward = reward::RewardKind::ds_pac;
  c.observation = env::ObservationKind::rmdp_compact;
  return env::Env(task::builtin_task("chain:" + std::to_string(length)), c);
}

TEST(PacBound, FarthestCornerByHand) {
  Vector low(2), high(2), p(2);
  low << 0.0, 0.0;
  high << 1.0, 2.0;
  p << 0.25, 0.5;
  // Farthest corner (1, 2): sqrt(0.75^2 + 1.5^2).
  EXPECT_DOUBLE_EQ(max_distance_to_point(Box(low, high), p), std::sqrt(0.5625 + 2.25));
  EXPECT_THROW(max_distance_to_point(Box(low, high), Vector::Zero(3)), InvalidArgument);
}

TEST(PacBound, DcMotorDiscreteNumbers) {
  const task::Task task = task::builtin_task("dcmotor-discrete");
  const PacBound b = pac_bound(task, 100, {}, 1.0, 0.05);
  EXPECT_DOUBLE_EQ(b.epsilon_ds, 1.0 / 20.0);
  // Box [0, pi] x [-1, 1]^2, centre (pi/2, 0, 0): every corner is at sqrt(pi^2/4 + 2).
  const double d_max = std::sqrt(std::numbers::pi * std::numbers::pi / 4.0 + 2.0);
  EXPECT_NEAR(b.d_max, d_max, 1e-12);
  EXPECT_DOUBLE_EQ(b.mu, 0.5);
  EXPECT_DOUBLE_EQ(b.v_min, -10.0);
  EXPECT_NEAR(b.v_max, 10.0 + (d_max - 0.5) * 99.0, 1e-9);
  EXPECT_THROW(pac_bound(task, 100, {}, -1.0, 0.05), InvalidArgument);
  EXPECT_THROW(pac_bound(task, 100, {}, 1.0, 1.5), InvalidArgument);
  EXPECT_THROW(pac_bound(task, 0, {}, 1.0, 0.05), InvalidArgument);
}

DgpqConfig chain_config() {
  DgpqConfig c;  // plain defaults: no feature weights
  c.relative_to_balance = true;
  c.learner.epsilon1 = 0.1;
  c.learner.lipschitz = 5.0;
  c.learner.variance_tolerance = 0.3;
  c.learner.gp.length_scale = 0.1;
  c.eval_points = 3;
  c.eval_every = 1;
  return c;
}

TEST(Dgpq, SameSeedSameRows) {
  const env::Env env = chain_env(4);
  Rng a(9), b(9);
  const auto r1 = train_dgpq(env, chain_config(), 8, a);
  const auto r2 = train_dgpq(env, chain_config(), 8, b);
  ASSERT_EQ(r1.rows.size(), 8u);
  ASSERT_EQ(r1.rows.size(), r2.rows.size());
  for (std::size_t i = 0; i < r1.rows.size(); ++i) {
    EXPECT_EQ(r1.rows[i].steps, r2.rows[i].steps);
    EXPECT_EQ(r1.rows[i].ds_rate, r2.rows[i].ds_rate);
    EXPECT_EQ(r1.rows[i].mean_return, r2.rows[i].mean_return);
    EXPECT_EQ(r1.rows[i].delayed_updates, r2.rows[i].delayed_updates);
  }
  EXPECT_EQ(a.state(), b.state());
}

TEST(Dgpq, LearnsTheChain) {
  // chain:4 with T = 6: the agent must take "next" at least 4 times in 6 steps. Under ds-pac every
  // evaluation episode returns exactly R_reach (10) or R_fail (-10), so mean_return = 20 ds - 10.
  const env::Env env = chain_env(4);
  Rng rng(3);
  const auto result = train_dgpq(env, chain_config(), 30, rng);
  EXPECT_DOUBLE_EQ(result.final_ds_rate, 1.0);
  for (const auto& row : result.rows) EXPECT_NEAR(row.mean_return, 20.0 * row.ds_rate - 10.0, 1e-9);
  EXPECT_GT(result.delayed_updates, 0);
}

TEST(Dgpq, RejectsContinuousActionsAndBadConfig) {
  env::EnvConfig c;
  c.reward = reward::RewardKind::ds_pac;
  const env::Env continuous(task::builtin_task("dcmotor"), c);
  Rng rng(1);
  EXPECT_THROW(train_dgpq(continuous, chain_config(), 1, rng), InvalidArgument);
  const env::Env env = chain_env(3);
  EXPECT_THROW(train_dgpq(env, chain_config(), 0, rng), InvalidArgument);
  DgpqConfig bad = chain_config();
  bad.feature_weights.assign(env.observation_dim() + 1, 1.0);
  EXPECT_THROW(train_dgpq(env, bad, 1, rng), InvalidArgument);
  bad = chain_config();
  bad.eval_every = 0;
  EXPECT_THROW(train_dgpq(env, bad, 1, rng), InvalidArgument);
}

TEST(Dgpq, TunedFeatureWeightsOnlyWhereTheyWereTuned) {
  env::EnvConfig c;
  c.reward = reward::RewardKind::ds_pac;
  c.observation = env::ObservationKind::rmdp_compact;
  const env::Env tuned(task::builtin_task("dcmotor-discrete"), c);
  EXPECT_EQ(default_dgpq_config(tuned).feature_weights, default_dgpq_config().feature_weights);
  EXPECT_EQ(default_dgpq_config(tuned).feature_weights.size(), 6u);
  c.observation = env::ObservationKind::time;
  EXPECT_TRUE(default_dgpq_config(env::Env(task::builtin_task("dcmotor-discrete"), c))
                  .feature_weights.empty());
  EXPECT_TRUE(default_dgpq_config(chain_env(3)).feature_weights.empty());
}

}  // namespace
}  // namespace dsrl::agent
