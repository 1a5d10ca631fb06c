#pragma once
// SAC as a Learner (learner.h) on an environment with continuous actions: one environment step,
// then train_freq / gradient_steps updates, with uniform random actions for the first
// learning_starts steps, as SB3 does. The agent acts in [-1, 1]^A; env::unit_to_box maps that onto
// the task's action box. Same seed and configuration → the same sequence of steps, updates and
// losses, with any thread count.

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "dsrl/agent/learner.h"
#include "dsrl/agent/sac.h"
#include "dsrl/agent/sac_guide.h"
#include "dsrl/nn/mlp.h"

namespace dsrl::agent {

/// The deterministic SAC policy: the actor's mean squashed by tanh and mapped onto the action box,
/// for batches of observations. The network always runs on a full batch of `batch` columns, so a
/// column's action does not depend on how many episodes are still running.
class SacActorPolicy final : public env::Policy {
 public:
  /// `actor` must outlive the policy. @throws InvalidArgument if the sizes disagree.
  SacActorPolicy(const nn::Mlp<float>& actor, const Vector& action_low, const Vector& action_high,
                 int batch);
  void act(const Eigen::Ref<const Matrix>& observations, Eigen::Ref<Matrix> actions) override;

 private:
  const nn::Mlp<float>& actor_;
  Eigen::VectorXf low_, span_;
  nn::MlpBatch<float> batch_;
  Eigen::MatrixXf mean_, action_;
};

/// What a SAC policy file holds: the actor and the action box it maps onto.
struct SacPolicyParameters {
  nn::Mlp<float> actor;
  Vector action_low, action_high;
};

class SacLearner final : public Learner {
 public:
  /// Networks initialised from `seed`; the replay buffer holds min(config.buffer_size,
  /// planned_steps) transitions (a run that stops at planned_steps never needs more).
  /// With an enabled guide (sac_guide.h) the learner is taught: its
  /// demonstrations are replayed through the environment into a buffer of guide.config.capacity
  /// transitions that config.demo_share and config.bc_weight draw on; a guided learner that
  /// load() restores may be built without demonstrations (the checkpoint holds them).
  /// @throws InvalidArgument for discrete actions, an invalid config, or a demonstration that is
  /// not deadline-safe in the environment or does not fit it.
  SacLearner(const env::Env& env, const SacConfig& config, std::uint64_t seed,
             std::int64_t planned_steps, SacGuide guide = {});
  ~SacLearner() override;

  std::string algorithm() const override { return std::string(kSacName); }
  ProgressUnit unit() const override { return ProgressUnit::step; }
  const LearnerCounters& counters() const override { return counters_; }
  const env::Env& environment() const override { return env_; }
  env::PolicyFactory policy() const override;
  /// train_return (mean over episodes finished), critic_loss, actor_loss, ent_coef,
  /// ent_coef_loss (means over updates), updates (all so far); guided learners also bc_loss,
  /// bc_accepted (means over updates), demo_transitions (in the buffer), curriculum (the start's
  /// distance before the first reach; NaN once the curriculum has ended), corrections (added so
  /// far), correction_searches and target_entropy (the entropy coefficient's target).
  std::vector<std::string> metric_names() const override;
  std::vector<Metric> take_metrics() override;
  void save(ArchiveWriter& out) const override;
  void load(ArchiveReader& in) override;
  void save_policy(ArchiveWriter& out) const override;

  const SacAgent& agent() const { return *agent_; }
  const ReplayBuffer& buffer() const { return buffer_; }
  bool guided() const { return guide_ != nullptr; }
  /// The demonstration buffer (null unless guided).
  const ReplayBuffer* demonstrations() const;

 private:
  struct Guided;
  void step() override;
  // Resets env_ for the next episode: from the initial box, or along a demonstration.
  void start_episode();
  // Guided: the curriculum's bookkeeping and a correction after the episode that just ended.
  void end_guided_episode();
  // One correction from the episode's state at step t; true if one was added.
  bool correct_from(int t);
  // Replays s0 + inputs in the guide's environment; with add, puts transitions from step `from`
  // on into the demonstration buffer. Returns the episode's summary.
  env::EpisodeSummary replay_demonstration(const Vector& s0, std::span<const Vector> inputs,
                                           int from, bool add);
  void make_guide(SacGuide guide, Rng rng);
  // guided_target_entropy of the initial demonstrations, unless the config gives a target.
  void set_guided_target_entropy();
  std::vector<Metric> guide_metrics() const;
  void save_guide(ArchiveWriter& out) const;
  void load_guide(ArchiveReader& in);

  env::Env env_;
  SacConfig config_;
  Rng env_rng_, act_rng_, update_rng_;
  std::unique_ptr<SacAgent> agent_;
  ReplayBuffer buffer_;
  LearnerCounters counters_;
  Vector episode_s0_;
  std::vector<double> episode_inputs_;  ///< plant inputs of the episode in flight, for a resume
  double episode_return_ = 0.0;
  struct Window {
    double critic = 0, actor = 0, ent = 0, ent_loss = 0, returns = 0, bc = 0, bc_accepted = 0;
    std::int64_t updates = 0, episodes = 0;
  } window_;
  Eigen::VectorXf obs_, next_obs_, action_;
  Vector input_, low_, span_;
  std::unique_ptr<Guided> guide_;
};

/// Reads the body of a SAC policy file (after the algorithm name).
SacPolicyParameters read_sac_policy(ArchiveReader& in);

}  // namespace dsrl::agent
