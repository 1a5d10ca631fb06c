#include "dsrl/run/controller.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <charconv>
#include <cmath>
#include <memory>

#include "dsrl/controller/network_policy.h"
#include "dsrl/controller/onnx.h"
#include "dsrl/controller/sac_export.h"
#include "dsrl/core/error.h"
#include "dsrl/core/text.h"
#include "dsrl/agent/sac_learner.h"
#include "dsrl/run/loaded_run.h"
#include "dsrl/task/registry.h"

namespace dsrl::run {

namespace {

Controller open_run_controller(const ControllerSpec& spec) {
  require(!spec.observation, "run '{}' acts on the observation it was trained on (an observation "
          "is chosen only for an ONNX controller)", spec.run);
  require(!spec.reward, "run '{}' pays the reward it was trained with (a reward is chosen only for "
          "an ONNX controller)", spec.run);
  LoadedRun run = open_run(spec.run, spec.task, spec.deadline, spec.clip);
  std::string description = fmt::format("run {} ({}, reward {}, {} observations)", spec.run,
                                        run.policy.algorithm, run.config.reward, run.config.obs);
  Controller c{std::move(run.env), std::move(run.policy.factory), spec.run, run.policy.algorithm,
               std::move(description), std::move(run.notes), std::nullopt, {}};
  if (run.policy.sac) {
    try {
      c.network = controller::export_sac_policy(run.policy.sac->actor, c.env).network;
    } catch (const InvalidArgument& e) {
      c.no_network_reason = e.what();
    }
  } else {
    c.no_network_reason = fmt::format("its policy is {} (discrete actions), not a network",
                                      run.policy.algorithm);
  }
  return c;
}

std::string numbers(const Vector& v) {
  return vector_text(v, [](double x) { return fmt::format("{}", x); });
}

Controller open_onnx_controller(const ControllerSpec& spec) {
  const std::string& file = spec.onnx;
  require(spec.task.has_value(), "{}: an ONNX controller needs the task it acts on (--task)", file);
  controller::ImportedController imported = controller::read_onnx(file);
  task::Task task = task::load_task(*spec.task);
  std::optional<controller::PolicyMetadata> meta;
  if (imported.has_dsrl_metadata()) {
    try {
      meta = controller::parse_metadata_properties(imported.metadata);
    } catch (const Error& e) {
      throw InvalidArgument(fmt::format("{}: {}", file, e.what()));
    }
  }
  env::EnvConfig config;
  config.clip_actions = spec.clip;
  std::string origin = "the default";
  if (meta) {
    origin = "its dsrl metadata";
    require(!spec.observation || *spec.observation == meta->observation,
            "{}: the controller takes '{}' observations (its dsrl.observation), not '{}'", file,
            meta->observation, spec.observation.value_or(""));
    config.observation = env::parse_observation_kind(meta->observation);
    const bool memory = config.observation == env::ObservationKind::rmdp ||
                        config.observation == env::ObservationKind::rmdp_compact;
    require(!memory || !spec.reward || *spec.reward == meta->reward,
            "{}: its '{}' observation holds the rewards of '{}' (its dsrl.reward), not of '{}'", file,
            meta->observation, meta->reward, spec.reward.value_or(""));
    config.reward = reward::parse_reward_kind(spec.reward.value_or(meta->reward));
    config.reward_parameters.reach_reward = meta->reach_reward;
    config.reward_parameters.fail_reward = meta->fail_reward;
    // As for runs (run::open_run): rmdp's reward history has one input per step of T.
    require(config.observation != env::ObservationKind::rmdp || !spec.deadline ||
                *spec.deadline == meta->deadline,
            "{}: its 'rmdp' observation has one reward input per step of its deadline T = {} (its "
            "dsrl.deadline); it cannot act at T = {} (plain, time and rmdp-compact controllers can)",
            file, meta->deadline, spec.deadline.value_or(0));
    config.deadline = spec.deadline.value_or(meta->deadline);
    require(std::abs(meta->dt - task.dt()) <= 1e-12 * std::max(1.0, std::abs(task.dt())),
            "{}: the controller was made for a control period of {} s (its dsrl.dt), but task '{}' "
            "has dt = {} s",
            file, meta->dt, task.name(), task.dt());
  } else {
    config.observation = env::parse_observation_kind(spec.observation.value_or(
        controller::observation_without_metadata(imported.network.input_size(), task)));
    config.reward = reward::parse_reward_kind(spec.reward.value_or("ds"));
    config.deadline = spec.deadline;
    if (spec.observation) origin = "--obs";
  }
  env::Env env(std::move(task), config);
  auto network = std::make_shared<const controller::Network>(std::move(imported.network));
  env::PolicyFactory policy = controller::network_policy(network, env, file, spec.precision);
  std::optional<controller::Network> copy = *network;
  std::vector<std::string> notes;
  if (meta) {
    const controller::PolicyMetadata here = controller::policy_metadata(env);
    require(here.inputs == meta->inputs, "{}: its inputs (dsrl.inputs) are not those of task '{}' "
            "with '{}' observations at T = {}", file, env.task().name(), meta->observation,
            env.deadline());
    if (meta->task != env.task().name()) {
      notes.push_back(fmt::format("{} was exported for task '{}'; it acts on task '{}' here", file,
                                  meta->task, env.task().name()));
    }
    const bool same_box = meta->action_low.size() == env.action_low().size() &&
                          meta->action_high.size() == env.action_high().size() &&
                          meta->action_low == env.action_low() && meta->action_high == env.action_high();
    if (!same_box) {
      notes.push_back(fmt::format("{} was exported for the action box {} .. {}; task '{}' has {} .. {}",
                                  file, numbers(meta->action_low), numbers(meta->action_high),
                                  env.task().name(), numbers(env.action_low()),
                                  numbers(env.action_high())));
    }
  }
  std::string description = fmt::format("controller {} ({} observations, from {})", file,
                                        env::to_string(config.observation), origin);
  return Controller{std::move(env),   std::move(policy), file, "onnx", std::move(description),
                    std::move(notes), std::move(copy),   {}};
}

Controller open_policy_controller(const ControllerSpec& spec) {
  require(static_cast<bool>(spec.policy), "give a run directory or an ONNX controller, not neither");
  require(spec.task.has_value(), "{} needs the task it acts on", spec.policy_name);
  env::EnvConfig config;
  config.observation = env::parse_observation_kind(spec.observation.value_or(RunConfig{}.obs));
  config.reward = reward::parse_reward_kind(spec.reward.value_or(RunConfig{}.reward));
  config.reward_parameters = spec.reward_parameters;
  config.deadline = spec.deadline;
  config.clip_actions = spec.clip;
  env::Env env(task::load_task(*spec.task), config);
  return Controller{std::move(env), spec.policy, spec.policy_name, spec.policy_name, spec.policy_name,
                    {}, std::nullopt, fmt::format("{} is not a network", spec.policy_name)};
}

}  // namespace

Controller open_controller(const ControllerSpec& spec) {
  require(spec.run.empty() || spec.onnx.empty(),
          "give a run directory or an ONNX controller, not both");
  if (!spec.run.empty()) return open_run_controller(spec);
  if (!spec.onnx.empty()) return open_onnx_controller(spec);
  return open_policy_controller(spec);
}

ControllerEvaluation evaluate_controller(const Controller& controller,
                                         const eval::EvaluationConfig& config) {
  ControllerEvaluation out;
  out.states = eval::evaluation_states(controller.env.task(), config.points, config.seed);
  out.result = eval::evaluate_states(controller.env, controller.policy, out.states, config);
  out.record = to_json(out.result, config);
  out.record["controller"] = controller.source;
  out.record["task"] = controller.env.task().name();
  out.record["obs"] = env::to_string(controller.env.config().observation);
  out.record["reward"] = reward::to_string(controller.env.config().reward);
  out.record["clip"] = controller.env.config().clip_actions;
  return out;
}

std::vector<int> select_states(std::string_view which,
                               const std::vector<env::EpisodeSummary>& episodes) {
  const int count = static_cast<int>(episodes.size());
  std::vector<int> out;
  if (which == "all") {
    for (int i = 0; i < count; ++i) out.push_back(i);
    return out;
  }
  if (which == "failing") {
    for (int i = 0; i < count; ++i)
      if (eval::classify(episodes[static_cast<std::size_t>(i)]) != eval::Outcome::deadline_safe)
        out.push_back(i);
    return out;
  }
  for (const std::string_view item : split(which)) {
    int index = -1;
    const auto [ptr, ec] = std::from_chars(item.data(), item.data() + item.size(), index);
    require(!item.empty() && ec == std::errc() && ptr == item.data() + item.size(),
            "states: '{}' is not 'all', 'failing' or a list of indices i,j,... ('{}' is not an index)",
            which, item);
    require(index >= 0 && index < count, "states: index {} is out of range 0..{} (the evaluation's "
            "states)", index, count - 1);
    out.push_back(index);
  }
  return out;
}

std::vector<env::Trajectory> trajectories_of(const env::Env& env, const env::PolicyFactory& policy,
                                             const std::vector<Vector>& states,
                                             const std::vector<int>& indices) {
  std::vector<Vector> chosen;
  chosen.reserve(indices.size());
  for (int i : indices) {
    require(i >= 0 && static_cast<std::size_t>(i) < states.size(),
            "trajectories: state {} is out of range 0..{}", i, states.size() - 1);
    chosen.push_back(states[static_cast<std::size_t>(i)]);
  }
  std::vector<env::Trajectory> out;
  if (chosen.empty()) return out;
  const std::unique_ptr<env::Policy> p = policy();
  require(p != nullptr, "trajectories: the policy factory made no policy");
  env::rollout_states(env, *p, chosen, &out);
  return out;
}

nlohmann::json vector_json(const Vector& v) {
  nlohmann::json out = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(v[i]);
  return out;
}

namespace {

std::string marks_text(const env::StateMarks& m) {
  std::vector<std::string> words;
  if (m.in_target) words.emplace_back("target");
  if (m.in_unsafe) words.emplace_back("unsafe");
  if (m.outside_limits) words.emplace_back("outside-limits");
  return words.empty() ? "-" : fmt::format("{}", fmt::join(words, ","));
}

}  // namespace

nlohmann::json trajectory_json(const env::Trajectory& t) {
  const bool diverged = !t.states.empty() && !t.states.back().allFinite();
  const std::size_t kept = t.states.size() - (diverged ? 1 : 0);
  nlohmann::json states = nlohmann::json::array(), actions = nlohmann::json::array(),
                 in_target = nlohmann::json::array(), in_unsafe = nlohmann::json::array(),
                 outside = nlohmann::json::array();
  for (std::size_t k = 0; k < kept; ++k) {
    states.push_back(vector_json(t.states[k]));
    in_target.push_back(t.marks[k].in_target);
    in_unsafe.push_back(t.marks[k].in_unsafe);
    outside.push_back(t.marks[k].outside_limits);
  }
  for (const Vector& a : t.actions) actions.push_back(vector_json(a));
  nlohmann::json out = {{"states", states},       {"actions", actions},   {"rewards", t.rewards},
                        {"in_target", in_target}, {"in_unsafe", in_unsafe}, {"outside_limits", outside}};
  if (diverged) out["diverged_at_step"] = t.states.size() - 1;
  return out;
}

std::string trajectory_text(const task::Task& task, const env::Trajectory& t) {
  const int n = task.state_dim(), m = task.plant().action_dim();
  std::string out = fmt::format("{:>4}", "step");
  for (int i = 1; i <= n; ++i) out += fmt::format(" {:>11}", fmt::format("x{}", i));
  for (int i = 1; i <= m; ++i) out += fmt::format(" {:>11}", fmt::format("u{}", i));
  out += fmt::format(" {:>11}  {}\n", "reward", "marks");
  for (std::size_t k = 0; k < t.states.size(); ++k) {
    out += fmt::format("{:>4}", k);
    for (int i = 0; i < n; ++i) out += fmt::format(" {:>11.5g}", t.states[k][i]);
    for (int i = 0; i < m; ++i) {
      out += k < t.actions.size() ? fmt::format(" {:>11.5g}", t.actions[k][i]) : fmt::format(" {:>11}", "");
    }
    out += k >= 1 && k <= t.rewards.size() ? fmt::format(" {:>11.5g}", t.rewards[k - 1])
                                           : fmt::format(" {:>11}", "");
    out += fmt::format("  {}\n", marks_text(t.marks[k]));
  }
  return out;
}

}  // namespace dsrl::run
