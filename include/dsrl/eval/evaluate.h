#pragma once
// The deadline-safe rate of a deterministic controller on N initial states drawn uniformly from
// the task's initial box (the paper's metric, Sec. VI-A), with a confidence interval and the
// breakdown of the failures.
//
// The states depend only on the task and the seed, so every controller evaluated with the same
// seed sees the same states (paired comparisons). Episodes are rolled out (env::rollout_batch) in
// fixed batches of kEvaluationBatch states; batches are spread over threads, and because a batch's
// contents do not depend on the thread count, neither does the result (for policies without state;
// a policy that breaks ties with a generator gets a fresh instance per batch, so it does not either).

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <ostream>
#include <vector>

#include "dsrl/core/sets.h"
#include "dsrl/env/env.h"
#include "dsrl/env/policy.h"
#include "dsrl/eval/interval.h"

namespace dsrl::eval {

/// Episodes are rolled out in batches of this many states (one policy call per step per batch).
inline constexpr int kEvaluationBatch = env::kMaxPolicyBatch;

struct EvaluationConfig {
  int points = 1000;
  std::uint64_t seed = 0;
  int threads = 1;
  double confidence = 0.95;
  IntervalMethod interval = IntervalMethod::wilson;
  bool keep_episodes = false;  ///< fill EvaluationResult::episodes
};

/// Outcome classes partition the episodes: deadline_safe + collided + failed + missed = points.
/// `reached` counts every episode that reached by T, also those that collided afterwards.
struct EvaluationResult {
  int points = 0;
  int deadline = 0;
  int deadline_safe = 0;
  int reached = 0;
  int collided = 0;  ///< hit an unsafe set at some step 1..T
  int failed = 0;    ///< left the state limit or diverged (without a collision first)
  int missed = 0;    ///< neither collided nor failed, but did not reach by T
  double ds_rate = 0.0;
  Interval ci;  ///< at EvaluationConfig::confidence, for ds_rate
  double reach_rate = 0.0;
  double collision_rate = 0.0;
  double failure_rate = 0.0;
  double miss_rate = 0.0;
  /// Mean first reach step over the episodes that reached; empty if none did.
  std::optional<double> mean_reach_step;
  double mean_return = 0.0;           ///< undiscounted, whole episode
  double mean_return_to_reach = 0.0;  ///< up to and including the first reach (paper Fig. 7)
  std::vector<env::EpisodeSummary> episodes;
};

/// The rates of given episodes (of an episode loop other than evaluate's: a shielded one) at the
/// deadline, with config.confidence's interval; the episodes are kept if config.keep_episodes.
/// @throws InvalidArgument if there are no episodes or the confidence is not in (0, 1).
EvaluationResult summarize(std::vector<env::EpisodeSummary> episodes, int deadline,
                           const EvaluationConfig& config);

/// Which of EvaluationResult's classes an episode falls in (a reach followed by a collision is a
/// collision, a failure after a reach is a failure).
enum class Outcome { deadline_safe, collision, failure, miss };
Outcome classify(const env::EpisodeSummary& episode);
/// "deadline-safe", "collision", "failure", "miss".
const char* outcome_name(Outcome outcome);

/// One row per episode: index, the initial state x0_1..x0_n, outcome, first reach / collision /
/// failure step (empty if none) and the undiscounted return; the states and episodes of one
/// evaluation (EvaluationConfig::keep_episodes), in the same order.
/// @throws InvalidArgument if the lists are empty, differ in length or the states in size.
void write_episodes_csv(std::ostream& out, const std::vector<Vector>& states,
                        const std::vector<env::EpisodeSummary>& episodes);

/// The N initial states of an evaluation: uniform in the initial box, drawn in order from Rng(seed).
/// @throws InvalidArgument if points < 1.
std::vector<Vector> evaluation_states(const task::Task& task, int points, std::uint64_t seed);

/// Rolls the policy out from each evaluation state in copies of `prototype` (its task, reward,
/// observation and deadline). @throws InvalidArgument if points or threads < 1, confidence is not
/// in (0, 1), or the factory returns nothing; rethrows what the policy throws.
EvaluationResult evaluate(const env::Env& prototype, const env::PolicyFactory& policy,
                          const EvaluationConfig& config);

/// The same on given initial states.
EvaluationResult evaluate_states(const env::Env& prototype, const env::PolicyFactory& policy,
                                 const std::vector<Vector>& states, const EvaluationConfig& config);

}  // namespace dsrl::eval
