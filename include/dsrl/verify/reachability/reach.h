#pragma once
// A sound upper bound on P*: initial states from which no action sequence in the action box
// reaches the target by the deadline, certified by an over-approximation of the open-loop
// reachable tube.
//
// The tube is computed in affine arithmetic over the plant's own discrete map: the exact
// zero-order-hold map for linear plants, and for ODE plants the classic RK4 scheme with the task's
// sub-steps (what env steps, docs/SEMANTICS.md), evaluated on the right-hand sides' expressions.
// Every action a_k is a fresh noise symbol per step and coordinate; products get a remainder term;
// after each control step the accumulated remainders become fresh symbols; states that leave the
// state limit end their episode as failures and are cut away. Rounding is covered by a margin per
// step (docs/VERIFY.md). When the tube at some step cannot be shown disjoint from the target, the
// noise symbol that moves it most towards the target is split in two and both halves are followed,
// depth first, up to `max_pieces` pieces.

#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "dsrl/core/sets.h"
#include "dsrl/eval/interval.h"
#include "dsrl/eval/optimal.h"
#include "dsrl/task/task.h"

namespace dsrl::verify {

struct ReachBudget {
  int max_pieces = 2000;  ///< pieces of the tube followed per initial state
  int max_symbols = 400;  ///< noise symbols before the smallest are merged into interval terms
};

struct UnreachableResult {
  bool unreachable = false;  ///< certified: no action sequence reaches the target by the deadline
  /// Not certified because an action sequence was found that reaches the target (within the
  /// state limit until then): the state is reachable, whatever the budget.
  bool reached = false;
  int pieces = 0;  ///< pieces of the tube followed
  /// Not certified: the step at which a piece could not be ruled out (0 if certified).
  int open_step = 0;
};

/// Whether the target is unreachable from s0 within `deadline` steps.
/// @throws InvalidArgument if the task's actions are discrete, the plant is neither linear nor an
/// ODE with expression right-hand sides (the attitude plant, task-file ODEs), an expression uses
/// an operation without a sound enclosure here, deadline < 1, s0 does not fit, or a budget limit
/// is < 1.
UnreachableResult certify_unreachable(const task::Task& task, int deadline, const Vector& s0,
                                      const ReachBudget& budget = {});

struct UnreachableConfig {
  int deadline = 0;  ///< 0: the task's default
  int points = 1000;
  std::uint64_t seed = 0;  ///< the states of `dsrl optimal --points N --seed S`
  int threads = 1;
  ReachBudget budget;
  double confidence = 0.95;
};

struct UnreachableBound {
  std::string task;
  int deadline = 0;
  int points = 0;
  int certified_unreachable = 0;
  int reached = 0;  ///< states shown reachable by an action sequence
  double p_star_hi = 1.0;  ///< 1 - certified_unreachable / points: a bound on the N states
  double p_star_hi_ci = 1.0;  ///< Wilson's upper end for points - certified_unreachable: on P*
  std::vector<UnreachableResult> per_point;
  double seconds = 0.0;
  std::string method;
};

/// certify_unreachable on the N states eval::optimal_bracket draws for the same seed (the i-th
/// state is the i-th draw from Rng(seed)), so its per-point results can be combined with the
/// bracket's. Results do not depend on the thread count.
/// @throws InvalidArgument as certify_unreachable, or if points < 1 or threads is not in
/// 1..256.
UnreachableBound unreachable_bound(const task::Task& task, const UnreachableConfig& config);

/// Runs certify_unreachable on the states `bracket` (eval::optimal_bracket's result) left
/// undecided and counts those certified into its upper bound: their status, certified_unreachable,
/// p_star_hi, ci95.hi (Wilson at `confidence`) and method change; witnesses and p_star_lo do not.
/// Returns how many states it certified.
/// @throws InvalidArgument as certify_unreachable, if the bracket has no per-state results, or if
/// threads is not in 1..256.
int tighten_upper_bound(const task::Task& task, eval::OptimalResult& bracket,
                        const ReachBudget& budget = {}, int threads = 1,
                        double confidence = 0.95);

/// {"task","deadline","points","certified_unreachable","reached","p_star_hi","p_star_hi_ci95",
/// "seconds","method","per_point":[{"status" (unreachable, reached, open),"pieces","open_step"}]}
/// with per_point in the order of the states.
nlohmann::json to_json(const UnreachableBound& bound);

}  // namespace dsrl::verify
