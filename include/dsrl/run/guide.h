#pragma once
// What teaches a guided SAC run (`dsrl train --guide witnesses`, agent/sac_guide.h): witnesses of
// dsrl optimal's search (eval/optimal.h) on states drawn from the initial box as the initial
// demonstrations, and eval's search from one state with k steps left (eval/witness.h) as the
// demonstrator of the on-policy corrections. The search budget is the config's guide-points,
// guide-starts and guide-iterations; it has no wall-clock limit, so a run stays a function of its
// config and seed.

#include <string>
#include <vector>

#include "dsrl/agent/sac_guide.h"
#include "dsrl/run/config.h"
#include "dsrl/task/task.h"

namespace dsrl::run {

struct DemonstrationSearch {
  std::vector<agent::Demonstration> demonstrations;  ///< the witnesses found, in state order
  int points = 0;                                    ///< states searched
  double seconds = 0.0;                              ///< wall time of the search
};

/// Witnesses on config.guide_points states drawn from the task's initial box (a stream of its own
/// split from config.seed), at the config's deadline, on two threads (the result does not depend
/// on them). `config` must be resolved. Finding no witness is not an error here: train() decides
/// (an error for guide = witnesses, unguided training with a note for guide = auto).
DemonstrationSearch search_demonstrations(const RunConfig& config, const task::Task& task);

/// "the witness search found no witness on N states of task ... (its budget)": what train()'s
/// error and note say.
std::string no_witness_text(const RunConfig& config, const task::Task& task, int points);

/// The guide of a config with guide = witnesses: its GuideConfig, the demonstrations given and
/// the witness search as demonstrator (if corrections are on).
agent::SacGuide sac_guide(const RunConfig& config, const task::Task& task,
                          std::vector<agent::Demonstration> demonstrations);

}  // namespace dsrl::run
