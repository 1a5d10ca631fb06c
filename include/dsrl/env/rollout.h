#pragma once
// Episodes under a policy, and open-loop replays: the one place where an environment is stepped
// by a controller. Evaluations, training-time evaluations, the rollout command and the witness
// replays of dsrl optimal all go through these functions.

#include <Eigen/Core>
#include <span>
#include <vector>

#include "dsrl/env/env.h"
#include "dsrl/env/policy.h"

namespace dsrl::env {

/// Where a state lies with respect to the task's sets.
struct StateMarks {
  bool in_target = false;
  bool in_unsafe = false;
  bool outside_limits = false;  ///< not finite, or outside the state limit
};
StateMarks mark_state(const task::Task& task, const Eigen::Ref<const Vector>& state);

/// What an episode went through: states s_0..s_n, the plant inputs a_0..a_{n-1} (after clipping),
/// the rewards r_1..r_n and the marks of every state. When the episode ends by a failure, the last
/// state is the one the plant produced (possibly not finite) and is marked outside the limits.
struct Trajectory {
  std::vector<Vector> states;
  std::vector<Vector> actions;
  std::vector<double> rewards;
  std::vector<StateMarks> marks;
  /// Per input a_k: a run-time shield applied its fallback instead of the controller's action.
  /// Empty where no shield acted.
  std::vector<bool> intervened;
  void clear();
  /// Starts the trajectory (cleared) at env's current state.
  void start(const Env& env);
  /// Adds env's last step: its input, `reward` and the state the plant produced.
  void record(const Env& env, double reward);
};

/// Buffers of a batched rollout, sized once for `capacity` environments and reused.
class RolloutScratch {
 public:
  /// Sized for environments of env's definition.
  RolloutScratch(const Env& env, int capacity);
  int capacity() const { return static_cast<int>(observations_.cols()); }

 private:
  friend void rollout_batch(std::span<Env>, Policy&, std::span<const Vector>,
                            std::span<EpisodeSummary>, RolloutScratch&, std::span<Trajectory>);
  Matrix observations_, actions_;
  Vector action_;
  std::vector<int> running_;
};

/// Plays one episode from each initial state in envs[i] (envs.size() >= initial_states.size(),
/// at most scratch.capacity()), all in step: one policy call per step for the episodes still
/// running, their observations in the order of `initial_states`. Writes each episode's summary to
/// summaries[i], and its trajectory to trajectories[i] if trajectories is not empty.
/// @throws InvalidArgument on mismatched sizes; rethrows what the policy or env throws.
void rollout_batch(std::span<Env> envs, Policy& policy, std::span<const Vector> initial_states,
                   std::span<EpisodeSummary> summaries, RolloutScratch& scratch,
                   std::span<Trajectory> trajectories = {});

/// One episode of `policy` from s0 in env.
EpisodeSummary rollout(Env& env, Policy& policy, const Eigen::Ref<const Vector>& s0,
                       Trajectory* trajectory = nullptr);

/// Plays `episodes` episodes one after the other, each from a state drawn uniformly from the
/// initial box with rng (the same generator a random policy may draw its actions from).
/// @throws InvalidArgument if episodes < 1.
std::vector<EpisodeSummary> play_episodes(Env& env, Policy& policy, Rng& rng, int episodes,
                                          std::vector<Trajectory>* trajectories = nullptr);

/// One episode from each of `states`, in batches of kMaxPolicyBatch environments that share env's
/// definition (one policy call per step per batch); trajectories[i] gets episode i's if
/// trajectories is given. env itself is not stepped.
/// @throws InvalidArgument if states is empty; rethrows what the policy or env throws.
std::vector<EpisodeSummary> rollout_states(const Env& env, Policy& policy,
                                           std::span<const Vector> states,
                                           std::vector<Trajectory>* trajectories = nullptr);

/// Why a closed loop stopped.
enum class ClosedLoopEnd {
  steps,        ///< it ran the steps asked for
  diverged,     ///< the plant produced a state that is not finite (the last state)
  episode_end,  ///< the observation holds time or memory, which the episode defines only until it
                ///< ends (at T, a collision or a failure)
};
/// "steps", "diverged", "episode-end".
const char* to_string(ClosedLoopEnd end);

/// A closed loop under the plant's own semantics (see closed_loop), and the episode it contains.
struct ClosedLoop {
  /// States x_0..x_n with their marks, the plant inputs a_0..a_{n-1}; rewards r_1..r_e for the
  /// e = episode.steps steps the episode lasted (e <= n).
  Trajectory trajectory;
  EpisodeSummary episode;  ///< the episode's judgement of x_1..x_e (as env::rollout gives it)
  ClosedLoopEnd end = ClosedLoopEnd::steps;
};

/// The closed loop of `policy` from x0 as simulators and verifiers define it: `steps` control
/// periods in which nothing ends the loop but a state that is not finite — an unsafe state or one
/// outside the limits is marked, and the loop goes on. Actions are clipped to the box only if
/// env.config().clip_actions. The policy sees the observation of env's definition; observations
/// with time or memory (time, rmdp, rmdp-compact) exist only while the episode lasts, so for them
/// the loop ends with the episode (at T at the latest, earlier at a collision or failure). The
/// rewards and the episode's summary are those of an episode of env's definition playing the same
/// actions (env itself is not stepped).
/// @throws InvalidArgument if steps < 0, or x0 has the wrong size or is not finite; rethrows what
/// the policy throws.
ClosedLoop closed_loop(const Env& env, Policy& policy, const Eigen::Ref<const Vector>& x0,
                       int steps);

/// Replays plant inputs (continuous tasks) or action indices (discrete tasks) from s0 until the
/// episode ends; inputs beyond the episode's end are ignored.
/// @throws InvalidArgument if the episode outlasts the inputs, or an input does not fit the task.
EpisodeSummary replay(Env& env, const Eigen::Ref<const Vector>& s0, std::span<const Vector> inputs,
                      Trajectory* trajectory = nullptr);
EpisodeSummary replay(Env& env, const Eigen::Ref<const Vector>& s0, std::span<const int> actions,
                      Trajectory* trajectory = nullptr);

/// Steps the task's plant from x0 through `inputs` with nothing ending early but a state that is not
/// finite (the plant's own semantics, as simulators and verifiers define a closed loop): states
/// x0..x_n with their marks, the inputs as applied; rewards stay empty. Stops after the first state
/// that is not finite.
/// @throws InvalidArgument if x0 or an input has the wrong size or is not finite.
Trajectory simulate(const task::Task& task, const Eigen::Ref<const Vector>& x0,
                    std::span<const Vector> inputs);

}  // namespace dsrl::env
