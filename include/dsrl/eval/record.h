#pragma once
// The records an evaluation leaves, written and read in one place: the rates every record carries
// (eval.json, a sweep's collection, a table's rows, the rollout command), one episode's outcome
// and summary as JSON and as words.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "dsrl/env/env.h"
#include "dsrl/eval/evaluate.h"

namespace dsrl::eval {

/// The rates of an evaluation, as its records keep them.
struct Rates {
  double ds_rate = 0.0;
  Interval ci95;
  double reach_rate = 0.0, collision_rate = 0.0, miss_rate = 0.0, failure_rate = 0.0;
};

Rates rates_of(const EvaluationResult& result);

/// The rates of several runs of one setting (seeds): the mean ds rate with its range, and the
/// mean ends of the runs' intervals.
struct RateSpread {
  int count = 0;
  double min = 1.0, max = 0.0;
  double ds_sum = 0.0, ci_lo_sum = 0.0, ci_hi_sum = 0.0;

  void add(const Rates& rates);
  double mean() const { return ds_sum / count; }
  double ci_lo() const { return ci_lo_sum / count; }
  double ci_hi() const { return ci_hi_sum / count; }
};

/// Adds "ds_rate", "ci95": [lo, hi], "reach_rate", "collision_rate", "miss_rate", "failure_rate",
/// in this order, to `record`.
void add_rates(const Rates& rates, nlohmann::json& record);
void add_rates(const Rates& rates, nlohmann::ordered_json& record);

/// The rates of a record add_rates wrote (an eval.json).
/// @throws ParseError naming `source` and the key that is missing or not a number.
Rates read_rates(const nlohmann::json& record, const std::string& source);

/// How many of the episodes are deadline-safe, and which fraction (0 for no episodes).
int count_deadline_safe(const std::vector<env::EpisodeSummary>& episodes);
double deadline_safe_rate(const std::vector<env::EpisodeSummary>& episodes);

/// {"return", "deadline_safe", "reach_step", "collision_step", "failure_step" (null when none),
/// "steps"}.
nlohmann::json episode_json(const env::EpisodeSummary& episode);

/// The outcome of an episode at deadline T in words (eval::classify's classes): "deadline-safe",
/// "collision at step k", "failure at step k", "missed" after T steps, or "undecided" before.
std::string outcome_text(const env::EpisodeSummary& episode, int deadline);

}  // namespace dsrl::eval
