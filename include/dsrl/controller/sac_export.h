#pragma once
// The deterministic SAC policy as one network, ready to leave dsrl: the actor's means, tanh, and
// the map to the action box, with the observation's scaling folded into the first layer so that the
// network takes the observation as dsrl defines it but with the state unscaled:
//
//   input  = [x_1 .. x_n, (T - t)/T (not plain), balance/R_reach (rmdp-compact),
//             r_1/R_reach .. r_T/R_reach (rmdp), reached flag (rmdp, rmdp-compact)]
//   output = the action in the task's box: low + (tanh(mean) + 1)/2 (high - low).
//
// On `plain` observations it is a pure state-feedback controller u = pi(x). A state the task
// observes as an angle (cos x_i, sin x_i) is an input x_i like the others: the network computes
// its cos and sin before the first layer (Network's angle inputs).

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "dsrl/controller/network.h"
#include "dsrl/env/env.h"
#include "dsrl/nn/mlp.h"

namespace dsrl::controller {

enum class InputKind { state, time_left, balance, reward_history, reached };

/// One entry of the network input.
struct InputSlot {
  InputKind kind = InputKind::state;
  /// The state coordinate (state) or the step (reward_history), 0-based; 0 otherwise.
  int index = 0;
  bool operator==(const InputSlot&) const = default;
};

/// "x1".."xn" (1-based), "time_left", "balance", "r1".."rT", "reached".
std::string input_name(const InputSlot& slot);
/// @throws InvalidArgument if the name is none of input_name's forms.
InputSlot parse_input_name(std::string_view name);

/// What a reader of an exported controller needs to know to use it.
struct PolicyMetadata {
  std::string task;
  std::string observation;  ///< env::to_string(ObservationKind): plain, time, rmdp, rmdp-compact
  std::vector<InputSlot> inputs;
  double dt = 0.0;  ///< control period in seconds
  int deadline = 0;
  Vector action_low, action_high;
  std::string spec;  ///< the STL spec with the deadline filled in
  std::string reward;  ///< reward::to_string(RewardKind): what balance and reward history mean
  double reach_reward = 0.0;  ///< R_reach, the unit of the balance and reward-history inputs
  double fail_reward = 0.0;   ///< R_fail (ds-pac)

  /// True on plain observations: the input is the state alone.
  bool state_feedback() const { return observation == "plain"; }
  /// Number of state inputs.
  int state_dim() const;
};

/// A controller network together with its metadata.
struct ExportedPolicy {
  Network network;
  PolicyMetadata metadata;
};

/// The metadata of controllers for env (its task, observation, deadline, reward and action box).
/// @throws InvalidArgument for a task with discrete actions.
PolicyMetadata policy_metadata(const env::Env& env);

/// One line when a task's policies cannot go to every export format, for `dsrl train` to say
/// before anyone exports: on a task that observes angles as (cos, sin), POLAR and Verisig, which
/// take only affine input layers. Nothing otherwise.
std::optional<std::string> export_limitation(const task::Task& task);

/// The number of controller inputs on env: its observation's size, less one per angle state (the
/// controller takes the angle, not its cos and sin).
int controller_input_dim(const env::Env& env);

/// The deterministic policy of a SAC actor trained on env (actor: obs_dim -> 2A, the means then the
/// log-stds), as described at the top of this file. On a task that observes angles as (cos, sin)
/// the network takes the angle and computes them itself (Network's angle inputs): ONNX and C
/// carry that, POLAR and Verisig, which take only affine input layers, refuse it.
/// @throws InvalidArgument as policy_metadata, or if the actor's sizes do not match env.
ExportedPolicy export_sac_policy(const nn::Mlp<float>& actor, const env::Env& env);

/// The exported network's input for env's current observation (state unscaled, angles as they
/// are); out has controller_input_dim(env) entries. Allocates nothing.
/// @throws InvalidArgument on a wrong size.
void controller_input(const env::Env& env, Eigen::Ref<Vector> out);

/// Checks that a controller fits env: network.input_size() == controller_input_dim(env) and
/// output_size() == env.action_dim(), continuous actions.
/// @throws InvalidArgument naming `what` (e.g. the file) and both sizes.
void check_fits(const Network& network, const env::Env& env, std::string_view what);

/// Metadata as ONNX metadata_props: keys "dsrl.task", "dsrl.observation", "dsrl.inputs" (names
/// joined by ','), "dsrl.dt", "dsrl.deadline", "dsrl.action_low", "dsrl.action_high" (JSON
/// arrays), "dsrl.spec", "dsrl.reward", "dsrl.reach_reward", "dsrl.fail_reward".
std::vector<std::pair<std::string, std::string>> metadata_properties(const PolicyMetadata& metadata);
/// The inverse of metadata_properties (keys not starting with "dsrl." are ignored).
/// @throws InvalidArgument naming the key that is missing or does not parse.
PolicyMetadata parse_metadata_properties(
    const std::vector<std::pair<std::string, std::string>>& properties);

}  // namespace dsrl::controller
