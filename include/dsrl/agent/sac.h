#pragma once
// Soft Actor-Critic as Stable-Baselines3 defines it by default (Haarnoja et al. 2018, with the
// entropy coefficient learned towards target entropy -dim(A)): two critics with Polyak-averaged
// target copies, a tanh-squashed Gaussian actor, Adam everywhere, one update per environment step.
//
// One update, in SB3's order: sample a batch; actor on o -> (a_pi, log pi); entropy-coefficient
// step with alpha = exp(log_alpha) taken before it; actor on o' -> (a', log pi'), targets y = r +
// gamma (1 - d) (min Q_targ(o', a') - alpha log pi') computed once; critic step on 0.5 * sum_k
// mse(Q_k(o, a), y); actor step on mean(alpha log pi - min_k Q_k(o, a_pi)) with the updated critics
// (only dQ/da is back-propagated through them); Polyak update of the targets. Every buffer is
// allocated in the constructor; update() allocates nothing.

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dsrl/core/random.h"
#include "dsrl/nn/adam.h"
#include "dsrl/nn/mlp.h"
#include "dsrl/nn/squashed_gaussian.h"

namespace dsrl::agent {

/// The algorithm's name: SacLearner::algorithm(), the run configurations' agent.
inline constexpr std::string_view kSacName = "sac";

/// Hyper-parameters; the defaults are SB3's SAC defaults.
struct SacConfig {
  std::vector<int> hidden{256, 256};  ///< actor and critic hidden layers
  int batch_size = 256;
  std::int64_t buffer_size = 1'000'000;
  std::int64_t learning_starts = 100;  ///< uniform random actions before this many steps
  double learning_rate = 3e-4;         ///< actor, critics and entropy coefficient
  double gamma = 0.99;
  double tau = 0.005;
  int train_freq = 1;      ///< environment steps between update rounds
  int gradient_steps = 1;  ///< updates per round
  double initial_ent_coef = 1.0;
  bool learn_ent_coef = true;            ///< false: alpha stays initial_ent_coef
  /// Default -dim(A) (SB3's); a learner taught by demonstrations sets its own
  /// (guided_target_entropy in sac_guide.h).
  std::optional<double> target_entropy;
  /// Worker threads for an update (1 or 2: the two critics run side by side). Results do not depend
  /// on it.
  int threads = 1;
  /// Learning from demonstrations (used when update() is given a demonstration buffer): this share
  /// of every batch is drawn from it (DDPGfD), and the actor's loss gets bc_weight times the mean
  /// over the batch of ||tanh(mu(o)) - a_demo||^2 on the demonstration columns where the critics
  /// prefer the demonstrated action, min_k Q_k(o, a_demo) > min_k Q_k(o, a_pi) (Nair et al.'s
  /// Q-filter; Q at a_demo is the critic phase's value, before its step).
  double demo_share = 0.0;
  double bc_weight = 0.0;

  /// @throws InvalidArgument naming the first field out of range.
  void validate() const;
};

/// Transitions stored column-wise (one column per transition) as float, allocated once.
class ReplayBuffer {
 public:
  using Matrix = Eigen::MatrixXf;
  /// @throws InvalidArgument if a dimension or the capacity is < 1.
  ReplayBuffer(int obs_dim, int act_dim, std::int64_t capacity);

  /// Adds one transition (actions in the agent's [-1, 1] scale); overwrites the oldest when full.
  void add(const Eigen::Ref<const Eigen::VectorXf>& obs,
           const Eigen::Ref<const Eigen::VectorXf>& action, float reward,
           const Eigen::Ref<const Eigen::VectorXf>& next_obs, bool terminated);

  int obs_dim() const { return static_cast<int>(obs_.rows()); }
  int act_dim() const { return static_cast<int>(act_.rows()); }
  std::int64_t capacity() const { return capacity_; }
  std::int64_t size() const { return size_; }
  std::int64_t position() const { return pos_; }

  const Matrix& obs() const { return obs_; }
  const Matrix& actions() const { return act_; }
  const Eigen::VectorXf& rewards() const { return rew_; }
  const Matrix& next_obs() const { return next_obs_; }
  const Eigen::VectorXf& terminated() const { return done_; }

  /// Raw access for checkpoints: set_size_position() after writing columns directly.
  Matrix& mutable_obs() { return obs_; }
  Matrix& mutable_actions() { return act_; }
  Eigen::VectorXf& mutable_rewards() { return rew_; }
  Matrix& mutable_next_obs() { return next_obs_; }
  Eigen::VectorXf& mutable_terminated() { return done_; }
  /// @throws InvalidArgument unless 0 <= position < capacity, size <= capacity.
  void set_size_position(std::int64_t size, std::int64_t position);

 private:
  std::int64_t capacity_, size_ = 0, pos_ = 0;
  Matrix obs_, act_, next_obs_;
  Eigen::VectorXf rew_, done_;
};

/// What one update measured (the losses as SB3 logs them).
struct SacLosses {
  double critic_loss = 0.0;
  double actor_loss = 0.0;
  double ent_coef = 0.0;
  double ent_coef_loss = 0.0;
  double bc_loss = 0.0;      ///< the filtered behaviour-cloning term (0 without demonstrations)
  double bc_accepted = 0.0;  ///< the share of demonstration columns the Q-filter kept
};

class SacAgent {
 public:
  using Matrix = Eigen::MatrixXf;

  /// Networks initialised as PyTorch's nn.Linear does, from `rng`.
  /// @throws InvalidArgument if a dimension is < 1 or the config is invalid.
  SacAgent(int obs_dim, int act_dim, const SacConfig& config, Rng& rng);
  SacAgent(const SacAgent&) = delete;
  SacAgent& operator=(const SacAgent&) = delete;
  ~SacAgent();

  int obs_dim() const { return obs_dim_; }
  int act_dim() const { return act_dim_; }
  const SacConfig& config() const { return config_; }

  /// An action in [-1, 1]^A for one observation: the mean action tanh(mu) if deterministic, else a
  /// sample (draws A normals from rng). Allocates nothing.
  /// @throws InvalidArgument on wrong sizes.
  void act(const Eigen::Ref<const Eigen::VectorXf>& obs, bool deterministic, Rng& rng,
           Eigen::Ref<Eigen::VectorXf> action);

  /// One gradient update on a batch drawn from buffer (with replacement) using rng; with a
  /// non-empty `demonstrations` buffer, round(demo_share * batch) of the batch's columns come from
  /// it and the behaviour-cloning term applies to them (SacConfig). Allocates nothing.
  /// @throws InvalidArgument if the buffer is empty or a buffer's dimensions differ from the
  /// agent's.
  SacLosses update(const ReplayBuffer& buffer, Rng& rng,
                   const ReplayBuffer* demonstrations = nullptr);

  /// Floating-point operations of one update (multiply-adds count 2; GEMM work only).
  double update_flops() const;

  double ent_coef() const;
  double target_entropy() const { return target_entropy_; }
  /// The entropy the coefficient's update steers towards from now on.
  /// @throws InvalidArgument if it is not finite.
  void set_target_entropy(double target);
  std::int64_t num_updates() const { return updates_; }

  // Networks and optimiser state, for checkpoints and tests.
  nn::Mlp<float>& actor() { return actor_; }
  const nn::Mlp<float>& actor() const { return actor_; }
  nn::Mlp<float>& critic(int k) { return k == 0 ? q1_ : q2_; }
  nn::Mlp<float>& critic_target(int k) { return k == 0 ? q1_target_ : q2_target_; }
  nn::Adam<float>& actor_optimizer() { return actor_opt_; }
  nn::Adam<float>& critic_optimizer(int k) { return k == 0 ? q1_opt_ : q2_opt_; }
  nn::Adam<float>& ent_coef_optimizer() { return alpha_opt_; }
  float& log_ent_coef() { return log_alpha_; }
  void set_num_updates(std::int64_t n) { updates_ = n; }

 private:
  struct Parallel;
  void gather(const ReplayBuffer& buffer, const ReplayBuffer* demos, int demo_columns, Rng& rng);
  void fill_normal(Rng& rng, Matrix& out);
  void critic_pass(int k, bool with_params);

  int obs_dim_, act_dim_;
  SacConfig config_;
  float target_entropy_;
  nn::Mlp<float> actor_, q1_, q2_, q1_target_, q2_target_;
  nn::Adam<float> actor_opt_, q1_opt_, q2_opt_, alpha_opt_;
  float log_alpha_;
  std::int64_t updates_ = 0;

  // Per-update buffers (batch_size columns).
  Matrix obs_, act_, next_obs_, noise_, next_noise_, d_action_;
  Eigen::VectorXf rew_, done_, target_, d_log_prob_, q_demo_;
  nn::MlpBatch<float> actor_batch_, actor_next_batch_;
  nn::MlpBatch<float> q_batch_[2], q_target_batch_[2];
  nn::SquashedGaussian<float> dist_, next_dist_;
  std::vector<float> actor_grad_, q_grad_[2];
  std::vector<std::int64_t> indices_;
  Eigen::ArrayXf u1_, u2_, radius_;  // Box-Muller scratch
  // Acting (one column).
  nn::MlpBatch<float> act_batch_;
  nn::SquashedGaussian<float> act_dist_;
  Matrix act_noise_;
  // Critic pass inputs for the current phase.
  enum class Phase { target, critic, actor } phase_ = Phase::critic;
  SacLosses last_;
  Parallel* parallel_ = nullptr;
};

}  // namespace dsrl::agent
