#pragma once
// The results of a sweep (sweep.h), from whatever has finished: one row per done entry (its
// eval.json and training time), the entries still missing with their state, and the tables,
// CSV, JSON and training-curve figures of them. Reading only: collecting never changes a run.

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "dsrl/eval/record.h"
#include "dsrl/experiment/sweep/sweep.h"

namespace dsrl::experiment {

struct CollectedRun {
  std::size_t index = 0;
  std::string name;
  std::string dir;  ///< runs/NAME, relative to the sweep
  run::RunConfig config;
  eval::Rates rates;
  double mean_return = 0.0;
  int points = 0;
  std::int64_t steps = 0, episodes = 0;
  double train_seconds = 0.0;  ///< wall time of training (the last progress row's wall_s)
};

struct Collection {
  std::size_t entries = 0;
  std::vector<CollectedRun> runs;      ///< done entries, in entry order
  std::vector<EntryStatus> missing;    ///< the others, in entry order
  /// Fields whose values differ between entries, in field order (also those resolved from
  /// others, like gamma from the reward).
  std::vector<std::string> varying;
};

/// Every entry: the done ones' results, the others' states.
/// @throws Error if a done run's files cannot be read.
Collection collect_sweep(const Sweep& sweep);

/// The result of one done entry. @throws Error if its files cannot be read.
CollectedRun collect_run(const Sweep& sweep, std::size_t index);

/// {"entries", "varying", "runs":[{"index","name","dir","config":{...},"ds_rate","ci95":[lo,hi],
/// "reach_rate","collision_rate","miss_rate","failure_rate","mean_return","points","steps",
/// "episodes","train_seconds"}], "missing":[{"index","name","state","resumable","error"}]}.
nlohmann::ordered_json to_json(const Collection& collection);

/// One CSV row per run: index, name, the varying fields, then the numbers of to_json.
std::string collection_csv(const Collection& collection);

/// Markdown: the runs grouped by their varying fields other than seed (mean, min-max over seeds,
/// mean of the interval ends, training time), then the missing entries.
std::string collection_markdown(const Collection& collection);

struct CollectFiles {
  std::vector<std::string> files;    ///< results.md, results.csv, results.json under SWEEP
  std::vector<std::string> figures;  ///< SWEEP/<task>-curves.png (experiment/plot/plot.h)
};

/// Writes SWEEP/results.{md,csv,json} and, if `plots` and some run has finished, the curves.
/// @throws Error if a file cannot be written or gnuplot fails.
CollectFiles write_collection(const Sweep& sweep, const Collection& collection, bool plots);

}  // namespace dsrl::experiment
