#pragma once
// The state of a guided SAC learner (sac_learner.h, sac_guide.cpp), shared by the learner's two
// source files.

#include <memory>
#include <string>
#include <vector>

#include "dsrl/agent/sac_learner.h"

namespace dsrl::agent {

// A replay buffer's size, position and filled columns in a checkpoint.
void put_buffer(ArchiveWriter& out, const ReplayBuffer& buffer);
// Reads what put_buffer wrote into `buffer` (fields named "<what> ..."), checking the size against
// its capacity; returns the stored position, which the caller checks and sets.
std::int64_t get_buffer(ArchiveReader& in, ReplayBuffer& buffer, const std::string& what);

struct SacLearner::Guided {
  Guided(const env::Env& env, SacGuide g, Rng generator)
      : config(g.config),
        demonstrator(std::move(g.demonstrator)),
        starts(std::move(g.demonstrations)),
        buffer(env.observation_dim(), env.action_dim(), g.config.capacity),
        replay_env(env),
        rng(generator),
        obs(env.observation_dim()),
        next_obs(env.observation_dim()),
        action(env.action_dim()) {
    plan.reserve(static_cast<std::size_t>(env.deadline()));
  }

  bool curriculum_running() const {
    return config.curriculum_share > 0 && !curriculum_done && !starts.empty();
  }

  GuideConfig config;
  std::shared_ptr<Demonstrator> demonstrator;
  std::vector<Demonstration> starts;
  std::vector<int> reach;  ///< first reach step of each start's demonstration
  ReplayBuffer buffer;
  std::int64_t fixed = 0;  ///< the initial demonstrations' transitions, never overwritten
  env::Env replay_env;
  Rng rng;
  // Curriculum: the start's distance before the first reach, and the window at this distance.
  int distance = 0;
  bool curriculum_done = false;
  int window_episodes = 0, window_safe = 0;
  // The episode in flight.
  bool from_demo = false;
  int start_step = 0;
  std::int64_t corrections = 0;
  std::int64_t searches = 0;  ///< the demonstrator's searches for corrections
  std::vector<Vector> plan;
  Eigen::VectorXf obs, next_obs, action;
};

}  // namespace dsrl::agent
