#pragma once
// Training a run: builds the learner the config names (SAC or DGPQ), trains it in a run directory
// and keeps that directory's files: config.toml and task.toml at the start, a progress row with an
// evaluation of the deterministic policy every eval-every steps (episodes for DGPQ) and at the end,
// checkpoint.dsrl and policy.dsrl as checkpoint-every says and at the end. A resumed run (its
// checkpoint read back, its progress log cut at the checkpoint) ends exactly where an
// uninterrupted one ends: the same progress rows but for the timing columns, the same policy.
//
// The directory is held for the whole call (its lock, core/output_directory.h): a second writer is
// refused with the holder's pid. A directory that holds a run is refused unless the call resumes
// it or overwrites it; overwriting builds the new run's first files (config.toml, task.toml, the
// progress header) in a sibling and swaps it into place before the first step, so a crash leaves
// the old run or the new one, and the new run's progress shows at the path as it trains.

#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "dsrl/agent/learner.h"
#include "dsrl/agent/sac_guide.h"
#include "dsrl/run/config.h"
#include "dsrl/run/directory.h"

namespace dsrl::run {

struct TrainOptions {
  /// Continue the run in the directory from its checkpoint (to the config's budget, which may be
  /// larger than the first time).
  bool resume = false;
  /// Replace the run in the directory, if it holds one (what is there is deleted).
  bool overwrite = false;
  /// The progress line on stderr: 1 on, 0 off, -1 when stderr is a terminal.
  int progress_line = -1;
  /// Called after every step besides the run's own bookkeeping (may be null); returning false
  /// stops training there (what is on disk is the last checkpoint).
  agent::Callback* callback = nullptr;
};

struct TrainSummary {
  std::string algorithm;
  std::string unit;  ///< "step" or "episode"
  std::int64_t steps = 0;
  std::int64_t episodes = 0;
  double wall_s = 0.0;        ///< from the run's first step (resumes add up)
  double eval_s = 0.0;        ///< of which evaluation
  double checkpoint_s = 0.0;  ///< of which checkpoint writing
  std::int64_t checkpoints = 0;  ///< written by this call
  double steps_per_s = 0.0;        ///< steps / wall_s
  double train_steps_per_s = 0.0;  ///< steps / (wall_s - eval_s - checkpoint_s)
  double final_ds_rate = 0.0;
  double final_eval_return = 0.0;
  double peak_ds_rate = 0.0;
  std::int64_t peak_at = 0;  ///< progress (in unit) of the first row with the peak rate
  bool stopped = false;      ///< the callback stopped training before the budget
  std::vector<agent::Metric> metrics;  ///< the learner's metrics of the last row
  /// A fresh run that searched witnesses (guided, or unguided because it found none): states the
  /// witnesses were searched on, the search's wall time (part of wall_s) and the witnesses found.
  int guide_points = 0;
  double guide_s = 0.0;
  int guide_witnesses = 0;
  /// DGPQ: its guarantee's assumptions as far as they can be checked (agent/dgpq_theorem.h).
  std::vector<std::string> assumptions;
  /// One line each for the user: export formats the policy cannot go to
  /// (controller::export_limitation).
  std::vector<std::string> notes;
};

/// What dsrl train --json prints of a summary: {"agent", "unit", "steps", "episodes", "wall_s",
/// "eval_s", "checkpoint_s", "checkpoints", "steps_per_s", "train_steps_per_s", "final_ds_rate",
/// "final_eval_return", "peak_ds_rate", "peak_at", "guide_points", "guide_s", "guide_witnesses"},
/// each metric by its name, "assumptions" and "notes" when there are any.
nlohmann::json to_json(const TrainSummary& summary);

/// The learner `config` names on `env` (config resolved; SAC's buffer sized for the budget). With
/// guide = witnesses, a guided SAC learner taught by `demonstrations` (run/guide.h); one built
/// without them is what a checkpoint is read into.
/// @throws InvalidArgument if the agent does not fit the task's actions.
std::unique_ptr<agent::Learner> make_learner(const RunConfig& config, const env::Env& env,
                                             std::vector<agent::Demonstration> demonstrations = {});

/// Trains `config` (resolved against its task here) in `dir`.
/// @throws InvalidArgument on a bad config or resume with overwrite; Error when another process
/// holds the directory (naming its pid), when it holds a run and neither resume nor overwrite is
/// set, when resuming a run that has no checkpoint or whose checkpoint belongs to another
/// configuration.
TrainSummary train(const RunConfig& config, const RunDirectory& dir,
                   const TrainOptions& options = {});

}  // namespace dsrl::run
