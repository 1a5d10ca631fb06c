#pragma once
// Running a sweep's entries (sweep.h): one worker process per Slurm array task or GNU parallel job,
// or several worker threads in one process. A worker takes an entry's lock (flock on
// locks/NAME.lock) for as long as it works on it, so two workers never train the same run; under
// the lock it skips a done entry, resumes an interrupted one from its checkpoint (run::train with
// resume), trains a new one, and evaluates it (eval.json, written atomically, is what marks it
// done). A failure is written to the run's error.txt and does not stop the other entries. A stop
// request (SIGTERM from scancel, pre-emption or a requeue, with StopOnSignals) ends training at the
// next step; what is on disk is the last checkpoint, and the next worker resumes from it.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "dsrl/experiment/sweep/sweep.h"

namespace dsrl::experiment {

/// What a worker does when another worker holds an entry's lock.
enum class LockPolicy {
  wait,  ///< block until it is released, then carry on (the entry is then usually done)
  skip,  ///< leave the entry to the other worker
};

struct EntryRunOptions {
  LockPolicy locked = LockPolicy::wait;
  /// Polled at every training step and between entries; true stops (may be null).
  const std::atomic<bool>* stop = nullptr;
};

enum class EntryAction {
  skipped,    ///< already done
  locked,     ///< another worker holds it (LockPolicy::skip)
  trained,    ///< trained from the start and evaluated
  resumed,    ///< resumed from its checkpoint and evaluated
  evaluated,  ///< trained already; evaluated again with the sweep's settings
  stopped,    ///< a stop request ended training; its checkpoint is kept
  failed,
};
const char* to_string(EntryAction action);

struct EntryOutcome {
  std::size_t index = 0;
  std::string name;
  EntryAction action = EntryAction::failed;
  std::string error;     ///< failed: one line
  double ds_rate = 0.0;  ///< when done
  double seconds = 0.0;  ///< this worker's time on it
};

/// Works on entry `index` as above. Never throws for the entry's own failures (they are in the
/// outcome and in error.txt). @throws InvalidArgument if index is past the end.
EntryOutcome run_entry(const Sweep& sweep, std::size_t index, const EntryRunOptions& options = {});

struct SweepRunOptions {
  /// The first entry to run; none: every entry.
  std::optional<std::size_t> index;
  /// With index: entries index, index + stride, ... (0: index alone).
  std::size_t stride = 0;
  int jobs = 1;  ///< worker threads
  /// Default: wait when entries are chosen by index (this worker owns them), skip otherwise.
  std::optional<LockPolicy> locked;
  bool progress = true;  ///< one line on stderr per entry
  const std::atomic<bool>* stop = nullptr;
};

struct SweepRunResult {
  std::vector<EntryOutcome> outcomes;  ///< in entry order
  std::size_t failed = 0, stopped = 0, locked = 0;
};

/// The entries the options select, in order.
/// @throws InvalidArgument if the index is past the end or stride is given without an index.
std::vector<std::size_t> selected_entries(const Sweep& sweep, const SweepRunOptions& options);

/// Runs the selected entries, `jobs` at a time.
/// @throws InvalidArgument on bad options (before any entry starts).
SweepRunResult run_sweep(const Sweep& sweep, const SweepRunOptions& options);

/// The entry index of a Slurm array task: SLURM_ARRAY_TASK_ID plus DSRL_SWEEP_OFFSET (set by the
/// generated submit script for the chunks of an array larger than MaxArraySize; default 0). The
/// task id is taken as it is, so `sbatch --array=3,7` runs entries 3 and 7.
/// @throws InvalidArgument naming the variable if it is not set or not a whole number >= 0.
std::size_t index_from_environment();

/// While alive, SIGTERM, SIGINT and SIGUSR1 set flag() instead of ending the process (a second
/// SIGINT ends it as usual). One at a time.
class StopOnSignals {
 public:
  StopOnSignals();
  ~StopOnSignals();
  StopOnSignals(const StopOnSignals&) = delete;
  StopOnSignals& operator=(const StopOnSignals&) = delete;
  const std::atomic<bool>* flag() const;
  /// The signal that set the flag (0 if none).
  int signal() const;
};

}  // namespace dsrl::experiment
