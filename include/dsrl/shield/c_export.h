#pragma once
// The deadline-safe shield in C99, for an embedded target (docs/SHIELD_C.md): the controller
// network (controller::to_c), the task's plant step under the model, its set tests, the
// controller's observation as dsrl's environment builds it, and the shield's step rule without an
// optimiser: each step the controller's action is taken if, from its successor, the controller's
// own rollout or the fallback plan shifted by one step is deadline-safe under the model (the
// accepted rollout becomes the new fallback); otherwise the fallback's next action is applied.
//
// Dynamics, sets and rewards are computed in double as dsrl computes them (linear plants with the
// exact discretised matrices, ODE plants with the same RK4 sub-steps and the task's expressions
// written from muparser's byte code, plant::expression_to_c); the network in float, as the C
// controller export. The step allocates nothing: every buffer has the size fixed at export time.

#include <string>
#include <string_view>

#include "dsrl/controller/formats.h"
#include "dsrl/controller/sac_export.h"
#include "dsrl/shield/shield.h"
#include "dsrl/task/task.h"

namespace dsrl::shield {

struct CShieldOptions {
  /// Continuous actions are clipped to the task's box before they reach the plant, as the
  /// environment does with EnvConfig::clip_actions (the controller's and the plan's actions alike).
  bool clip_actions = true;
  /// The shield judges with conservative_task(task, margin) (shield.h), as ShieldConfig::margin:
  /// the target shrunk, the unsafe sets grown and the state limit shrunk by it. 0: the task's sets.
  double margin = 0.0;
};

/// NAME.h and NAME.c: NAME_act (the network, as controller::to_c writes it) and
///   NAME_plant_step, NAME_in_target, NAME_in_unsafe, NAME_within_limits (the model),
///   NAME_shield_reset(&s, x0, plan or NULL), NAME_shield_step(&s, x, u) (the shield),
/// for `task` at the policy's deadline, observation and reward.
/// @throws InvalidArgument, one line naming why, if the prefix is not a C identifier; the policy
/// was made for another task; the plant has no C form here (discrete actions, the chain MDP, an
/// ODE plant other than the attitude task and expression ODEs); an expression uses what has no C
/// translation; the observation needs a reward history that is not ported (rmdp with the
/// distance, stl or native reward); or conservative_task refuses the margin.
controller::CExport to_c_shield(const controller::ExportedPolicy& policy, const task::Task& task,
                                std::string_view name, const CShieldOptions& options = {});

}  // namespace dsrl::shield
