#include "dsrl/agent/sac.h"

#include <gtest/gtest.h>

#include "dsrl/core/error.h"
#include "dsrl/task/registry.h"
#include "nn/alloc_counter.h"

namespace dsrl::agent {
namespace {

SacConfig small_config() {
  SacConfig c;
  c.hidden = {32, 32};
  c.batch_size = 64;
  return c;
}

ReplayBuffer random_buffer(int obs, int act, int n, Rng& rng) {
  ReplayBuffer buffer(obs, act, n);
  Eigen::VectorXf o(obs), a(act), o2(obs);
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < obs; ++k) o(k) = static_cast<float>(rng.normal());
    for (int k = 0; k < obs; ++k) o2(k) = static_cast<float>(rng.normal());
    for (int k = 0; k < act; ++k) a(k) = static_cast<float>(rng.uniform(-1, 1));
    buffer.add(o, a, static_cast<float>(rng.normal()), o2, i % 7 == 0);
  }
  return buffer;
}

TEST(SacConfig, RejectsOutOfRangeFields) {
  SacConfig c;
  EXPECT_NO_THROW(c.validate());
  c.batch_size = 0;
  EXPECT_THROW(c.validate(), InvalidArgument);
  c = SacConfig{};
  c.hidden = {};
  EXPECT_THROW(c.validate(), InvalidArgument);
  c = SacConfig{};
  c.gamma = 1.5;
  EXPECT_THROW(c.validate(), InvalidArgument);
  c = SacConfig{};
  c.threads = 3;
  EXPECT_THROW(c.validate(), InvalidArgument);
}

TEST(ReplayBuffer, WrapsAround) {
  ReplayBuffer b(2, 1, 3);
  Eigen::VectorXf o(2), a(1);
  for (int i = 0; i < 5; ++i) {
    o.setConstant(static_cast<float>(i));
    a.setConstant(0.5f);
    b.add(o, a, static_cast<float>(i), o, i == 4);
  }
  EXPECT_EQ(b.size(), 3);
  EXPECT_EQ(b.position(), 2);
  EXPECT_EQ(b.rewards()(0), 3.0f);
  EXPECT_EQ(b.rewards()(1), 4.0f);
  EXPECT_EQ(b.terminated()(1), 1.0f);
  EXPECT_THROW(b.add(Eigen::VectorXf(3), a, 0, o, false), InvalidArgument);
  EXPECT_THROW(ReplayBuffer(0, 1, 3), InvalidArgument);
}

TEST(SacAgent, UpdateAndActAllocateNothing) {
  Rng rng(1);
  ReplayBuffer buffer = random_buffer(5, 2, 500, rng);
  SacAgent agent(5, 2, small_config(), rng);
  agent.update(buffer, rng);
  Eigen::VectorXf obs = Eigen::VectorXf::Ones(5), action(2);
  testing::AllocationGuard guard;
  for (int i = 0; i < 5; ++i) {
    agent.update(buffer, rng);
    agent.act(obs, false, rng, action);
    agent.act(obs, true, rng, action);
  }
  EXPECT_EQ(guard.stats().count, 0u);
}

TEST(SacAgent, UpdateWithDemonstrationsAllocatesNothing) {
  Rng rng(1);
  ReplayBuffer buffer = random_buffer(5, 2, 500, rng);
  ReplayBuffer demos = random_buffer(5, 2, 200, rng);
  SacConfig c = small_config();
  c.demo_share = 0.25;
  c.bc_weight = 1.0;
  SacAgent agent(5, 2, c, rng);
  agent.update(buffer, rng, &demos);
  testing::AllocationGuard guard;
  for (int i = 0; i < 5; ++i) agent.update(buffer, rng, &demos);
  EXPECT_EQ(guard.stats().count, 0u);
}

// With only demonstrations of one action at every observation and a critic that prefers them
// (the Q-filter keeps them), behaviour cloning pulls the actor's mean to that action.
TEST(SacAgent, BehaviourCloningPullsTheMeanToTheDemonstratedAction) {
  Rng rng(3);
  ReplayBuffer buffer = random_buffer(3, 1, 300, rng);
  ReplayBuffer demos(3, 1, 300);
  Eigen::VectorXf o(3), a(1);
  a(0) = 0.6f;
  for (int i = 0; i < 300; ++i) {
    for (int k = 0; k < 3; ++k) o(k) = static_cast<float>(rng.normal());
    demos.add(o, a, 1.0f, o, true);  // demonstrated: reward 1, the buffer's rewards are N(0, 1)
  }
  SacConfig c = small_config();
  c.demo_share = 0.5;
  c.bc_weight = 10.0;
  SacAgent agent(3, 1, c, rng);
  double accepted = 0.0;
  for (int i = 0; i < 1500; ++i) accepted += agent.update(buffer, rng, &demos).bc_accepted / 1500;
  EXPECT_GT(accepted, 0.0);
  Eigen::VectorXf action(1);
  double gap = 0.0;
  for (int i = 0; i < 20; ++i) {
    for (int k = 0; k < 3; ++k) o(k) = static_cast<float>(rng.normal());
    agent.act(o, true, rng, action);
    gap += std::abs(action(0) - 0.6) / 20;
  }
  EXPECT_LT(gap, 0.15);
}

TEST(SacConfig, RejectsOutOfRangeDemonstrationSettings) {
  SacConfig c;
  c.demo_share = 1.0;
  EXPECT_THROW(c.validate(), InvalidArgument);
  c = SacConfig{};
  c.bc_weight = -1;
  EXPECT_THROW(c.validate(), InvalidArgument);
}

TEST(SacAgent, UpdateAllocatesNothingAtDefaultSizes) {
  Rng rng(1);
  ReplayBuffer buffer = random_buffer(17, 6, 300, rng);
  SacAgent agent(17, 6, SacConfig{}, rng);
  agent.update(buffer, rng);
  testing::AllocationGuard guard;
  agent.update(buffer, rng);
  EXPECT_EQ(guard.stats().count, 0u);
}

TEST(SacAgent, CriticLossFallsOnAFixedBuffer) {
  Rng rng(2);
  ReplayBuffer buffer = random_buffer(3, 1, 256, rng);
  SacConfig c = small_config();
  c.batch_size = 256;
  SacAgent agent(3, 1, c, rng);
  const double first = agent.update(buffer, rng).critic_loss;
  double last = 0;
  for (int i = 0; i < 300; ++i) last = agent.update(buffer, rng).critic_loss;
  EXPECT_LT(last, first);
  EXPECT_EQ(agent.num_updates(), 301);
  EXPECT_LT(agent.ent_coef(), 1.0);  // log pi of a near-uniform policy exceeds -dim(A)
}

TEST(SacAgent, TwoThreadsGiveTheSameBits) {
  Rng data(3);
  ReplayBuffer buffer = random_buffer(4, 2, 400, data);
  SacConfig c1 = small_config(), c2 = small_config();
  c2.threads = 2;
  Rng r1(9), r2(9);
  SacAgent a1(4, 2, c1, r1), a2(4, 2, c2, r2);
  for (int i = 0; i < 20; ++i) {
    const SacLosses l1 = a1.update(buffer, r1), l2 = a2.update(buffer, r2);
    ASSERT_EQ(l1.critic_loss, l2.critic_loss);
    ASSERT_EQ(l1.actor_loss, l2.actor_loss);
  }
  for (std::size_t i = 0; i < a1.actor().params().size(); ++i)
    ASSERT_EQ(a1.actor().params()[i], a2.actor().params()[i]);
}

TEST(SacAgent, ChecksArguments) {
  Rng rng(0);
  SacAgent agent(3, 1, small_config(), rng);
  ReplayBuffer empty(3, 1, 10), other(4, 1, 10);
  EXPECT_THROW(agent.update(empty, rng), InvalidArgument);
  Eigen::VectorXf o(4);
  o.setZero();
  Eigen::VectorXf a(1);
  other.add(o, a, 0, o, false);
  EXPECT_THROW(agent.update(other, rng), InvalidArgument);
  EXPECT_THROW(agent.act(o, true, rng, a), InvalidArgument);
}

}  // namespace
}  // namespace dsrl::agent
