#pragma once
// The paper's PAC case study (Section VI.D, Figs. 7-8): DGPQ trained under ds-pac on a task with
// discrete actions, its deadline-safe rate on the test states beside a witness lower bound on P*
// computed on those states, and the check of Theorem V.4's consequence: the peak rate is at least
// P*_lo - epsilon_ds. It trains several seeds (10 by default: the first ten from --seed, none
// chosen for its result) on the same test states and reports how many meet the criterion.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "dsrl/agent/pac.h"
#include "dsrl/eval/discrete_witness.h"
#include "dsrl/experiment/paper/presets.h"
#include "dsrl/run/config.h"
#include "dsrl/run/train.h"

namespace dsrl::experiment {

struct PacOptions {
  /// OUT/seed-S is the DGPQ run of seed S; OUT/witnesses.json, result.json, figures.
  std::string out;
  run::RunConfig run = pac_run_config();  ///< run.seed is the first seed
  int seeds = 10;                         ///< seeds run.seed, run.seed + 1, ...
  double epsilon = 1.0;
  double delta = 0.05;
  eval::DiscreteWitnessConfig search;
  bool plots = true;
  bool progress = false;  ///< the training progress line on stderr
  /// Replace OUT as a whole; without it, an OUT that holds anything is refused.
  bool overwrite = false;
};

/// One seed's run and whether it meets the criterion.
struct PacSeedResult {
  std::uint64_t seed = 0;
  std::string run_dir;
  run::TrainSummary train;
  bool bound_holds = false;  ///< peak rate >= P*_lo - epsilon_ds
  /// The episodes trained at the first evaluation that met the criterion (none if it never did).
  std::optional<std::int64_t> episodes_to_criterion;
};

struct PacResult {
  std::vector<PacSeedResult> runs;  ///< in seed order
  eval::DiscreteWitnessResult witnesses;
  agent::PacBound bound;
  int holding = 0;  ///< runs that meet the criterion
  double witness_s = 0.0;
  double wall_s = 0.0;
  std::vector<std::string> figures;  ///< PNG files written (none if gnuplot failed)
  /// DGPQ's assumptions as the first seed's run reports them (run::TrainSummary::assumptions).
  std::vector<std::string> assumptions;
};

/// Searches witnesses, trains every seed, checks the bound per seed and writes
/// OUT/witnesses.json, OUT/result.json and (if plots) OUT/pac.gp, fig7_cumulative_reward.png and
/// fig8_ds_rate.png (mean and min-max band over the seeds).
/// @throws InvalidArgument on a bad option (a continuous task, a reward other than ds-pac,
/// seeds < 1).
PacResult reproduce_pac(const PacOptions& options);

/// The headline numbers: episodes, seeds, holding (runs meeting the criterion), p_star_lo,
/// epsilon_ds, delta, threshold (P*_lo - epsilon_ds), and per run: seed, peak_ds_rate,
/// episodes_to_peak, episodes_to_criterion (null if never), bound_holds.
nlohmann::json pac_summary(const PacResult& result);
/// Everything result.json holds: the summary and the run's details.
nlohmann::json pac_details(const PacResult& result, const PacOptions& options);

}  // namespace dsrl::experiment
