#pragma once
// The 1-D integrator with a known answer, shared by the evaluation tests.

#include "dsrl/core/sets.h"
#include "dsrl/task/task.h"

namespace dsrl::eval::testing {

// x' = u, |u| <= 1, dt = 1 (so x_{k+1} = x_k + u_k exactly), x0 uniform in [0, 10], target
// [-0.5, 0.5]. x_k can be anywhere in [x0 - k, x0 + k], so the target is reachable by step T iff
// x0 <= T + 0.5. With `wall`, an unsafe interval [3.5, 6.5], wider than one step can jump: from
// x0 >= 4.5 every first step lands in it or beyond it, and from beyond it the target cannot be
// reached.
inline task::Task integrator_task(int deadline, bool wall) {
  task::TaskDefinition d;
  d.name = "integrator";
  d.plant = std::make_unique<plant::LinearPlant>(Matrix::Zero(1, 1), Matrix::Ones(1, 1), 1.0,
                                                 plant::LinearPlant::Time::continuous);
  d.actions = task::ActionSpace::box(make_vector({-1}), make_vector({1}));
  d.initial = Box(make_vector({0}), make_vector({10}));
  d.target = Region(Ball(make_vector({0}), 0.5));
  if (wall) d.unsafe.emplace_back(Ball(make_vector({5}), 1.5));
  d.deadline = deadline;
  return task::Task(std::move(d));
}

}  // namespace dsrl::eval::testing
