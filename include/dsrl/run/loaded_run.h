#pragma once
// A trained run as the commands after training see it: its configuration, task, environment and
// deterministic policy (whatever learner trained it), its evaluation on N initial states, and the
// evaluation record (eval.json) it keeps.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "dsrl/agent/learner.h"
#include "dsrl/env/env.h"
#include "dsrl/eval/evaluate.h"
#include "dsrl/run/config.h"
#include "dsrl/run/directory.h"

namespace dsrl::run {

/// A run directory opened for use: its config, task (the run's own copy), environment and policy.
struct LoadedRun {
  std::string dir;
  RunConfig config;      ///< as trained (its deadline replaced if another was asked for)
  std::string identity;  ///< identity_hash() of the config as trained
  std::vector<std::string> notes;  ///< about the task (RunDirectory::read_task)
  env::Env env;
  agent::PolicyModel policy;
  PolicyHeader header;
};

/// Opens `dir`. `task_override` replaces the run's task (a note says so); `deadline` evaluates at
/// another deadline than the run's where the observation allows it (plain observations only:
/// others encode T) — a one-line error naming the observation otherwise. `clip` false lets the
/// policy's actions reach the plant unclipped (env::EnvConfig::clip_actions).
/// @throws Error if a file is missing or belongs to another run (policy trained with another
/// config.toml), InvalidArgument if the policy does not fit the environment.
LoadedRun open_run(const std::string& dir, const std::optional<std::string>& task_override = {},
                   const std::optional<int>& deadline = {}, bool clip = true);

struct RunEvaluation {
  LoadedRun run;
  eval::EvaluationResult result;
  std::vector<Vector> states;  ///< the initial states, in order, if config.keep_episodes
  nlohmann::json record;       ///< what eval.json holds
};

/// Evaluates the run's policy on config.points states drawn with config.seed and, when
/// `write_record`, writes eval.json (with "clip": false when clip is off).
RunEvaluation evaluate_run(const std::string& dir, const eval::EvaluationConfig& config,
                           bool write_record = true,
                           const std::optional<std::string>& task_override = {},
                           const std::optional<int>& deadline = {}, bool clip = true);

/// {"ds_rate","ci95":[lo,hi],"points","deadline","seed","reach_rate","collision_rate","miss_rate",
/// "failure_rate","mean_reach_step" (null if nothing reached),"mean_return","interval",
/// "confidence"}.
nlohmann::json to_json(const eval::EvaluationResult& result, const eval::EvaluationConfig& config);

}  // namespace dsrl::run
