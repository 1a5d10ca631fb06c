#include "dsrl/verify/subject.h"

#include <fmt/format.h>

#include "dsrl/agent/sac_learner.h"
#include "dsrl/controller/onnx.h"
#include "dsrl/controller/policy.h"
#include "dsrl/core/error.h"
#include "dsrl/run/evaluate.h"
#include "dsrl/task/registry.h"

namespace dsrl::verify {

namespace {

NetworkPrecision precision_for(const env::Env& env) {
  NetworkPrecision p;
  p.input_shift = Vector::Zero(env.observation_dim());
  const task::Task& task = env.task();
  if (task.features().scale && task.features().angles.empty()) {
    p.input_shift.head(task.state_dim()) = env.observation_scale().center();
  }
  return p;
}

}  // namespace

NetworkPolicy::NetworkPolicy(const controller::Network& network, const env::Env& env)
    : network_(std::make_shared<const controller::Network>(network)),
      evaluator_(*network_),
      center_(env.observation_scale().center()),
      half_width_(env.observation_scale().half_width()),
      state_dim_(env.task().state_dim()),
      scaled_(env.task().features().scale),
      input_(network.input_size()),
      in_(network.input_size()),
      out_(network.output_size()) {
  controller::check_fits(network, env, "controller");
  require(env.task().features().angles.empty(),
          "controller: task '{}' observes angles as (cos, sin); controller networks take the state",
          env.task().name());
}

void NetworkPolicy::act(const Eigen::Ref<const Matrix>& observations, Eigen::Ref<Matrix> actions) {
  require(observations.rows() == in_.size() && actions.rows() == out_.size() &&
              actions.cols() == observations.cols(),
          "controller: {}x{} observations and {}x{} actions for a network of {} inputs and {} "
          "outputs",
          observations.rows(), observations.cols(), actions.rows(), actions.cols(), in_.size(),
          out_.size());
  for (Eigen::Index j = 0; j < observations.cols(); ++j) {
    input_ = observations.col(j);
    if (scaled_) {
      input_.head(state_dim_) =
          center_ + half_width_.cwiseProduct(observations.col(j).head(state_dim_));
    }
    in_ = input_.cast<float>();
    evaluator_(in_, out_);
    actions.col(j) = out_.cast<double>();
  }
}

Subject network_subject(const controller::Network& network, const env::Env& env,
                        std::string description) {
  controller::check_fits(network, env, description);
  auto shared = std::make_shared<const controller::Network>(network);
  auto prototype = std::make_shared<const env::Env>(env);
  Subject s{std::move(description), env, {}, network, {}, precision_for(env), {}};
  s.policy = [shared, prototype] { return std::make_unique<NetworkPolicy>(*shared, *prototype); };
  return s;
}

namespace {

Subject run_subject(const SubjectSource& source) {
  run::LoadedRun run = run::open_run(*source.run, source.task, source.deadline);
  Subject s{fmt::format("run {}", *source.run), run.env, run.policy.factory, std::nullopt, {},
            precision_for(run.env), run.notes};
  if (run.policy.sac) {
    try {
      s.network = controller::export_sac_policy(run.policy.sac->actor, run.env).network;
    } catch (const InvalidArgument& e) {
      s.no_network_reason = e.what();
    }
  } else {
    s.no_network_reason = fmt::format("its policy is {} (discrete actions), not a network",
                                      run.policy.algorithm);
  }
  return s;
}

Subject controller_subject(const SubjectSource& source) {
  require(source.task.has_value(), "--controller needs --task (the task the controller acts on)");
  const std::string& path = *source.controller;
  const controller::ImportedController imported = controller::read_onnx(path);
  task::Task task = task::load_task(*source.task);
  env::EnvConfig config;
  std::vector<std::string> notes;
  const int n = task.state_dim();
  if (imported.has_dsrl_metadata()) {
    const controller::PolicyMetadata m = controller::parse_metadata_properties(imported.metadata);
    config.observation = env::parse_observation_kind(m.observation);
    config.reward = reward::parse_reward_kind(m.reward);
    config.reward_parameters.reach_reward = m.reach_reward;
    config.reward_parameters.fail_reward = m.fail_reward;
    config.deadline = source.deadline.value_or(m.deadline);
    require(config.observation == env::ObservationKind::plain || *config.deadline == m.deadline,
            "{}: the controller observes '{}', which encodes its deadline T = {}; it cannot run at "
            "T = {}",
            path, m.observation, m.deadline, *config.deadline);
    if (m.task != task.name()) {
      notes.push_back(fmt::format("{} was exported for task '{}'; running it on '{}'", path, m.task,
                                  task.name()));
    }
  } else {
    const int inputs = imported.network.input_size();
    require(inputs == n || inputs == n + 1,
            "{}: controller takes {} inputs, but task '{}' has {} states (a controller without "
            "dsrl metadata must take the state, or the state and the time left)",
            path, inputs, task.name(), n);
    config.observation = inputs == n ? env::ObservationKind::plain : env::ObservationKind::time;
    config.deadline = source.deadline;
  }
  env::Env env(std::move(task), config);
  Subject s = network_subject(imported.network, env, fmt::format("controller {}", path));
  s.notes = std::move(notes);
  return s;
}

}  // namespace

Subject load_subject(const SubjectSource& source) {
  require(source.run.has_value() != source.controller.has_value(),
          "give either --run DIR or --controller FILE.onnx (with --task)");
  return source.run ? run_subject(source) : controller_subject(source);
}

}  // namespace dsrl::verify
