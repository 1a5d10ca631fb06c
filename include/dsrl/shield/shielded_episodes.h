#pragma once
// Shielded episodes and their evaluation: the shield (shield.h) around a controller in an episode
// of the model, or of a disturbed plant the shield does not know (disturbance.h).

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "dsrl/env/env.h"
#include "dsrl/env/policy.h"
#include "dsrl/env/rollout.h"
#include "dsrl/eval/evaluate.h"
#include "dsrl/shield/disturbance.h"
#include "dsrl/shield/shield.h"

namespace dsrl::shield {

/// One shielded episode: the trajectory (states, applied inputs, rewards, marks), the episode's
/// judgement, and per step how the shield decided and how long it took.
struct ShieldedEpisode {
  env::Trajectory trajectory;
  env::EpisodeSummary episode;
  std::vector<Check> checks;     ///< one per step
  std::vector<double> seconds;   ///< one per step: the shield's decision time (wall clock)
  std::vector<double> cpu_seconds;  ///< one per step: the decision's CPU time
  PlanSource source = PlanSource::none;
  std::vector<Vector> initial_plan;  ///< the first plan (T inputs; empty without guarantee)
  int interventions() const;
};

/// Plays one episode from s0 in a copy of `prototype` with the controller behind a shield; with a
/// disturbance the episode runs on disturbed_task(prototype.task(), *disturbance, stream) and the
/// shield keeps judging with the model. `rng` drives the shield's searches.
/// @throws what Shield's constructor, reset and step throw, InvalidArgument for a state of the
/// wrong size; rethrows what the controller throws.
ShieldedEpisode run_shielded(const env::Env& prototype, env::Policy& controller, const Eigen::Ref<const Vector>& s0,
                             const ShieldConfig& config, Rng& rng,
                             std::optional<std::span<const Vector>> initial_plan = std::nullopt,
                             const Disturbance* disturbance = nullptr, std::uint64_t stream = 0);

/// {"source": where the first plan came from, "guaranteed", "initial_plan": [[...]] (T inputs, or
/// empty), "checks": [one per step], "interventions": [the 0-based steps where the fallback was
/// applied], "seconds" and "cpu_seconds": {"median", "p99", "max"}, "dt"}.
nlohmann::json to_json(const ShieldedEpisode& episode, double dt);

/// "shield: first plan from the witness search; 2 interventions (steps 3, 4) in 20 steps, ..."
/// (one line, with its newline).
std::string summary_line(const ShieldedEpisode& episode);

/// Order statistics of the per-step decision times, in seconds.
struct TimeStats {
  double median = 0.0, p99 = 0.0, max = 0.0;
};
/// @throws InvalidArgument if there are no times.
TimeStats time_stats(std::vector<double> seconds);

struct ShieldedEvaluation {
  eval::EvaluationResult result;   ///< the shielded closed loop's rates (eval::summarize)
  int guaranteed = 0;              ///< states where the first plan was found
  int guaranteed_safe = 0;         ///< of those, the episodes that were deadline-safe
  long steps = 0;
  long interventions = 0;
  long searched = 0;               ///< steps decided by a per-step witness search
  TimeStats time;      ///< of the decision times, wall clock
  TimeStats cpu_time;  ///< of the decisions' CPU times
  double dt = 0.0;
  std::vector<ShieldedEpisode> episodes;  ///< with EvaluationConfig::keep_episodes
  double guaranteed_rate() const { return result.points ? static_cast<double>(guaranteed) / result.points : 0.0; }
  double intervention_rate() const { return steps ? static_cast<double>(interventions) / steps : 0.0; }
};

/// {"shielded_rate", "shielded_ci", "guaranteed_rate", "guaranteed_safe_rate" (of the guaranteed
/// states), "intervention_rate" (of all steps), "search_rate", "shield_seconds" (wall clock) and
/// "shield_cpu_seconds": {"median", "p99", "max"}, "dt", the shielded outcome counts}.
nlohmann::json to_json(const ShieldedEvaluation& evaluation);

/// One shielded episode from each state, config.threads at a time; state i's searches draw from
/// the i-th generator split from Rng(config.seed), its disturbance from stream i: the result does
/// not depend on the thread count (the times aside). Without a shield (null) the controller acts
/// alone (every check `pass`), on the disturbed plant if one is given.
/// @throws InvalidArgument for no states, threads < 1, or what run_shielded throws.
ShieldedEvaluation evaluate_shielded(const env::Env& prototype, const env::PolicyFactory& policy,
                                     const std::vector<Vector>& states, const ShieldConfig* shield,
                                     const eval::EvaluationConfig& config,
                                     const Disturbance* disturbance = nullptr);

/// What dsrl eval --shield / --disturbance adds to an evaluation's record: {"disturbance": {...},
/// "disturbed": the controller alone on the disturbed plant (with a disturbance), "shield": the
/// shielded evaluation with its configuration (with a shield)}. At least one of the two is given.
/// @throws InvalidArgument if neither is, or as evaluate_shielded.
nlohmann::json shield_record(const env::Env& prototype, const env::PolicyFactory& policy,
                             const std::vector<Vector>& states, const ShieldConfig* shield,
                             const eval::EvaluationConfig& config, const Disturbance* disturbance);

/// One line per part of shield_record: "shielded: deadline-safe 0.998 [...] ...".
std::string shield_record_text(const nlohmann::json& record);

/// `episodes` episodes one after the other, each from a state drawn from the initial box with rng
/// (which also drives the shield's searches, and may be the one a random controller draws from).
/// @throws InvalidArgument if episodes < 1; as run_shielded.
std::vector<ShieldedEpisode> play_shielded(const env::Env& prototype, env::Policy& controller, Rng& rng,
                                           int episodes, const ShieldConfig& config);

}  // namespace dsrl::shield
