#pragma once
// A witness search from one state in the middle of an episode: given the state s_t, the steps
// left k = T - t and whether the episode has reached the target already, find k plant inputs
// whose continuation is deadline-safe (for a reached episode: inputs that stay safe and inside the
// limits for k steps). It is dsrl optimal's shooting search (optimal.h) started from s_t, so the
// same budget (SearchBudget) bounds it, and a previous plan (for instance the last one shifted by
// one step) can be given as the first start. Learners that are taught by witnesses and run-time
// shields call it once per state.

#include <optional>
#include <span>
#include <vector>

#include "dsrl/core/random.h"
#include "dsrl/core/sets.h"
#include "dsrl/eval/optimal.h"
#include "dsrl/env/rollout.h"
#include "dsrl/task/task.h"

namespace dsrl::eval {

struct WitnessQuery {
  Vector state;          ///< s_t (judged are the next steps_left states, not this one)
  int steps_left = 0;    ///< k >= 1
  bool reached = false;  ///< the target was reached before: a safe continuation is enough
  /// A plan to start from (plant inputs; shorter ones are extended by their last input, longer
  /// ones cut). Empty: only the search's own starts.
  std::vector<Vector> warm_start;
};

/// One search. status: witness (result.actions holds steps_left inputs, replayed with env::Env's
/// semantics from the query's state; reach_step is its first reach step, counted from s_t, none
/// when the query had reached already), unreachable (a linear plant's relaxation certifies that no
/// inputs reach the target within steps_left; never for a reached query) or undecided (the budget
/// ran out). The same query, generator state and budget give the same result (unless
/// budget.max_seconds is finite).
/// @throws InvalidArgument for discrete actions, a state of the wrong size or not finite,
/// steps_left < 1, a warm start of the wrong input size, or a budget limit < 1.
PointResult search_witness(const task::Task& task, const WitnessQuery& query, Rng& rng,
                           const SearchBudget& budget = {});

/// `plan` without its first input and with its last one repeated: the warm start of the next
/// step's search. @throws InvalidArgument if plan is empty.
std::vector<Vector> shift_plan(std::span<const Vector> plan);

/// Every witness of a bracket as a closed trajectory: the states s_0..s_T from its initial state
/// under its actions, the inputs and the ds rewards of an env::Env replay at the result's deadline.
/// labels[i] is the index of the witness's state in result.per_point.
struct WitnessTrajectories {
  std::vector<int> labels;
  std::vector<env::Trajectory> trajectories;
};
/// @throws InvalidArgument if the result has no witness.
WitnessTrajectories witness_trajectories(const task::Task& task, const OptimalResult& result);

/// Writes witness_trajectories in the trajectory CSV format (env/trajectory_csv.h).
/// @throws InvalidArgument as witness_trajectories; Error if the file cannot be written.
void write_witnesses_csv(const std::string& path, const task::Task& task,
                         const OptimalResult& result);

}  // namespace dsrl::eval
