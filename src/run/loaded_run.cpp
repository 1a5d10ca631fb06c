#include "dsrl/run/loaded_run.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "dsrl/core/error.h"
#include "dsrl/eval/record.h"
#include "dsrl/run/agents.h"
#include "dsrl/task/toml.h"

namespace dsrl::run {

namespace {

std::string angle_text(const std::vector<int>& angles) {
  if (angles.empty()) return "no angles";
  std::vector<std::string> names;
  for (int i : angles) names.push_back(fmt::format("x{}", i + 1));
  return fmt::format("angles {}", fmt::join(names, ","));
}

// The input map the policy was trained with (older policy files: the run's own task's), checked
// against the task it acts on now.
PolicyInputMap policy_input_map(const RunDirectory& dir, const RunConfig& config,
                                const PolicyHeader& header, const task::Task& task,
                                std::vector<std::string>& notes) {
  std::optional<PolicyInputMap> map = header.inputs;
  if (!map) {
    const task::Task own = dir.read_task(config).task;
    map = PolicyInputMap{own.features().angles, own.features().scale, own.observation_box()};
    if (own.name() != task.name() || task::task_to_toml(own) != task::task_to_toml(task))
      notes.push_back(fmt::format("{} is older than input maps: its inputs are scaled by the run's "
                                  "own task '{}'", dir.policy_path(), own.name()));
  }
  require(map->box.dim() == task.state_dim(),
          "run '{}': its policy takes {} states, task '{}' has {}", dir.path(), map->box.dim(),
          task.name(), task.state_dim());
  require(map->angles == task.features().angles && map->scale == task.features().scale,
          "run '{}': its policy observes {}{}, task '{}' {}{}: the controller's inputs would mean "
          "something else",
          dir.path(), angle_text(map->angles), map->scale ? "" : " unscaled", task.name(),
          angle_text(task.features().angles), task.features().scale ? "" : " unscaled");
  return *map;
}

}  // namespace

LoadedRun open_run(const std::string& dir_path, const std::optional<std::string>& task_override,
                   const std::optional<int>& deadline, bool clip) {
  const RunDirectory dir(dir_path);
  RunConfig config = dir.read_config();
  PolicyHeader header;
  agent::PolicyModel policy = dir.read_policy(&header);
  if (header.config_hash != result_hash(config))
    throw Error(fmt::format("{}: was trained with another configuration than {} says (edited "
                            "after training, or written by an older dsrl whose settings differ: "
                            "retrain it)",
                            dir.policy_path(), dir.config_path()));
  const std::string identity = identity_hash(config);
  RunTask task = dir.read_task(config, task_override);
  std::vector<std::string> notes = std::move(task.notes);
  if (deadline && deadline != config.deadline) {
    const int asked = env::resolve_deadline(task.task, deadline);
    const int trained = env::resolve_deadline(task.task, config.deadline);
    const env::ObservationKind kind = env::parse_observation_kind(config.obs);
    // rmdp's reward history has one entry per step of T, so its input size is T's; the other
    // observations hold time only as the fraction left, (T - t)/T, which reads the same at any T.
    require(kind != env::ObservationKind::rmdp,
            "run '{}' observes 'rmdp', whose reward history has one entry per step of its deadline "
            "T = {}: it can be evaluated only at that deadline (plain, time and rmdp-compact runs "
            "can be evaluated at any)",
            dir_path, trained);
    if (kind != env::ObservationKind::plain && asked != trained)
      notes.push_back(fmt::format(
          "evaluating at T = {} a policy trained at T = {}: its time input (T - t)/T uses T = {}",
          asked, trained, asked));
    config.deadline = asked;
  }
  env::EnvConfig environment = env_config(config);
  environment.clip_actions = clip;
  environment.observation_scale = policy_input_map(dir, config, header, task.task, notes).box;
  env::Env env(std::move(task.task), environment);
  require(policy.observation_dim == env.observation_dim(),
          "run '{}': its policy takes {} inputs, its environment gives {}", dir_path,
          policy.observation_dim, env.observation_dim());
  require(agent_descriptor(policy.algorithm).discrete_actions == env.discrete_actions(),
          "run '{}': a {} policy cannot act on task '{}' ({} actions)", dir_path, policy.algorithm,
          env.task().name(), env.discrete_actions() ? "discrete" : "continuous");
  return LoadedRun{dir_path,         std::move(config), identity, std::move(notes),
                   std::move(env),   std::move(policy), header};
}

nlohmann::json to_json(const eval::EvaluationResult& r, const eval::EvaluationConfig& config) {
  nlohmann::json record = {{"interval", eval::to_string(config.interval)},
          {"confidence", config.confidence},
          {"points", r.points},
          {"deadline", r.deadline},
          {"seed", config.seed},
          {"mean_reach_step",
           r.mean_reach_step ? nlohmann::json(*r.mean_reach_step) : nlohmann::json(nullptr)},
          {"mean_return", r.mean_return}};
  eval::add_rates(eval::rates_of(r), record);
  return record;
}

RunEvaluation evaluate_run(const std::string& dir, const eval::EvaluationConfig& config,
                           bool write_record, const std::optional<std::string>& task_override,
                           const std::optional<int>& deadline, bool clip) {
  RunEvaluation out{open_run(dir, task_override, deadline, clip), {}, {}, {}};
  std::vector<Vector> states =
      eval::evaluation_states(out.run.env.task(), config.points, config.seed);
  out.result = eval::evaluate_states(out.run.env, out.run.policy.factory, states, config);
  if (config.keep_episodes) out.states = std::move(states);
  out.record = to_json(out.result, config);
  out.record["run"] = dir;
  out.record["config_hash"] = out.run.identity;
  out.record["task"] = out.run.config.task;
  out.record["agent"] = out.run.config.agent;
  out.record["reward"] = out.run.config.reward;
  out.record["obs"] = out.run.config.obs;
  out.record["train_seed"] = out.run.config.seed;
  out.record["step"] = out.run.header.steps;
  out.record["episodes"] = out.run.header.episodes;
  if (task_override) out.record["task_override"] = *task_override;
  if (!clip) out.record["clip"] = false;
  if (write_record) RunDirectory(dir).write_eval(out.record);
  return out;
}

}  // namespace dsrl::run
