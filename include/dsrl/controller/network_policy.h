#pragma once
// A controller network acting in a dsrl environment: the one env::Policy that evaluates a network
// on observations, so imported controllers, exported ones checked by verify and networks loaded
// from Python play episodes, evaluations and closed loops through the same code as learned
// policies. Its input is made from the observation by an input map: the controller input (the
// observation with the state unscaled, as exported networks and ARCH-COMP controllers take it), or
// the observation as it is.

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "dsrl/controller/network.h"
#include "dsrl/env/env.h"
#include "dsrl/env/policy.h"

namespace dsrl::controller {

/// The arithmetic a network runs in. float32 is what certify's rounding margin assumes
/// (docs/VERIFY.md); float64 computes the network's function with double's rounding.
enum class Precision { float32, float64 };

/// "float32" or "float64". @throws InvalidArgument naming `what` for another name.
Precision parse_precision(std::string_view name, std::string_view what);

/// The observation a controller network without dsrl's metadata takes on `task`: "time" (the
/// state and the time left) for one input more than the task's states, else "plain".
std::string observation_without_metadata(int network_inputs, const task::Task& task);

/// How a network's input is made from an observation column.
struct InputMap {
  Eigen::Index observation_dim = 0;
  /// Per state entry: observed as (cos, sin) and given to the network as atan2(sin, cos). Empty:
  /// the input is the observation as it is.
  std::vector<bool> angle;
  /// The state entries are unscaled to center + half_width * o; empty: taken as they are.
  Vector center, half_width;
};

/// The controller input of env's observations: the state unscaled by env.observation_scale()
/// where the task scales it, angles from their (cos, sin), the other entries as they are.
InputMap controller_input_map(const env::Env& env);

/// The same for observations of `task` scaled by `scale` with `observation_dim` entries (when no
/// environment is built yet).
InputMap controller_input_map(const task::Task& task, const Box& scale, Eigen::Index observation_dim);

/// Policies evaluating `network` in `precision` on observations mapped by `inputs`; the network's
/// output is the action (the environment clips it to the box if its config says so). The factory
/// and the policies it makes share the network.
/// @throws InvalidArgument if there is no network.
env::PolicyFactory network_policy(std::shared_ptr<const Network> network, InputMap inputs,
                                  Precision precision);

/// network_policy on env's controller input (controller_input_map(env)).
/// @throws InvalidArgument as check_fits (naming `what`).
env::PolicyFactory network_policy(std::shared_ptr<const Network> network, const env::Env& env,
                                  std::string_view what, Precision precision = Precision::float64);

}  // namespace dsrl::controller
