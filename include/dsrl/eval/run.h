#pragma once
// A trained run (the directory `dsrl train` writes) as evaluate() needs it: the environment it was
// trained on, rebuilt from the checkpoint's identity, and its deterministic policy.

#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "dsrl/agent/sac_train.h"
#include "dsrl/env/env.h"
#include "dsrl/eval/evaluate.h"

namespace dsrl::eval {

struct RunDescription {
  std::string dir;
  std::string task;  ///< as the run's config.toml names it (a built-in name or a task file)
  std::string reward;
  std::string observation;
  int deadline = 0;
  reward::RewardParameters reward_parameters;
  std::int64_t step = 0;  ///< training steps behind the checkpoint
  std::uint64_t seed = 0;  ///< the training seed
};

/// Reads DIR/policy.dsrl's header (and DIR/config.toml for the task as the user gave it).
/// @throws dsrl::Error if the checkpoint is missing, corrupt or lacks the run's identity.
RunDescription describe_run(const std::string& dir);

/// The environment of the run: its task, reward, observation and deadline.
env::Env run_environment(const RunDescription& run);

/// Batch policies acting with the actor's mean (tanh of the mean, mapped from [-1, 1] to the action
/// box [low, high] exactly as training does). The actor is shared read-only between threads.
/// @throws InvalidArgument if the sizes of low, high and the actor disagree.
PolicyFactory sac_policy_factory(std::shared_ptr<const agent::SacPolicy> policy, const Vector& low,
                                 const Vector& high);

struct RunEvaluation {
  RunDescription run;
  EvaluationResult result;
  std::vector<Vector> states;  ///< the initial states, in order, if config.keep_episodes
};

/// Evaluates the checkpoint in DIR on config.points states (evaluate()).
RunEvaluation evaluate_run(const std::string& dir, const EvaluationConfig& config);

/// {"ds_rate","ci95":[lo,hi],"points","deadline","reach_rate","collision_rate","miss_rate",
/// "failure_rate","mean_reach_step" (null if nothing reached), "interval", "confidence"}.
nlohmann::json to_json(const EvaluationResult& result, const EvaluationConfig& config);

}  // namespace dsrl::eval
