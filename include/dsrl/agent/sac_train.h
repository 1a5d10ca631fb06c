#pragma once
// The SAC training loop (issue 4): collect one step, update, evaluate every eval_every steps on a
// fixed set of initial states with the deterministic (mean) policy, append a row to progress.csv,
// write the checkpoint policy.dsrl; --resume continues from it so that the rows after it are those
// of the uninterrupted run (timing columns aside).
//
// progress.csv columns: step,wall_s,steps_per_s,episodes,ds_rate,eval_return,train_return,
// critic_loss,actor_loss,ent_coef,ent_coef_loss,updates. wall_s and steps_per_s are timings; every
// other column depends only on the seed and the configuration (threads included or not).

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "dsrl/agent/sac.h"
#include "dsrl/env/env.h"
#include "dsrl/nn/mlp.h"

namespace dsrl::agent {

struct TrainOptions {
  std::int64_t steps = 10'000;
  std::int64_t eval_every = 1'000;  ///< a progress row every this many steps, and at the end
  /// A checkpoint at the first row at least this many steps after the last one, and at the end;
  /// 0 writes one at every row. A checkpoint holds the replay buffer (tens of MB), so writing one
  /// every 1000 steps can take as long as the training itself.
  std::int64_t checkpoint_every = 0;
  int eval_points = 20;  ///< initial states of the evaluation, drawn once
  std::uint64_t seed = 0;
  std::uint64_t eval_seed = 1'000'003;
  std::string out_dir;  ///< progress.csv and policy.dsrl go here; empty writes nothing
  bool resume = false;  ///< continue from out_dir/policy.dsrl
  bool checkpoints = true;
  /// The progress line on stderr: 1 on, 0 off, -1 when stderr is a terminal.
  int progress_line = -1;
  /// Fields of the run's identity besides those train_sac records itself (the env's task name,
  /// reward, observation, deadline and reward parameters, the seed and every hyper-parameter);
  /// a field given here replaces the recorded one. A resume must present the same identity.
  nlohmann::json identity = nlohmann::json::object();

  /// @throws InvalidArgument naming the first field out of range.
  void validate() const;
};

struct TrainResult {
  std::int64_t steps = 0;
  std::int64_t episodes = 0;
  std::int64_t updates = 0;
  double wall_s = 0.0;             ///< everything, from the first step of the run (resumes add up)
  double eval_s = 0.0;             ///< of which evaluation
  double checkpoint_s = 0.0;       ///< of which checkpoint writing
  std::int64_t checkpoints = 0;    ///< checkpoints written by this call
  double steps_per_s = 0.0;        ///< steps / wall_s
  double train_steps_per_s = 0.0;  ///< steps / (wall_s - eval_s - checkpoint_s)
  double final_ds_rate = 0.0;
  double final_eval_return = 0.0;
};

/// Trains SAC on (a copy of) env. config.gamma is used as given (callers pick env.default_gamma()).
/// @throws InvalidArgument for discrete-action tasks or bad options; dsrl::Error when a checkpoint
/// to resume from is missing, corrupt, or belongs to another run.
TrainResult train_sac(const env::Env& env, const SacConfig& config, const TrainOptions& options);

/// The policy stored in a checkpoint, enough to act: actor network and the run's description.
struct SacPolicy {
  nlohmann::json meta;  ///< obs_dim, act_dim, hidden, the run identity, step
  nn::Mlp<float> actor;
  /// Deterministic action in [-1, 1]^A (tanh of the mean) for one observation; allocates.
  Eigen::VectorXf act(const Eigen::Ref<const Eigen::VectorXf>& obs) const;
};

/// Reads policy.dsrl. @throws dsrl::Error (ParseError) if it is missing, corrupt or not a SAC
/// checkpoint of a version this build reads.
SacPolicy load_sac_policy(const std::string& path);

/// The checkpoint format's version (the header's).
inline constexpr std::uint32_t kSacCheckpointVersion = 1;

}  // namespace dsrl::agent
