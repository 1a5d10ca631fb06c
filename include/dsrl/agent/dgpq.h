#pragma once
// DGPQ on an environment with discrete actions (issue 6), and the numbers of the paper's PAC
// statement (Lemma V.3, Theorem V.4).
//
// The learner (dgpq_core.h) sees feature vectors: the env's observation, entry by entry multiplied
// by DgpqConfig::feature_weights (a weight of 0 drops an entry). It acts greedily on Q̂ with random
// tie-breaking, during training and evaluation alike (DGPQ explores through optimism, not noise).
//
// Value form. With `relative_to_balance`, the learner represents Q(x, a) = -b(x) + U(x, a), b the
// env's balance, and learns U from the rewards r_t + b_{t-1} - b_t (r_T + b_{T-1} at the end, so
// the rewards still sum to the return). For ds and ds-pac with
// gamma = 1 this is exact (every episode's return is R_reach or R_fail, so the value-to-go is that
// return minus what was paid so far, b), it gives the same greedy actions (b does not depend on the
// action), U's range is [R_fail, R_reach] and U = Q at s_0 where b = 0, so a PAC statement on U at
// s_0 is one on Q. The reference configuration uses it; DgpqConfig{} learns Q on the rewards as paid.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "dsrl/agent/dgpq_core.h"
#include "dsrl/core/random.h"
#include "dsrl/core/sets.h"
#include "dsrl/env/env.h"
#include "dsrl/reward/reward.h"
#include "dsrl/task/task.h"

namespace dsrl::agent {

/// The largest distance from a point of `box` to `point` (attained at the farthest corner).
/// @throws InvalidArgument if the dimensions differ.
double max_distance_to_point(const Box& box, const Eigen::Ref<const Vector>& point);

/// The numbers of Lemma V.3 and Theorem V.4 for a task under ds-pac.
struct PacBound {
  double epsilon = 0.0;     ///< value error of the PAC-MDP learner
  double delta = 0.0;       ///< failure probability
  double r_fr = 10.0;       ///< reward of the first reach (R_reach)
  double r_nr = -10.0;      ///< reward of not reaching by the deadline (R_fail)
  double epsilon_ds = 0.0;  ///< epsilon / (r_fr - r_nr): the bound on the deadline-safe probability
  double d_max = 0.0;       ///< max distance from the initial box to the target's centre
  double mu = 0.0;          ///< reach threshold (the target ball's radius)
  int deadline = 0;
  double v_min = 0.0;  ///< r_nr
  double v_max = 0.0;  ///< r_fr + (d_max - mu) (T - 1), Theorem V.4's upper end
};

/// @throws InvalidArgument if epsilon < 0, delta is outside [0, 1], deadline < 1 or
/// reach_reward <= fail_reward.
PacBound pac_bound(const task::Task& task, int deadline, const reward::RewardParameters& rewards,
                   double epsilon, double delta);

struct DgpqConfig {
  DgpqParameters learner;
  /// Take learner.v_max from Theorem V.4 (or R_reach when relative_to_balance) instead of as given.
  bool v_max_from_task = true;
  /// Multiplies observation entry i (missing entries: 1). Must not be longer than the observation.
  std::vector<double> feature_weights;
  bool relative_to_balance = false;
  /// Evaluate the greedy policy every this many episodes (and after the last).
  int eval_every = 2;
  int eval_points = 50;
  std::uint64_t eval_seed = 2024;
  /// Evaluation initial states; if empty, eval_points states drawn from the initial box with eval_seed.
  std::vector<Vector> eval_states;

  /// @throws InvalidArgument naming the first field out of range.
  void validate() const;
};

/// The reference configuration for dcmotor-discrete under ds-pac on rmdp-compact observations
/// (docs/DGPQ.md explains it). Its feature_weights have 6 entries (that observation's); for other
/// tasks clear or replace them.
DgpqConfig default_dgpq_config();
/// default_dgpq_config() for `env`: its feature weights are kept only on the environment they
/// were tuned for (dcmotor-discrete with rmdp-compact observations) and cleared elsewhere.
DgpqConfig default_dgpq_config(const env::Env& env);

/// The evaluation states a config stands for (its eval_states, or the drawn ones).
std::vector<Vector> dgpq_eval_states(const task::Task& task, const DgpqConfig& config);

/// One evaluation of the greedy policy on the evaluation states.
struct DgpqEvalRow {
  int episode = 0;  ///< training episodes done
  std::int64_t steps = 0;
  double ds_rate = 0.0;
  double mean_return = 0.0;           ///< undiscounted, whole episode
  double mean_return_to_reach = 0.0;  ///< rewards up to and including the first reach (paper Fig. 7)
  std::int64_t delayed_updates = 0;
  int envelope_points = 0;  ///< over all actions
  double wall_s = 0.0;
};

struct DgpqTrainResult {
  std::vector<DgpqEvalRow> rows;
  int episodes = 0;
  std::int64_t steps = 0;
  std::int64_t delayed_updates = 0;
  double wall_s = 0.0;
  double peak_ds_rate = 0.0;
  int episodes_to_peak = 0;  ///< the first evaluated episode count at which the peak was reached
  double final_ds_rate = 0.0;
};

using DgpqProgress = std::function<void(const DgpqEvalRow&)>;

/// The env-facing agent: feature map + learner.
class DgpqAgent {
 public:
  /// @throws InvalidArgument if the env's actions are continuous or the config is invalid.
  DgpqAgent(const env::Env& env, const DgpqConfig& config);

  const Dgpq& learner() const { return learner_; }
  const DgpqConfig& config() const { return config_; }
  /// Writes the features of env's current observation into out (input_dim entries).
  void features(const env::Env& env, Eigen::Ref<Vector> out) const;
  /// The greedy action at env's current observation (uses scratch space; no allocation).
  int act(const env::Env& env, Rng& rng);
  /// Plays one training episode from the env's current (just reset) state; returns its steps.
  int train_episode(env::Env& env, Rng& rng);

 private:
  DgpqConfig config_;
  Dgpq learner_;
  Vector x_, x_next_;
};

/// Trains DGPQ on a copy of env_template for `episodes` episodes (rng drives resets and ties),
/// evaluating as config says; progress (may be empty) is called after each evaluation.
/// Same rng state and config -> the same rows (wall_s aside).
/// @throws InvalidArgument for continuous actions, episodes < 1 or an invalid config.
DgpqTrainResult train_dgpq(const env::Env& env_template, const DgpqConfig& config, int episodes,
                           Rng& rng, const DgpqProgress& progress = {});

/// Writes rows as CSV: episode,steps,ds_rate,mean_return,mean_return_to_reach,delayed_updates,
/// envelope_points,wall_s. @throws dsrl::Error if the file cannot be written.
void write_dgpq_progress_csv(const std::string& path, const DgpqTrainResult& result);

}  // namespace dsrl::agent
