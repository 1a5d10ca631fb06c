#pragma once
// Random valid task files (docs/TASKS.md) for the command-line property harness: every form the
// format allows, drawn from an explicit generator so that a seed names a task.

#include <string>
#include <vector>

#include "dsrl/core/random.h"

namespace dsrl::testing {

struct GeneratedTask {
  std::string toml;
  int state_dim = 0;
  int action_dim = 0;
  bool discrete = false;  ///< actions.set instead of a box
  std::string x0;         ///< a state in the initial box, comma-separated (simulate --x0)
  std::string actions;    ///< open-loop inputs for simulate --actions ("a;b", ',' in a step)
};

/// One task: a linear, ODE, pendulum or chain plant with 1-6 states (now and then up to 20); box
/// or discrete actions; a ball, box (infinite bounds too), half-space or union target; zero to
/// three unsafe sets; limits, observation angles, deadlines and a spec sometimes; coordinates at
/// scales from 1e-4 to 1e4.
GeneratedTask generate_task(Rng& rng);

}  // namespace dsrl::testing
