#pragma once
// A model mismatch the shield does not know: the plant an episode runs on differs from the
// task's by a bounded additive disturbance on the state at every step and, for linear plants
// (whose parameters are the matrices A and B), a relative perturbation of every entry.

#include <cstdint>
#include <string_view>

#include "dsrl/task/task.h"

namespace dsrl::shield {

struct Disturbance {
  /// Every step adds w to the state, w_i uniform in [-state, state] (the state's own units).
  double state = 0.0;
  /// Linear plants: every entry of A and B multiplied by (1 + e), e uniform in [-parameters,
  /// parameters], drawn once per episode. Other plants have no parameters to perturb.
  double parameters = 0.0;
  std::uint64_t seed = 0;
};

/// "W" or "W,P" (state bound, relative parameter bound). @throws InvalidArgument naming --disturbance.
Disturbance parse_disturbance(std::string_view text, std::uint64_t seed);

/// The task with its plant disturbed; `stream` picks the episode's draws (same stream, same plant).
/// @throws InvalidArgument if a bound is negative or not finite.
task::Task disturbed_task(const task::Task& task, const Disturbance& disturbance, std::uint64_t stream);

}  // namespace dsrl::shield
