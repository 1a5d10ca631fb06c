#pragma once
// The environment an agent sees (docs/SEMANTICS.md): task + reward + observation. It owns the episode
// state; reset() starts an episode, step() advances it by one control period.
//
// Episode semantics: s_0 from the initial box (not judged); at step t = 1..T the state s_t is judged.
// A collision (s_t in an unsafe set) or a failure (s_t not finite or outside the state limit) ends
// the episode (terminated). Otherwise the episode ends at t = T: terminated when the observation
// includes time, truncated (bootstrap) when it does not. Reaching the target does not end it: the
// avoid part holds until the deadline.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dsrl/core/random.h"
#include "dsrl/core/sets.h"
#include "dsrl/reward/reward.h"
#include "dsrl/task/task.h"

namespace dsrl::env {

enum class ObservationKind { plain, time, rmdp, rmdp_compact };

/// "plain", "time", "rmdp", "rmdp-compact".
std::string to_string(ObservationKind kind);
/// @throws InvalidArgument listing the valid names.
ObservationKind parse_observation_kind(std::string_view name);
std::vector<std::string> observation_kind_names();

struct EnvConfig {
  reward::RewardKind reward = reward::RewardKind::ds;
  ObservationKind observation = ObservationKind::rmdp_compact;
  /// Deadline T; none takes the task's default.
  std::optional<int> deadline;
  reward::RewardParameters reward_parameters;
  /// Continuous actions are clipped to the task's box before they reach the plant (as in
  /// training). False passes them on as the policy gives them, as ARCH-COMP's closed loops do; the
  /// box is then only what the controller was made for.
  bool clip_actions = true;
  /// The box the state entries are scaled by (task::ObservationFeatures::scale): none takes the
  /// task's observation box. A trained policy keeps the box it was trained with (run::open_run sets
  /// it), so that it is the same controller on a task with other initial states or sets.
  std::optional<Box> observation_scale;
};

/// The discount docs/SEMANTICS.md prescribes: 1 for ds/ds-pac on observations with time, else 0.99.
double default_gamma(reward::RewardKind reward, ObservationKind observation);

struct StepResult {
  double reward = 0.0;
  bool terminated = false;  ///< no bootstrap past this step
  bool truncated = false;   ///< the episode ended by the clock; bootstrap from the next observation
  bool done() const { return terminated || truncated; }
};

/// The outcome of one episode (or of the part played so far).
struct EpisodeSummary {
  bool deadline_safe = false;
  std::optional<int> reach_step;      ///< first k in 1..T with s_k in the target
  std::optional<int> collision_step;  ///< k with s_k in an unsafe set (ends the episode)
  std::optional<int> failure_step;    ///< k with s_k not finite or outside the state limit
  double episode_return = 0.0;        ///< undiscounted sum of rewards
  /// Rewards up to and including the first reach (all of them if none): the paper's Fig. 7.
  double return_to_reach = 0.0;
  int steps = 0;
};

class Env {
 public:
  /// @throws InvalidArgument if a deadline is given and is < 1, the reward does not apply to the
  /// task, or an observation scale has another dimension than the state or a zero width.
  Env(task::Task task, EnvConfig config);
  Env(const Env& other);
  Env& operator=(const Env& other);
  Env(Env&&) noexcept;
  Env& operator=(Env&&) noexcept;
  ~Env();

  const task::Task& task() const { return task_; }
  const EnvConfig& config() const { return config_; }
  int deadline() const { return deadline_; }
  int observation_dim() const { return observation_dim_; }
  bool discrete_actions() const { return task_.actions().is_discrete(); }
  /// Entries of a continuous action (the plant's input dimension).
  int action_dim() const { return task_.actions().dim(); }
  /// Discrete actions: how many (0 for continuous).
  int num_actions() const { return task_.actions().size(); }
  /// Continuous action bounds; step() clips to them unless config().clip_actions is false.
  const Vector& action_low() const { return task_.actions().bounds().low(); }
  const Vector& action_high() const { return task_.actions().bounds().high(); }
  double default_gamma() const { return env::default_gamma(config_.reward, config_.observation); }
  /// The box state entries are scaled by: config().observation_scale, else the task's
  /// observation box. Whatever reads or folds the scaling (exports, verification) takes it here.
  const Box& observation_scale() const {
    return config_.observation_scale ? *config_.observation_scale : task_.observation_box();
  }

  /// Starts an episode from a state drawn uniformly from the initial box.
  void reset(Rng& rng);
  /// Starts an episode from s0. @throws InvalidArgument if its size is wrong or it is not finite.
  void reset(const Eigen::Ref<const Vector>& s0);

  /// Continues `other`'s episode here: its state, step, judgement so far and reward memory, with
  /// this environment's plant from now on (the same episode under another model of the plant).
  /// @throws InvalidArgument if the state, action or observation sizes or the deadline differ.
  void assign_episode(const Env& other);

  /// One control step with a continuous action (clipped to the action box if clip_actions).
  /// @throws InvalidArgument for a discrete task, a wrong size, a non-finite action, or a call
  /// after the episode ended or before reset.
  StepResult step(const Eigen::Ref<const Vector>& action);
  /// One control step with discrete action `index`. @throws InvalidArgument for a continuous task,
  /// an index out of range, or a call after the episode ended or before reset.
  StepResult step(int index);

  /// The observation of the current state (after reset or the last step).
  const Vector& observation() const { return observation_; }
  /// Writes observation() as float (for networks); out must have observation_dim() entries.
  void observation(Eigen::Ref<Eigen::VectorXf> out) const;
  const Vector& state() const { return state_; }
  /// The state the plant produced at the last step: state(), except after a failure, when it is
  /// the rejected (outside the limits, or not finite) state.
  const Vector& produced_state() const { return failed_ ? next_state_ : state_; }
  /// The plant input of the last step (a continuous action after clipping, if any).
  const Vector& last_input() const { return action_; }
  /// Steps taken in this episode.
  int t() const { return t_; }
  bool episode_done() const { return done_; }
  bool reached() const { return summary_.reach_step.has_value(); }
  double balance() const;
  const EpisodeSummary& summary() const { return summary_; }

 private:
  StepResult advance(const Vector& plant_input);
  void write_observation();

  task::Task task_;
  EnvConfig config_;
  int deadline_;
  int observation_dim_;
  std::unique_ptr<reward::Reward> reward_;
  // Episode state, allocated once in the constructor.
  Vector state_, next_state_, action_, observation_;
  std::vector<double> history_;  ///< rewards paid before the first reach (R-MDP), zeros after
  Vector scale_center_, scale_half_width_;  ///< observation_scale(), kept to scale without allocating
  int t_ = 0;
  bool started_ = false;
  bool done_ = false;
  bool failed_ = false;
  EpisodeSummary summary_;
};

}  // namespace dsrl::env
