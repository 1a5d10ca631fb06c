#pragma once
// Controllers in closed loops, wherever they come from: a trained run's deterministic policy
// (whatever learner trained it) or a feed-forward ONNX controller made elsewhere, each with the
// environment it acts in. What dsrl simulate, rollout and eval show of a controller — trajectories
// with their marks, as text, JSON or CSV — is built here.
//
// An ONNX controller's input is the environment's observation with the state unscaled
// (controller/sac_export.h). Which observation that is, and which reward and deadline build it, comes
// from the dsrl metadata the file carries when dsrl exported it (checked against the task), and
// otherwise from the spec: unless said otherwise, plain observations (the state alone, as
// ARCH-COMP's controllers take it), or time ones for a network with one input more than the states.
//
// Everything that puts a controller in a closed loop opens it here: the command line, verify's
// subjects and Python's load_policy.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dsrl/controller/network_policy.h"
#include "dsrl/env/env.h"
#include "dsrl/env/policy.h"
#include "dsrl/env/rollout.h"
#include "dsrl/eval/evaluate.h"

namespace dsrl::run {

/// Where a controller comes from, and how it acts.
struct ControllerSpec {
  std::string run;   ///< a run directory (what dsrl train wrote); or
  std::string onnx;  ///< an ONNX controller file: at most one of the two. Neither: `policy`.
  /// With onnx or a policy: the task it acts on (required). With run: replaces the run's own task.
  std::optional<std::string> task;
  /// onnx: the observation the network takes. Default: the file's dsrl.observation, else plain
  /// (time for one input more than the task's states: controller::observation_without_metadata).
  /// A policy: default train's (RunConfig's obs).
  std::optional<std::string> observation;
  /// onnx or a policy: the reward the episodes pay. Default: the file's dsrl.reward, else ds.
  std::optional<std::string> reward;
  /// Neither run nor onnx: a policy made elsewhere (a fixed policy, a Python callable, a network in
  /// memory) and its name for the description.
  env::PolicyFactory policy;
  std::string policy_name = "policy";
  /// A policy only: the reward's parameters (a run and a dsrl ONNX file bring their own).
  reward::RewardParameters reward_parameters;
  /// onnx: the arithmetic the network runs in.
  controller::Precision precision = controller::Precision::float64;
  /// The deadline T. Default: a run's own; for onnx the file's dsrl.deadline, else the task's.
  std::optional<int> deadline;
  /// Clip continuous actions to the task's box before they reach the plant.
  bool clip = true;
};

/// A controller with the environment it acts in.
struct Controller {
  env::Env env;  ///< task, observation, deadline, reward and clipping (env.config().clip_actions)
  env::PolicyFactory policy;
  std::string source;     ///< the run directory or the ONNX file
  std::string algorithm;  ///< "sac" or "dgpq" (a run's learner), "onnx", or spec.policy_name
  /// One line about it: "run DIR (sac, reward ds, rmdp-compact observations)" or
  /// "controller FILE (plain observations, from its dsrl metadata)".
  std::string description;
  /// One-line notes for the user: a run's task notes, metadata that names another task or another
  /// action box than the one the controller acts on.
  std::vector<std::string> notes;
  /// The policy as one network on the controller input (controller/sac_export.h): the ONNX file's, a
  /// SAC run's exported actor; none for DGPQ's discrete policies, a policy object, or a SAC policy
  /// that does not export, and then `no_network_reason` says why.
  std::optional<controller::Network> network;
  std::string no_network_reason;
};

/// Opens the controller `spec` names: the one way from a run directory, an ONNX file or a policy
/// object to a policy with the environment it acts in.
/// @throws InvalidArgument if both run and onnx are given, none of run, onnx and policy, onnx or a
/// policy without a task,
/// observation or reward with a run, a value that contradicts the file's dsrl metadata (its
/// observation; its reward where the observation holds it, its deadline for rmdp; its control period;
/// its input layout), or a network that does not fit the task (controller::check_fits);
/// ParseError from controller::read_onnx for a file that is not a supported ONNX controller; what
/// run::open_run throws for a run.
Controller open_controller(const ControllerSpec& spec);

/// The controller's evaluation: eval::evaluate_states on config.points states drawn with
/// config.seed, with the record dsrl eval prints ({run::to_json(result, config), "controller",
/// "task", "obs", "reward", "clip"}).
struct ControllerEvaluation {
  eval::EvaluationResult result;
  std::vector<Vector> states;  ///< the initial states, in order
  nlohmann::json record;
};
ControllerEvaluation evaluate_controller(const Controller& controller,
                                         const eval::EvaluationConfig& config);

/// The evaluation states `which` picks: "all", "failing" (every outcome but deadline-safe) or
/// 0-based indices "i,j,..." (the `index` column of dsrl eval --episodes).
/// @throws InvalidArgument on a malformed or out-of-range index, naming it.
std::vector<int> select_states(std::string_view which,
                               const std::vector<env::EpisodeSummary>& episodes);

/// The episodes from states[i] for each i in `indices`, with their trajectories.
/// @throws InvalidArgument if an index is out of range.
std::vector<env::Trajectory> trajectories_of(const env::Env& env, const env::PolicyFactory& policy,
                                             const std::vector<Vector>& states,
                                             const std::vector<int>& indices);

/// [x_1, ..., x_n] as a JSON array.
nlohmann::json vector_json(const Vector& v);

/// {"states": [[...]], "actions": [[...]], "rewards": [...], "in_target": [...], "in_unsafe":
/// [...], "outside_limits": [...]}: states s_0..s_n and their marks, the plant inputs a_0..a_{n-1},
/// the rewards r_1..r_e the episode paid. A last state that is not finite (JSON has no inf or NaN)
/// is left out with its marks, and "diverged_at_step": n says so.
nlohmann::json trajectory_json(const env::Trajectory& trajectory);

/// The trajectory as a table a person reads: a header `step x1..xn u1..um reward marks`, then one
/// row per state s_k with the input a_k applied at it, the reward r_k paid on reaching it and its
/// marks ("target", "unsafe", "outside-limits", or "-").
std::string trajectory_text(const task::Task& task, const env::Trajectory& trajectory);

}  // namespace dsrl::run
