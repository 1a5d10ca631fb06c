#include "dsrl/env/env.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "dsrl/core/error.h"
#include "dsrl/task/registry.h"

namespace dsrl::env {
namespace {

EnvConfig config(reward::RewardKind reward, ObservationKind observation,
                 std::optional<int> deadline = std::nullopt) {
  EnvConfig c;
  c.reward = reward;
  c.observation = observation;
  c.deadline = deadline;
  return c;
}

TEST(Env, ObservationSizesPerKind) {
  const task::Task motor = task::builtin_task("dcmotor");
  EXPECT_EQ(Env(motor, config(reward::RewardKind::ds, ObservationKind::plain)).observation_dim(), 3);
  EXPECT_EQ(Env(motor, config(reward::RewardKind::ds, ObservationKind::time)).observation_dim(), 4);
  EXPECT_EQ(Env(motor, config(reward::RewardKind::ds, ObservationKind::rmdp, 20)).observation_dim(),
            3 + 1 + 20 + 1);
  EXPECT_EQ(Env(motor, config(reward::RewardKind::ds, ObservationKind::rmdp_compact)).observation_dim(), 6);
  const task::Task pendulum = task::builtin_task("pendulum");
  EXPECT_EQ(Env(pendulum, config(reward::RewardKind::native, ObservationKind::plain)).observation_dim(), 3);
}

TEST(Env, ChainEpisodeByHand) {
  // chain (N = 3), T = 5, rmdp: observation [x scaled to [-1, 1], (T - t)/T, history/10 x5, K].
  Env env(task::builtin_task("chain"), config(reward::RewardKind::ds, ObservationKind::rmdp));
  env.reset(Vector::Zero(1));
  ASSERT_EQ(env.observation_dim(), 1 + 1 + 5 + 1);
  EXPECT_DOUBLE_EQ(env.observation()[0], -1.0);
  EXPECT_DOUBLE_EQ(env.observation()[1], 1.0);
  StepResult r = env.step(1);
  EXPECT_DOUBLE_EQ(r.reward, 1.0);
  EXPECT_DOUBLE_EQ(env.observation()[0], -1.0 / 3.0);
  EXPECT_DOUBLE_EQ(env.observation()[1], 0.8);
  EXPECT_DOUBLE_EQ(env.observation()[2], 0.1);  // r_1 / R_reach
  env.step(1);
  r = env.step(1);
  EXPECT_DOUBLE_EQ(r.reward, 10.0);
  EXPECT_EQ(env.observation()[7], 1.0);  // K: reached
  EXPECT_DOUBLE_EQ(env.observation()[4], 0.0);  // the reach step is not a before-reach reward
  EXPECT_FALSE(r.done());
  env.step(0);
  r = env.step(0);
  EXPECT_TRUE(r.terminated);  // time is observed: the deadline is terminal
  EXPECT_FALSE(r.truncated);
  EXPECT_TRUE(env.summary().deadline_safe);
  EXPECT_EQ(*env.summary().reach_step, 3);
  EXPECT_DOUBLE_EQ(env.summary().episode_return, 10.0);
  EXPECT_THROW(env.step(0), InvalidArgument);
}

TEST(Env, PlainObservationTruncatesAtTheDeadline) {
  Env env(task::builtin_task("chain"), config(reward::RewardKind::pbrs, ObservationKind::plain));
  env.reset(Vector::Zero(1));
  StepResult r;
  for (int t = 0; t < 5; ++t) r = env.step(0);
  EXPECT_TRUE(r.truncated);
  EXPECT_FALSE(r.terminated);
  EXPECT_FALSE(env.summary().deadline_safe);
  EXPECT_FALSE(env.summary().reach_step.has_value());
}

TEST(Env, CollisionEndsTheEpisodeAndIsNotDeadlineSafe) {
  // DC motor at rest at the unsafe ball's centre (s_0 is not judged): with u = 0 it stays, so
  // s_1 collides.
  Env env(task::builtin_task("dcmotor"), config(reward::RewardKind::ds_pac, ObservationKind::time));
  Vector s0(3);
  s0 << std::numbers::pi / 4, 0, 0;
  env.reset(s0);
  const StepResult r = env.step(Vector::Zero(1));
  ASSERT_EQ(env.summary().collision_step, 1);
  EXPECT_TRUE(r.terminated);
  EXPECT_FALSE(env.summary().deadline_safe);
  EXPECT_NEAR(env.summary().episode_return, -10.0, 1e-9);
}

TEST(Env, LeavingTheStateLimitIsAFailure) {
  Env env(task::builtin_task("attitude-reach"), config(reward::RewardKind::ds, ObservationKind::time));
  Vector s0 = Vector::Constant(6, 1.0);
  env.reset(s0);
  const Vector u = Vector::Constant(3, 2.0);
  while (!env.episode_done()) env.step(u);
  ASSERT_TRUE(env.summary().failure_step.has_value());
  EXPECT_FALSE(env.summary().deadline_safe);
  EXPECT_TRUE(env.state().allFinite());
}

TEST(Env, ActionsAreClippedAndCheckedAndTheWrongKindIsRejected) {
  Env motor(task::builtin_task("dcmotor"), config(reward::RewardKind::ds, ObservationKind::plain));
  EXPECT_THROW(motor.step(Vector::Zero(1)), InvalidArgument);  // before reset
  motor.reset(Vector::Zero(3));
  EXPECT_THROW(motor.step(0), InvalidArgument);
  EXPECT_THROW(motor.step(Vector::Zero(2)), InvalidArgument);
  EXPECT_THROW(motor.step(Vector::Constant(1, NAN)), InvalidArgument);
  Env same = motor;
  motor.step(Vector::Constant(1, 1000.0));
  same.step(Vector::Constant(1, 10.0));
  EXPECT_EQ(motor.state(), same.state());
  Env chain(task::builtin_task("chain"), config(reward::RewardKind::ds, ObservationKind::plain));
  chain.reset(Vector::Zero(1));
  EXPECT_THROW(chain.step(2), InvalidArgument);
  EXPECT_THROW(chain.step(Vector::Zero(1)), InvalidArgument);
  EXPECT_THROW(chain.reset(Vector::Zero(2)), InvalidArgument);
}

TEST(Env, SameSeedSameEpisodes) {
  const task::Task task = task::builtin_task("attitude");
  Env a(task, config(reward::RewardKind::stl, ObservationKind::rmdp_compact));
  Env b = a;
  Rng ra(5), rb(5);
  a.reset(ra);
  b.reset(rb);
  EXPECT_EQ(a.state(), b.state());
  const Vector u = Vector::Constant(3, 0.3);
  while (!a.episode_done()) {
    EXPECT_EQ(a.step(u).reward, b.step(u).reward);
  }
}

TEST(Env, DefaultGammaFollowsTheDesign) {
  EXPECT_EQ(default_gamma(reward::RewardKind::ds, ObservationKind::rmdp), 1.0);
  EXPECT_EQ(default_gamma(reward::RewardKind::ds_pac, ObservationKind::time), 1.0);
  EXPECT_EQ(default_gamma(reward::RewardKind::ds, ObservationKind::plain), 0.99);
  EXPECT_EQ(default_gamma(reward::RewardKind::stl, ObservationKind::rmdp), 0.99);
  EXPECT_THROW(parse_observation_kind("full"), InvalidArgument);
}

TEST(Env, PendulumObservationIsCosSinSpeed) {
  Env env(task::builtin_task("pendulum"), config(reward::RewardKind::native, ObservationKind::plain));
  Vector s0(2);
  s0 << 0.5, -0.25;
  env.reset(s0);
  EXPECT_DOUBLE_EQ(env.observation()[0], std::cos(0.5));
  EXPECT_DOUBLE_EQ(env.observation()[1], std::sin(0.5));
  EXPECT_DOUBLE_EQ(env.observation()[2], -0.25);
  const StepResult r = env.step(Vector::Constant(1, 1.0));
  EXPECT_DOUBLE_EQ(r.reward, -(0.25 + 0.1 * 0.0625 + 0.001));
  for (int t = 1; t < 200; ++t) env.step(Vector::Constant(1, 0.0));
  EXPECT_TRUE(env.episode_done());
}

}  // namespace
}  // namespace dsrl::env

namespace dsrl::env {
namespace {

// x_{k+1} = x_k + gain u_k, |u| <= 1, target [-0.5, 0.5] around 0, T = 5.
task::Task scaled_integrator(double gain) {
  task::TaskDefinition d;
  d.name = "integrator";
  d.plant = std::make_unique<plant::LinearPlant>(Matrix::Identity(1, 1), Matrix::Constant(1, 1, gain), 1.0,
                                                 plant::LinearPlant::Time::discrete);
  d.actions = task::ActionSpace::box(make_vector({-1}), make_vector({1}));
  d.initial = Box(make_vector({0}), make_vector({10}));
  d.target = Region(Ball(make_vector({0}), 0.5));
  d.deadline = 5;
  return task::Task(std::move(d));
}

TEST(Env, AnEpisodeContinuesUnderAnotherPlant) {
  EnvConfig config;
  config.observation = ObservationKind::rmdp;
  Env a(scaled_integrator(1.0), config), b(scaled_integrator(0.5), config);
  a.reset(make_vector({3}));
  a.step(make_vector({-1}));  // 2
  a.step(make_vector({-1}));  // 1
  b.assign_episode(a);
  EXPECT_EQ(b.t(), 2);
  EXPECT_EQ(b.state()[0], 1.0);
  EXPECT_EQ(b.observation(), a.observation());
  EXPECT_EQ(b.balance(), a.balance());
  b.step(make_vector({-1}));  // 1 - 0.5 = 0.5: in the target at step 3
  a.step(make_vector({-1}));  // 0
  EXPECT_EQ(b.state()[0], 0.5);
  EXPECT_EQ(b.summary().reach_step, 3);
  EXPECT_EQ(a.state()[0], 0.0);
  Env other(scaled_integrator(1.0), EnvConfig{});
  EXPECT_THROW(other.assign_episode(a), InvalidArgument);  // rmdp-compact: another observation size
}

}  // namespace
}  // namespace dsrl::env
