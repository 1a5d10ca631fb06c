#include "dsrl/env/rollout.h"

#include <algorithm>
#include <cmath>

#include "dsrl/core/error.h"

namespace dsrl::env {

StateMarks mark_state(const task::Task& task, const Eigen::Ref<const Vector>& state) {
  StateMarks m;
  m.outside_limits = !task.within_limits(state);
  if (!m.outside_limits) {
    m.in_target = task.target().contains(state);
    m.in_unsafe = task.in_unsafe(state);
  }
  return m;
}

void Trajectory::clear() {
  states.clear();
  actions.clear();
  rewards.clear();
  marks.clear();
  intervened.clear();
}

void Trajectory::start(const Env& env) {
  clear();
  states.push_back(env.state());
  marks.push_back(mark_state(env.task(), env.state()));
}

void Trajectory::record(const Env& env, double reward) {
  actions.push_back(env.last_input());
  rewards.push_back(reward);
  states.push_back(env.produced_state());
  marks.push_back(mark_state(env.task(), env.produced_state()));
}

namespace {

void record_start(const Env& env, Trajectory* t) {
  if (t != nullptr) t->start(env);
}

void record_step(const Env& env, double reward, Trajectory* t) {
  if (t != nullptr) t->record(env, reward);
}

}  // namespace

RolloutScratch::RolloutScratch(const Env& env, int capacity)
    : observations_(env.observation_dim(), capacity),
      actions_(env.discrete_actions() ? 1 : env.action_dim(), capacity),
      action_(env.action_dim()) {
  require(capacity >= 1, "rollout: capacity must be >= 1 (got {})", capacity);
  running_.reserve(static_cast<std::size_t>(capacity));
}

void rollout_batch(std::span<Env> envs, Policy& policy, std::span<const Vector> initial_states,
                   std::span<EpisodeSummary> summaries, RolloutScratch& scratch,
                   std::span<Trajectory> trajectories) {
  const int count = static_cast<int>(initial_states.size());
  require(count >= 1 && envs.size() >= initial_states.size() &&
              summaries.size() >= initial_states.size() && count <= scratch.capacity(),
          "rollout: {} initial states for {} environments, {} summaries and capacity {}", count,
          envs.size(), summaries.size(), scratch.capacity());
  require(trajectories.empty() || trajectories.size() >= initial_states.size(),
          "rollout: {} trajectories for {} initial states", trajectories.size(), count);
  auto trajectory = [&](int i) { return trajectories.empty() ? nullptr : &trajectories[i]; };
  for (int i = 0; i < count; ++i) {
    envs[i].reset(initial_states[i]);
    record_start(envs[i], trajectory(i));
  }
  const bool discrete = envs[0].discrete_actions();
  auto& running = scratch.running_;
  while (true) {
    running.clear();
    for (int i = 0; i < count; ++i)
      if (!envs[i].episode_done()) running.push_back(i);
    if (running.empty()) break;
    const int active = static_cast<int>(running.size());
    for (int c = 0; c < active; ++c) scratch.observations_.col(c) = envs[running[c]].observation();
    policy.act(scratch.observations_.leftCols(active), scratch.actions_.leftCols(active));
    for (int c = 0; c < active; ++c) {
      Env& e = envs[running[c]];
      StepResult step;
      if (discrete) {
        step = e.step(static_cast<int>(std::lround(scratch.actions_(0, c))));
      } else {
        scratch.action_ = scratch.actions_.col(c);
        step = e.step(scratch.action_);
      }
      record_step(e, step.reward, trajectory(running[c]));
    }
  }
  for (int i = 0; i < count; ++i) summaries[i] = envs[i].summary();
}

EpisodeSummary rollout(Env& env, Policy& policy, const Eigen::Ref<const Vector>& s0,
                       Trajectory* trajectory) {
  RolloutScratch scratch(env, 1);
  const Vector start = s0;
  EpisodeSummary summary;
  rollout_batch(std::span<Env>(&env, 1), policy, std::span<const Vector>(&start, 1),
                std::span<EpisodeSummary>(&summary, 1), scratch,
                trajectory == nullptr ? std::span<Trajectory>() : std::span<Trajectory>(trajectory, 1));
  return summary;
}

std::vector<EpisodeSummary> play_episodes(Env& env, Policy& policy, Rng& rng, int episodes,
                                          std::vector<Trajectory>* trajectories) {
  require(episodes >= 1, "rollout: episodes must be >= 1 (got {})", episodes);
  std::vector<EpisodeSummary> out;
  out.reserve(static_cast<std::size_t>(episodes));
  if (trajectories != nullptr) trajectories->assign(static_cast<std::size_t>(episodes), {});
  Vector s0(env.task().state_dim());
  for (int e = 0; e < episodes; ++e) {
    env.task().initial().sample(rng, s0);
    out.push_back(rollout(env, policy, s0, trajectories == nullptr ? nullptr : &(*trajectories)[e]));
  }
  return out;
}

std::vector<EpisodeSummary> rollout_states(const Env& env, Policy& policy,
                                           std::span<const Vector> states,
                                           std::vector<Trajectory>* trajectories) {
  require(!states.empty(), "rollout: no initial states");
  const std::size_t count = states.size();
  const std::size_t batch = std::min<std::size_t>(count, kMaxPolicyBatch);
  std::vector<Env> envs(batch, Env(env.definition()));
  RolloutScratch scratch(env, static_cast<int>(batch));
  std::vector<EpisodeSummary> summaries(count);
  if (trajectories != nullptr) trajectories->assign(count, {});
  for (std::size_t begin = 0; begin < count; begin += batch) {
    const std::size_t size = std::min(batch, count - begin);
    rollout_batch(std::span<Env>(envs.data(), size), policy, states.subspan(begin, size),
                  std::span<EpisodeSummary>(summaries).subspan(begin, size), scratch,
                  trajectories == nullptr ? std::span<Trajectory>()
                                          : std::span<Trajectory>(*trajectories).subspan(begin, size));
  }
  return summaries;
}

const char* to_string(ClosedLoopEnd end) {
  switch (end) {
    case ClosedLoopEnd::steps: return "steps";
    case ClosedLoopEnd::diverged: return "diverged";
    case ClosedLoopEnd::episode_end: return "episode-end";
  }
  DSRL_ASSERT(false);
  return "";
}

ClosedLoop closed_loop(const Env& env, Policy& policy, const Eigen::Ref<const Vector>& x0,
                       int steps) {
  const EnvDefinition& definition = *env.definition();
  const task::Task& task = definition.task();
  require(steps >= 0, "closed loop: steps must be >= 0 (got {})", steps);
  require(x0.size() == task.state_dim(), "closed loop: x0 has {} entries but task '{}' has {} states",
          x0.size(), task.name(), task.state_dim());
  require(x0.allFinite(), "closed loop: x0 is not finite");
  const bool plain = definition.config().observation == ObservationKind::plain;
  const bool discrete = definition.discrete_actions();
  // `episode` plays the loop's actions as an episode (rewards, judgement, and the observation while
  // it lasts); `probe` gives a plain observation of any state after the episode has ended.
  Env episode(env.definition()), probe(env.definition());
  episode.reset(x0);
  ClosedLoop out;
  Trajectory& t = out.trajectory;
  t.states.push_back(x0);
  t.marks.push_back(mark_state(task, x0));
  Matrix observation(definition.observation_dim(), 1);
  Matrix action(discrete ? 1 : definition.action_dim(), 1);
  Vector input(definition.action_dim()), next(task.state_dim());
  for (int k = 0; k < steps; ++k) {
    const bool running = !episode.episode_done();
    if (!running && !plain) {
      out.end = ClosedLoopEnd::episode_end;
      break;
    }
    if (running) {
      observation.col(0) = episode.observation();
    } else {
      probe.reset(t.states.back());
      observation.col(0) = probe.observation();
    }
    policy.act(observation, action);
    if (running) {
      const StepResult r =
          discrete ? episode.step(static_cast<int>(std::lround(action(0, 0)))) : episode.step(action.col(0));
      input = episode.last_input();
      next = episode.produced_state();
      t.rewards.push_back(r.reward);
    } else {
      if (discrete) {
        const int index = static_cast<int>(std::lround(action(0, 0)));
        require(index >= 0 && index < definition.num_actions(),
                "closed loop: action index {} is out of range 0..{}", index,
                definition.num_actions() - 1);
        input = task.actions().action(index);
      } else {
        require(action.allFinite(), "closed loop: the policy gave an action that is not finite");
        input = action.col(0);
        if (definition.config().clip_actions) {
          input = input.cwiseMax(definition.action_low()).cwiseMin(definition.action_high());
        }
      }
      task.plant().step(t.states.back(), input, next);
    }
    t.actions.push_back(input);
    t.states.push_back(next);
    t.marks.push_back(mark_state(task, next));
    if (!next.allFinite()) {
      out.end = ClosedLoopEnd::diverged;
      break;
    }
  }
  out.episode = episode.summary();
  return out;
}

namespace {

template <class Input, class Step>
EpisodeSummary replay_with(Env& env, const Eigen::Ref<const Vector>& s0, std::span<const Input> inputs,
                           Trajectory* trajectory, Step step) {
  env.reset(s0);
  record_start(env, trajectory);
  std::size_t k = 0;
  while (!env.episode_done()) {
    require(k < inputs.size(), "replay: the episode needs more than the {} inputs given",
            inputs.size());
    const StepResult r = step(inputs[k++]);
    record_step(env, r.reward, trajectory);
  }
  return env.summary();
}

}  // namespace

EpisodeSummary replay(Env& env, const Eigen::Ref<const Vector>& s0, std::span<const Vector> inputs,
                      Trajectory* trajectory) {
  return replay_with(env, s0, inputs, trajectory, [&](const Vector& u) { return env.step(u); });
}

EpisodeSummary replay(Env& env, const Eigen::Ref<const Vector>& s0, std::span<const int> actions,
                      Trajectory* trajectory) {
  return replay_with(env, s0, actions, trajectory, [&](int a) { return env.step(a); });
}

Trajectory simulate(const task::Task& task, const Eigen::Ref<const Vector>& x0,
                    std::span<const Vector> inputs) {
  require(x0.size() == task.state_dim(), "simulate: x0 has {} entries but task '{}' has {} states",
          x0.size(), task.name(), task.state_dim());
  require(x0.allFinite(), "simulate: x0 is not finite");
  Trajectory t;
  t.states.push_back(x0);
  t.marks.push_back(mark_state(task, x0));
  Vector next(x0.size());
  for (std::size_t k = 0; k < inputs.size(); ++k) {
    require(inputs[k].size() == task.plant().action_dim(),
            "simulate: input {} has {} components but the plant takes {}", k + 1, inputs[k].size(),
            task.plant().action_dim());
    const plant::StepStatus status = task.plant().step(t.states.back(), inputs[k], next);
    t.actions.push_back(inputs[k]);
    t.states.push_back(next);
    t.marks.push_back(mark_state(task, next));
    if (status == plant::StepStatus::diverged) break;
  }
  return t;
}

}  // namespace dsrl::env
