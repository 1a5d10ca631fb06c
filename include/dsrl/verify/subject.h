#pragma once
// What falsify and certify examine: a controller in closed loop with a task, from a trained run
// directory or from an ONNX file. The environment fixes the task, the observation, the reward and
// the deadline (docs/SEMANTICS.md); the policy is what the environment is stepped with; the network,
// when there is one, is the same function as one feed-forward network on the controller input
// (controller::controller_input: the observation with the state unscaled), which is what certify
// bounds.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dsrl/controller/network.h"
#include "dsrl/env/env.h"
#include "dsrl/env/policy.h"

namespace dsrl::verify {

/// How a network's outputs are computed by the policy that runs it, for the rounding margin that
/// certify adds to its real-arithmetic bounds (docs/VERIFY.md, "Floating point").
struct NetworkPrecision {
  /// The inputs the network is evaluated on are computed from the observation, which scales the
  /// state by the task's observation box: the box's centre for the state entries (0 for the
  /// others and for tasks without scaling). It enters the first layer's margin.
  Vector input_shift;
};

/// A controller in closed loop with a task.
struct Subject {
  std::string description;  ///< "run DIR" or "controller FILE"
  env::Env env;             ///< task, observation, reward and deadline of the closed loop
  env::PolicyFactory policy;
  /// The policy as one network on controller_input(env) (none for DGPQ's discrete policies).
  std::optional<controller::Network> network;
  std::string no_network_reason;  ///< why there is no network, when there is none
  NetworkPrecision precision;
  std::vector<std::string> notes;  ///< one-line remarks for the user (a task override, ...)
};

/// Where a subject comes from: a run directory, or an ONNX controller and a task.
struct SubjectSource {
  std::optional<std::string> run;         ///< a directory `dsrl train` wrote
  std::optional<std::string> controller;  ///< an ONNX file (needs `task`)
  std::optional<std::string> task;        ///< a built-in name or a .toml file
  std::optional<int> deadline;            ///< default: the run's, the controller's or the task's
};

/// The subject of a run (its own task copy, policy and deadline, `task` and `deadline` as
/// run::open_run takes them) or of an ONNX controller on `task`. A controller with dsrl's metadata
/// (controller::parse_metadata_properties) brings its observation, reward and deadline; one
/// without is taken to observe the state alone (`plain`, input size = state size) or the state and
/// the time left (`time`, one more input).
/// @throws InvalidArgument / Error / ParseError with one line: neither or both of run and
/// controller, a controller without a task, a file that does not read, a controller whose sizes do
/// not fit the task.
Subject load_subject(const SubjectSource& source);

/// The subject of a network on an environment (for library callers and tests). Its policy is
/// controller::network_policy in float, as certify's rounding margin assumes.
/// @throws InvalidArgument as controller::check_fits, or for a task that observes angles as (cos,
/// sin) (certify's bounds take the state).
Subject network_subject(const controller::Network& network, const env::Env& env,
                        std::string description = "network");

}  // namespace dsrl::verify
