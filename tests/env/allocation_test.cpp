// A control step allocates nothing: the environment is stepped inside every training and
// evaluation loop (docs/ARCHITECTURE.md: no allocation in hot loops).

#include <gtest/gtest.h>

#include "dsrl/env/env.h"
#include "dsrl/task/registry.h"
#include "nn/alloc_counter.h"

namespace dsrl::env {
namespace {

TEST(EnvAllocation, StepsAndResetsDoNotAllocate) {
  for (const char* name : {"dcmotor", "attitude", "pendulum", "dcmotor-discrete"}) {
    for (reward::RewardKind kind : {reward::RewardKind::ds, reward::RewardKind::ds_pac, reward::RewardKind::stl,
                                    reward::RewardKind::distance}) {
      const task::Task task = task::builtin_task(name);
      EnvConfig config;
      config.reward = kind;
      config.observation = ObservationKind::rmdp;
      Env env(task, config);
      Rng rng(3);
      const Vector u = Vector::Constant(env.action_dim(), 0.5);
      Eigen::VectorXf features(env.observation_dim());
      env.reset(rng);
      dsrl::testing::AllocationGuard guard;
      for (int episode = 0; episode < 3; ++episode) {
        env.reset(rng);
        while (!env.episode_done()) {
          if (env.discrete_actions()) {
            env.step(episode % env.num_actions());
          } else {
            env.step(u);
          }
          env.observation(features);
        }
      }
      EXPECT_EQ(guard.stats().count, 0u) << name << " " << reward::to_string(kind);
    }
  }
}

// The deadline-safe shield copies the episode into its model every step.
TEST(EnvAllocation, AssigningAnEpisodeDoesNotAllocate) {
  for (int variant = 0; variant < 5; ++variant) {
    // ds, stl, distance, pbrs, and stl on the normalized signals (the target's and unsafe sets'
    // scaled distances).
    const reward::RewardKind kinds[] = {reward::RewardKind::ds, reward::RewardKind::stl,
                                        reward::RewardKind::distance, reward::RewardKind::pbrs,
                                        reward::RewardKind::stl};
    const reward::RewardKind kind = kinds[variant];
    EnvConfig config;
    config.reward = kind;
    if (variant == 4) config.reward_parameters.stl_variant = reward::StlVariant::prefix_normalized;
    config.observation = ObservationKind::rmdp;
    Env env(task::builtin_task("dcmotor"), config);
    Env model = env;
    Rng rng(5);
    const Vector u = Vector::Constant(env.action_dim(), 0.5);
    env.reset(rng);
    while (!env.episode_done()) env.step(u);
    model.assign_episode(env);  // as long an episode as any below
    env.reset(rng);
    dsrl::testing::AllocationGuard guard;
    while (!env.episode_done()) {
      env.step(u);
      model.assign_episode(env);
    }
    EXPECT_EQ(guard.stats().count, 0u) << reward::to_string(kind) << " " << variant;
    EXPECT_EQ(model.state(), env.state());
    EXPECT_EQ(model.summary().deadline_safe, env.summary().deadline_safe);
  }
}

}  // namespace
}  // namespace dsrl::env
