#include "dsrl/eval/run.h"

#include <fmt/format.h>

#include <filesystem>
#include <toml++/toml.h>

#include "dsrl/core/error.h"
#include "dsrl/nn/squashed_gaussian.h"
#include "dsrl/task/registry.h"

namespace dsrl::eval {

namespace {

class SacBatchPolicy final : public BatchPolicy {
 public:
  SacBatchPolicy(std::shared_ptr<const agent::SacPolicy> policy, Vector low, Vector high)
      : policy_(std::move(policy)),
        low_(low.cast<float>()),
        span_((high - low).cast<float>()),
        batch_(policy_->actor, kEvaluationBatch),
        mean_(policy_->actor.output_size() / 2, kEvaluationBatch) {}

  void act(const Eigen::Ref<const Eigen::MatrixXf>& observations,
           Eigen::Ref<Eigen::MatrixXf> actions) override {
    const Eigen::Index n = observations.cols();
    require(n <= kEvaluationBatch && observations.rows() == batch_.input().rows() &&
                actions.rows() == mean_.rows() && actions.cols() == n,
            "sac policy: observation or action batch of the wrong shape");
    // The network always runs on a full batch, so a column's action does not depend on how many
    // episodes are still running.
    batch_.input().leftCols(n) = observations;
    batch_.input().rightCols(kEvaluationBatch - n).setZero();
    nn::forward(policy_->actor, batch_);
    nn::SquashedGaussian<float>::mean_action(batch_.output(), mean_);
    for (Eigen::Index j = 0; j < n; ++j)
      actions.col(j) = low_ + (0.5f * (mean_.col(j).array() + 1.0f) * span_.array()).matrix();
  }

 private:
  std::shared_ptr<const agent::SacPolicy> policy_;
  Eigen::VectorXf low_, span_;
  nn::MlpBatch<float> batch_;
  Eigen::MatrixXf mean_;
};

std::string config_task(const std::string& dir) {
  const std::string path = dir + "/config.toml";
  if (!std::filesystem::exists(path)) return {};
  try {
    const toml::table table = toml::parse_file(path);
    return table["task"].value_or(std::string());
  } catch (const toml::parse_error&) {
    return {};
  }
}

std::string checkpoint_path(const std::string& dir) {
  std::string path = dir + "/policy.dsrl";
  if (!std::filesystem::exists(path))
    throw Error(fmt::format("{}: no checkpoint (is '{}' a run directory of dsrl train?)", path, dir));
  return path;
}

RunDescription describe(const std::string& dir, const std::string& path,
                        const agent::SacPolicy& policy) {
  const nlohmann::json& id = policy.meta.value("identity", nlohmann::json::object());
  for (const char* key : {"task", "reward", "obs", "deadline"})
    if (!id.contains(key))
      throw Error(fmt::format("{}: the checkpoint's identity lacks '{}'", path, key));
  RunDescription run;
  run.dir = dir;
  run.task = id.at("task").get<std::string>();
  // A task file is named by its path in config.toml; the identity holds only the task's name.
  const std::string given = config_task(dir);
  if (!given.empty() && given != run.task) {
    try {
      task::load_task(given);
      run.task = given;
    } catch (const Error&) {
      // The file moved since training: fall back to the name (works for built-in tasks).
    }
  }
  run.reward = id.at("reward").get<std::string>();
  run.observation = id.at("obs").get<std::string>();
  run.deadline = id.at("deadline").get<int>();
  if (id.contains("reward_parameters")) {
    const auto p = id.at("reward_parameters").get<std::vector<double>>();
    if (p.size() == 4) run.reward_parameters = {p[0], p[1], p[2], p[3]};
  }
  run.step = policy.meta.value("step", std::int64_t{0});
  run.seed = id.value("seed", std::uint64_t{0});
  return run;
}

}  // namespace

RunDescription describe_run(const std::string& dir) {
  const std::string path = checkpoint_path(dir);
  return describe(dir, path, agent::load_sac_policy(path));
}

env::Env run_environment(const RunDescription& run) {
  env::EnvConfig config;
  config.reward = reward::parse_reward_kind(run.reward);
  config.observation = env::parse_observation_kind(run.observation);
  config.deadline = run.deadline;
  config.reward_parameters = run.reward_parameters;
  return env::Env(task::load_task(run.task), config);
}

PolicyFactory sac_policy_factory(std::shared_ptr<const agent::SacPolicy> policy, const Vector& low,
                                 const Vector& high) {
  require(policy != nullptr, "sac policy: no policy");
  require(low.size() == high.size() && 2 * low.size() == policy->actor.output_size(),
          fmt::format("sac policy: the actor acts in {} dimensions, the action box has {}",
                      policy->actor.output_size() / 2, low.size()));
  return [policy, low, high]() -> std::unique_ptr<BatchPolicy> {
    return std::make_unique<SacBatchPolicy>(policy, low, high);
  };
}

RunEvaluation evaluate_run(const std::string& dir, const EvaluationConfig& config) {
  const std::string path = checkpoint_path(dir);
  auto policy = std::make_shared<const agent::SacPolicy>(agent::load_sac_policy(path));
  RunEvaluation out;
  out.run = describe(dir, path, *policy);
  const env::Env env = run_environment(out.run);
  require(!env.discrete_actions(),
          fmt::format("eval: run '{}' is on a discrete-action task; SAC runs only are evaluated", dir));
  require(policy->actor.input_size() == env.observation_dim(),
          fmt::format("eval: the checkpoint's actor takes {} inputs, the run's environment gives {}",
                      policy->actor.input_size(), env.observation_dim()));
  std::vector<Vector> states = evaluation_states(env.task(), config.points, config.seed);
  out.result = evaluate_states(env, sac_policy_factory(policy, env.action_low(), env.action_high()),
                               states, config);
  if (config.keep_episodes) out.states = std::move(states);
  return out;
}

nlohmann::json to_json(const EvaluationResult& r, const EvaluationConfig& config) {
  return {{"ds_rate", r.ds_rate},
          {"ci95", {r.ci.lo, r.ci.hi}},
          {"interval", to_string(config.interval)},
          {"confidence", config.confidence},
          {"points", r.points},
          {"deadline", r.deadline},
          {"seed", config.seed},
          {"reach_rate", r.reach_rate},
          {"collision_rate", r.collision_rate},
          {"miss_rate", r.miss_rate},
          {"failure_rate", r.failure_rate},
          {"mean_reach_step",
           r.mean_reach_step ? nlohmann::json(*r.mean_reach_step) : nlohmann::json(nullptr)}};
}

}  // namespace dsrl::eval
