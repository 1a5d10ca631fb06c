#pragma once
// DGPQ as a Learner (learner.h) on an environment with discrete actions (the learner itself is
// dgpq_core.h). Progress is counted in episodes.
//
// The learner sees feature vectors: the env's observation, entry by entry multiplied by
// DgpqConfig::feature_weights (a weight of 0 drops an entry). It acts greedily on Q̂ with random
// tie-breaking, during training and evaluation alike (DGPQ explores through optimism, not noise).
//
// Value form. With `relative_to_balance`, the learner represents Q(x, a) = -b(x) + U(x, a), b the
// env's balance, and learns U from the rewards r_t + b_{t-1} - b_t (r_T + b_{T-1} at the end, so
// the rewards still sum to the return). For ds and ds-pac with gamma = 1 this is exact (every
// episode's return is R_reach or R_fail, so the value-to-go is that return minus what was paid so
// far, b), it gives the same greedy actions (b does not depend on the action), U's range is
// [R_fail, R_reach] and U = Q at s_0 where b = 0, so a PAC statement on U at s_0 is one on Q.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "dsrl/agent/dgpq_core.h"
#include "dsrl/agent/learner.h"
#include "dsrl/core/random.h"
#include "dsrl/env/env.h"

namespace dsrl::agent {

/// The algorithm's name: DgpqLearner::algorithm(), the run configurations' agent.
inline constexpr std::string_view kDgpqName = "dgpq";

struct DgpqConfig {
  DgpqParameters learner;
  /// Take learner.v_max from Theorem V.4 (or R_reach when relative_to_balance) instead of as given.
  bool v_max_from_task = true;
  /// Multiplies observation entry i (missing entries: 1). Must not be longer than the observation.
  /// Empty: derived_feature_weights() of the env (the default); given: an explicit override.
  std::vector<double> feature_weights;
  bool relative_to_balance = false;
  /// Set learner.epsilon1 and learner.variance_tolerance as DGPQ's theorem does for
  /// (pac_epsilon, pac_delta) on the env (dgpq_theorem.h) instead of as given.
  bool theorem = false;
  double pac_epsilon = 1.0;
  double pac_delta = 0.05;

  /// @throws InvalidArgument naming the first field out of range.
  void validate() const;
};

/// Greedy on the envelopes Q̂_a (features as the learner saw them), ties broken by its own
/// generator, which every new policy object starts from the same seed.
class DgpqGreedyPolicy final : public env::Policy {
 public:
  /// `envelopes` must outlive the policy. @throws InvalidArgument if none are given.
  DgpqGreedyPolicy(const std::vector<LipschitzEnvelope>& envelopes,
                   std::vector<double> feature_weights, std::uint64_t tie_seed);
  void act(const Eigen::Ref<const Matrix>& observations, Eigen::Ref<Matrix> actions) override;

 private:
  const std::vector<LipschitzEnvelope>& envelopes_;
  std::vector<double> weights_;
  Rng rng_;
  Vector x_;
  std::vector<int> ties_;
};

class DgpqLearner final : public Learner {
 public:
  /// @throws InvalidArgument if the env's actions are continuous or the config is invalid.
  DgpqLearner(const env::Env& env, const DgpqConfig& config, std::uint64_t seed);

  std::string algorithm() const override { return std::string(kDgpqName); }
  ProgressUnit unit() const override { return ProgressUnit::episode; }
  const LearnerCounters& counters() const override { return counters_; }
  const env::Env& environment() const override { return env_; }
  env::PolicyFactory policy() const override;
  /// delayed_updates and envelope_points (over all actions), both totals so far;
  /// lipschitz_lower_bound: the largest |r_i - r_j| / |x_i - x_j| over pairs of terminal samples of
  /// one action (at a terminal step Q*(x, a) = r exactly, the plant being deterministic), a lower
  /// bound on the Lipschitz constant of Q* that L_Q must exceed; value_range_violations: training
  /// episodes whose return (in the learner's value form) left [V_min, V_max].
  std::vector<std::string> metric_names() const override {
    return {"delayed_updates", "envelope_points", "lipschitz_lower_bound",
            "value_range_violations"};
  }
  std::vector<Metric> take_metrics() override;
  void save(ArchiveWriter& out) const override;
  void load(ArchiveReader& in) override;
  void save_policy(ArchiveWriter& out) const override;

  const Dgpq& dgpq() const { return dgpq_; }
  const DgpqConfig& config() const { return config_; }

 private:
  void step() override;
  void features(Eigen::Ref<Vector> out) const;
  void note_terminal(int action, double reward);

  env::Env env_;
  DgpqConfig config_;
  Dgpq dgpq_;
  Rng rng_;
  LearnerCounters counters_;
  bool in_episode_ = false;
  Vector episode_s0_;
  std::vector<int> episode_actions_;
  Vector x_, x_next_;
  // Run-time checks of the guarantee's assumptions (metric_names()).
  double v_min_ = 0.0;
  double episode_return_ = 0.0;
  std::int64_t value_range_violations_ = 0;
  double lipschitz_lower_bound_ = 0.0;
  std::vector<std::vector<std::pair<Vector, double>>> terminal_samples_;  ///< per action, capped
};

/// Feature weights derived from the task: every observation entry divided by the half-width of the
/// range it takes in an episode, so that each spans about [-1, 1] in the learner's metric.
///  - a state entry (scaled by the observation box, so the initial box spans [-1, 1]): the state
///    limit's half-width over the observation box's if the task has a limit, else 1 (the initial
///    box is the only range the task declares); an unscaled entry: 1 / that half-width itself;
///  - cos and sin of an angle: 1;
///  - time left, in [0, 1]: 2; the reached flag, in {0, 1}: 2;
///  - the balance and the reward history (rmdp): 0 when relative_to_balance (U does not depend
///    on them, dgpq.h's file comment); else, under ds-pac, R_reach over half of Theorem V.4's
///    shaping range (v_max - R_reach), and 1 under other rewards (no declared range).
std::vector<double> derived_feature_weights(const env::Env& env, bool relative_to_balance);

/// The weights a learner on `env` with `config` uses: config.feature_weights if given, else
/// derived_feature_weights().
std::vector<double> resolved_feature_weights(const env::Env& env, const DgpqConfig& config);

/// The parameters a DGPQ learner on `env` runs with: config.learner with v_max resolved.
/// @throws InvalidArgument as DgpqLearner's constructor.
DgpqParameters resolved_dgpq_parameters(const env::Env& env, const DgpqConfig& config);

/// A policy read back from DgpqLearner::save_policy (after the algorithm name).
struct DgpqPolicyParameters {
  std::vector<LipschitzEnvelope> envelopes;
  std::vector<double> feature_weights;
};
DgpqPolicyParameters read_dgpq_policy(ArchiveReader& in);

/// The seed of every DGPQ policy's tie-breaking generator.
inline constexpr std::uint64_t kDgpqTieSeed = 0x5bd1e995ULL;

}  // namespace dsrl::agent
