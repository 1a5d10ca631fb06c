#pragma once
// A controller network acting in a dsrl environment: the env::Policy that evaluates the network
// on the controller input (the environment's observation with the state unscaled, as exported
// networks and ARCH-COMP controllers take it), so imported controllers play episodes, evaluations
// and closed loops through the same code as learned policies.

#include <memory>

#include "dsrl/controller/network.h"
#include "dsrl/env/env.h"
#include "dsrl/env/policy.h"

namespace dsrl::controller {

/// Policies evaluating `network` in double on env's observations: each observation column is
/// turned into the controller input (the state entries unscaled by the task's observation box
/// where the task scales them, an angle the task observes as (cos, sin) as atan2(sin, cos), the
/// other entries as they are) and the network's output is the action (the environment clips it
/// to the box if its config says so). The factory and the policies it makes share the network.
/// @throws InvalidArgument as check_fits (naming `what`).
env::PolicyFactory network_policy(std::shared_ptr<const Network> network, const env::Env& env,
                                  std::string_view what);

}  // namespace dsrl::controller
