#pragma once
// A witness lower bound on P* for tasks with discrete actions: for each initial state, a
// search over the action sequences of length T for one that is deadline-safe (docs/SEMANTICS.md: some
// s_k, k in 1..T, in the target; no s_k in an unsafe set or outside the state limit).
//
// The search is a beam search over depth t = 1..T. Nodes that collide or fail are dropped; nodes
// that have reached are kept first (ranked by their margin to the unsafe sets) and only need to stay
// safe until T. The others are ranked by a look-ahead score: the smallest distance to the target's
// centre along constant-action continuations (every action, `lookahead` steps), which sees the
// momentum a bare distance misses. Near-duplicate states (same cell of a grid scaled by the
// task's observation box) keep only the best node, so the beam stays diverse.
//
// Reachability prune, for linear plants: x_{t+k} = Ad^k x_t + sum_j Ad^(k-1-j) Bd u_{t+j}, so
// |x_{t+k} - c| >= |Ad^k x_t - c| - R_k with R_k = sum_{j<k} max_u |Ad^j Bd u|. A node for which
// this lower bound exceeds the target's bounding radius at every remaining k cannot reach: it is
// dropped, and if the initial state itself is such a node it is certified unreachable.
//
// Every witness is replayed through env::Env (the environment's semantics, avoid included) and
// counted only if that replay is deadline-safe.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "dsrl/core/sets.h"
#include "dsrl/eval/optimal.h"
#include "dsrl/task/task.h"

namespace dsrl::eval {

struct DiscreteWitnessConfig {
  std::optional<int> deadline;  ///< none: the task's default
  int beam_width = 48;      ///< nodes kept per depth
  int lookahead = 30;       ///< steps of each constant-action continuation in the score
  double cell = 0.02;       ///< dedup grid cell, in units of the observation box's half-widths
  int threads = 1;          ///< states searched in parallel (results do not depend on it)

  /// @throws InvalidArgument naming the first field out of range.
  void validate() const;
};

/// witness: a deadline-safe action sequence was found and replayed; unreachable: certified by the
/// reachability bound (linear plants only); undecided: neither. The same statuses as dsrl optimal's.
using WitnessStatus = PointStatus;

struct DiscreteWitness {
  Vector initial_state;
  WitnessStatus status = WitnessStatus::undecided;
  std::vector<int> actions;  ///< deadline entries when status == witness
  std::optional<int> reach_step;
  std::int64_t expansions = 0;  ///< plant steps of the search (look-ahead included)
  std::int64_t pruned = 0;      ///< nodes dropped by the reachability bound
};

struct DiscreteWitnessResult {
  std::string task;
  int deadline = 0;
  int points = 0;
  int witnesses = 0;
  int certified_unreachable = 0;
  double p_star_lo = 0.0;  ///< witnesses / points
  double p_star_hi = 1.0;  ///< 1 - certified_unreachable / points
  std::vector<DiscreteWitness> results;
};

/// Searches one initial state. @throws InvalidArgument if the task's actions are continuous or
/// s0 has the wrong size or is not finite.
DiscreteWitness find_discrete_witness(const task::Task& task, const Eigen::Ref<const Vector>& s0,
                                      const DiscreteWitnessConfig& config);

/// Searches every state in `states` and sums up.
DiscreteWitnessResult find_discrete_witnesses(const task::Task& task,
                                              const std::vector<Vector>& states,
                                              const DiscreteWitnessConfig& config);

/// Replays `actions` from s0 through env::Env and says whether the episode is deadline-safe.
/// @throws InvalidArgument if there are not `deadline` actions or one is out of range.
bool replay_is_deadline_safe(const task::Task& task, int deadline, const Eigen::Ref<const Vector>& s0,
                             const std::vector<int>& actions);

}  // namespace dsrl::eval
