#include "dsrl/verify/subject.h"

#include <fmt/format.h>

#include "dsrl/controller/network_policy.h"
#include "dsrl/core/error.h"
#include "dsrl/run/controller.h"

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

// Certify's bounds and margins take the state itself as the network's first inputs.
void require_state_inputs(const env::Env& env) {
  require(env.task().features().angles.empty(),
          "controller: task '{}' observes angles as (cos, sin); controller networks take the state",
          env.task().name());
}

}  // namespace

Subject network_subject(const controller::Network& network, const env::Env& env,
                        std::string description) {
  env::PolicyFactory policy =
      controller::network_policy(std::make_shared<const controller::Network>(network), env,
                                 description, controller::Precision::float32);
  require_state_inputs(env);
  return Subject{std::move(description), env, std::move(policy), network, {}, precision_for(env), {}};
}

Subject load_subject(const SubjectSource& source) {
  require(source.run.has_value() != source.controller.has_value(),
          "give either --run DIR or --controller FILE.onnx (with --task)");
  require(source.run || source.task,
          "--controller needs --task (the task the controller acts on)");
  run::ControllerSpec spec;
  spec.run = source.run.value_or("");
  spec.onnx = source.controller.value_or("");
  spec.task = source.task;
  spec.deadline = source.deadline;
  spec.precision = controller::Precision::float32;
  run::Controller c = run::open_controller(spec);
  if (source.controller) require_state_inputs(c.env);
  const NetworkPrecision precision = precision_for(c.env);
  return Subject{source.run ? fmt::format("run {}", *source.run)
                            : fmt::format("controller {}", *source.controller),
                 std::move(c.env),
                 std::move(c.policy),
                 std::move(c.network),
                 std::move(c.no_network_reason),
                 precision,
                 std::move(c.notes)};
}

}  // namespace dsrl::verify
