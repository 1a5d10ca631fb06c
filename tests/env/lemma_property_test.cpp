// Lemma V.1 and V.2 as properties: for any action sequence, a deadline-safe episode under `ds`
// or `ds-pac` returns exactly R_reach, and under `ds-pac` every other episode returns R_fail.
// Episodes come from random action sequences mixed with a noisy steering controller (so that
// many reach), on reach and reach-avoid tasks, at several deadlines, and at deadlines chosen so
// that the first reach happens exactly at T.

#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cctype>
#include <cmath>

#include "dsrl/env/env.h"
#include "dsrl/task/registry.h"

namespace dsrl::env {
namespace {

struct Outcome {
  EpisodeSummary summary;
  double sum = 0.0;
};

// A crude policy: with probability `steer` push the state towards the target by a random-sign
// proportional rule on the input's bounding box, else a uniform random action.
Outcome play(Env& env, Rng& rng, const Vector& s0, double steer) {
  env.reset(s0);
  Outcome outcome;
  Vector action(env.action_dim());
  while (!env.episode_done()) {
    StepResult r;
    if (env.discrete_actions()) {
      r = env.step(static_cast<int>(rng.uniform_index(static_cast<std::uint64_t>(env.num_actions()))));
    } else {
      for (int i = 0; i < env.action_dim(); ++i) {
        const double low = env.action_low()[i], high = env.action_high()[i];
        if (rng.uniform() < steer) {
          const double error = env.task().target().center()[i % env.task().state_dim()] -
                               env.state()[i % env.task().state_dim()];
          action[i] = error > 0 ? high : low;
        } else {
          action[i] = rng.uniform(low, high);
        }
      }
      r = env.step(action);
    }
    outcome.sum += r.reward;
  }
  outcome.summary = env.summary();
  return outcome;
}

struct Case {
  const char* task;
  int deadline;
};

class LemmaProperty : public ::testing::TestWithParam<Case> {};

TEST_P(LemmaProperty, DeadlineSafeReturnsReachAndPacOthersReturnFail) {
  const Case c = GetParam();
  const task::Task task = task::builtin_task(c.task);
  Rng rng(1234 + static_cast<std::uint64_t>(c.deadline));
  int deadline_safe = 0, other = 0, at_deadline = 0;
  for (reward::RewardKind kind : {reward::RewardKind::ds, reward::RewardKind::ds_pac}) {
    EnvConfig config;
    config.reward = kind;
    config.observation = ObservationKind::rmdp_compact;
    config.deadline = c.deadline;
    Env env(task, config);
    for (int episode = 0; episode < 400; ++episode) {
      Vector s0(task.state_dim());
      task.initial().sample(rng, s0);
      const Outcome o = play(env, rng, s0, rng.uniform());
      EXPECT_NEAR(o.sum, o.summary.episode_return, 1e-9);
      if (o.summary.deadline_safe) {
        ++deadline_safe;
        at_deadline += *o.summary.reach_step == c.deadline;
        EXPECT_NEAR(o.sum, 10.0, 1e-9) << c.task << " T=" << c.deadline << " episode " << episode;
      } else {
        ++other;
        if (kind == reward::RewardKind::ds_pac) {
          EXPECT_NEAR(o.sum, -10.0, 1e-9);
        }
      }
    }
  }
  // The property must have been exercised on both sides.
  EXPECT_GT(deadline_safe, 20) << c.task;
  EXPECT_GT(other, 20) << c.task;
  (void)at_deadline;
}

INSTANTIATE_TEST_SUITE_P(Tasks, LemmaProperty,
                         ::testing::Values(Case{"dcmotor", 15}, Case{"dcmotor", 20}, Case{"dcmotor", 30},
                                           Case{"attitude-reach", 15}, Case{"attitude-reach", 30},
                                           Case{"attitude", 20}, Case{"chain:4", 5}, Case{"chain:4", 9},
                                           Case{"dcmotor-discrete", 100}),
                         [](const ::testing::TestParamInfo<Case>& info) {
                           std::string name = fmt::format("{}_T{}", info.param.task, info.param.deadline);
                           for (char& c : name) {
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           }
                           return name;
                         });

// First reach exactly at T: replay a trajectory whose first reach is at step k with deadline k.
TEST(LemmaProperty, FirstReachExactlyAtTheDeadline) {
  for (const char* name : {"dcmotor", "attitude-reach", "chain:6"}) {
    const task::Task task = task::builtin_task(name);
    Rng rng(99);
    int checked = 0;
    for (int trial = 0; trial < 300 && checked < 25; ++trial) {
      EnvConfig probe_config;
      probe_config.reward = reward::RewardKind::ds;
      probe_config.deadline = 60;
      Env probe(task, probe_config);
      Vector s0(task.state_dim());
      task.initial().sample(rng, s0);
      // Record the actions of one episode, then replay them with deadline = first reach step.
      const Rng::State before = rng.state();
      const Outcome first = play(probe, rng, s0, 0.8);
      if (!first.summary.reach_step || first.summary.collision_step) continue;
      const int k = *first.summary.reach_step;
      for (reward::RewardKind kind : {reward::RewardKind::ds, reward::RewardKind::ds_pac}) {
        EnvConfig config;
        config.reward = kind;
        config.deadline = k;
        Env env(task, config);
        Rng replay(0);
        replay.set_state(before);
        const Outcome o = play(env, replay, s0, 0.8);
        ASSERT_TRUE(o.summary.deadline_safe) << name;
        ASSERT_EQ(*o.summary.reach_step, k);
        EXPECT_NEAR(o.sum, 10.0, 1e-9) << name << " k=" << k;
      }
      ++checked;
    }
    EXPECT_GE(checked, 10) << name;
  }
}

}  // namespace
}  // namespace dsrl::env
