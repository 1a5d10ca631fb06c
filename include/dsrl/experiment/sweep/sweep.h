#pragma once
// A sweep: many independent training runs, planned once and run by whatever runs processes (a
// Slurm job array, GNU parallel on a few machines, local threads). A sweep is a directory:
//
//   manifest.jsonl   one entry per line: {"name", "config", "evaluation"}; `config` is a complete,
//                    resolved run configuration (the keys are dsrl train's option names), `name` is
//                    its identity hash (run::identity_hash), `evaluation` how the finished run is
//                    evaluated. Entry i is line i + 1 (0-based indices).
//   runs/NAME/       the entry's run directory (run/directory.h), plus error.txt when it failed
//   locks/NAME.lock  held (flock) by the worker that trains the entry
//   logs/            what a Slurm array's tasks print
//
// An entry is done when its run directory's eval.json was written for its hash, its budget and
// its evaluation; nothing else marks progress, so any worker may pick up any entry, an interrupted
// one resumes from its checkpoint, and a finished one is never trained again.
//
// A grid (GRID.toml) is the usual way to plan: its keys are the option names of dsrl train; a
// scalar fixes a field, a list varies it (`reward = ["ds", "stl"]`), and the runs are the product
// of the lists, in the order the fields appear in config.toml with the last varying field changing
// fastest. For a field that is itself a list (hidden, feature-weights), a list of lists varies it.
// An optional [evaluation] table sets how each finished run is evaluated (points, seed, interval;
// the defaults of dsrl eval).

#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dsrl/eval/interval.h"
#include "dsrl/run/config.h"

namespace dsrl::experiment {

/// How the finished run of an entry is evaluated (what its eval.json is computed with).
struct SweepEvaluation {
  int points = 1000;
  std::uint64_t seed = 0;
  eval::IntervalMethod interval = eval::IntervalMethod::wilson;
};

struct SweepEntry {
  std::string name;       ///< identity_hash(config)
  run::RunConfig config;  ///< resolved
  SweepEvaluation evaluation;
};

/// What a grid expands to.
struct Grid {
  std::vector<run::RunConfig> configs;  ///< not yet resolved
  SweepEvaluation evaluation;
  std::vector<std::string> varying;  ///< the fields given as lists, in field order
};

/// Expands grid TOML text; `source` names it in messages.
/// @throws ParseError on TOML syntax errors; InvalidArgument naming the key for an unknown field,
/// a value of the wrong type, an empty list or an empty grid.
Grid expand_grid(std::string_view text, std::string_view source);
/// The same from a file. @throws Error if it cannot be read.
Grid read_grid_file(const std::string& path);

/// A planned sweep directory.
class Sweep;
Sweep plan_sweep(const std::string& dir, const std::vector<run::RunConfig>& configs,
                 const SweepEvaluation& evaluation, bool replace);

class Sweep {
 public:
  /// Reads and checks SWEEP/manifest.jsonl.
  /// @throws Error if there is none; ParseError naming the line if a line is malformed;
  /// Error naming the line if an entry's name is not its config's hash (edited after planning).
  static Sweep open(const std::string& dir);

  const std::string& dir() const { return dir_; }
  const std::vector<SweepEntry>& entries() const { return entries_; }
  std::size_t size() const { return entries_.size(); }
  /// @throws InvalidArgument if index is past the end (naming the manifest's size).
  const SweepEntry& entry(std::size_t index) const;

  std::string manifest_path() const;
  std::string runs_dir() const;
  std::string run_dir(std::size_t index) const;
  std::string lock_path(std::size_t index) const;
  std::string error_path(std::size_t index) const;  ///< runs/NAME/error.txt
  std::string logs_dir() const;

 private:
  friend Sweep plan_sweep(const std::string&, const std::vector<run::RunConfig>&,
                          const SweepEvaluation&, bool);
  Sweep(std::string dir, std::vector<SweepEntry> entries);
  std::string dir_;
  std::vector<SweepEntry> entries_;
};

/// Resolves every config against its task and writes SWEEP/manifest.jsonl (creating runs/, locks/
/// and logs/). A task file is named by its absolute path, so that workers started elsewhere find
/// it. If SWEEP already holds the same plan, nothing is written; if it holds another, `replace`
/// rewrites the manifest (finished runs are kept: entries find them again by their hash).
/// @throws InvalidArgument if configs is empty, a config is invalid (naming the entry and field)
/// or two configs are the same run; Error if SWEEP holds another plan and !replace, or holds files
/// but no plan (a run directory, say).
Sweep plan_sweep(const std::string& dir, const std::vector<run::RunConfig>& configs,
                 const SweepEvaluation& evaluation, bool replace = false);

/// A config as a JSON object of the fields config.toml holds, in its order.
nlohmann::ordered_json config_to_json(const run::RunConfig& config);
/// The inverse. @throws InvalidArgument naming `source` and the key if a value does not fit.
run::RunConfig config_from_json(const nlohmann::json& object, std::string_view source);

enum class EntryState { done, running, failed, pending };
const char* to_string(EntryState state);

struct EntryStatus {
  std::size_t index = 0;
  std::string name;
  EntryState state = EntryState::pending;
  bool resumable = false;  ///< pending or failed with a checkpoint to resume from
  std::string error;       ///< failed: the last error line
};

/// Whether entry `index` is done, and if not why (a mismatch names the file and the hashes).
/// A run directory whose config.toml or eval.json belongs to another configuration is reported in
/// `mismatch` (an entry edited after its run finished): it is neither done nor to be touched.
struct DoneCheck {
  bool done = false;
  bool evaluated_elsewise = false;  ///< trained to the end, eval.json of other evaluation settings
  std::string mismatch;
};
DoneCheck check_done(const Sweep& sweep, std::size_t index);

/// The state of one entry (a lock probe tells running entries; it never blocks).
EntryStatus entry_status(const Sweep& sweep, std::size_t index);

struct SweepStatus {
  std::size_t done = 0, running = 0, failed = 0, pending = 0;
  std::size_t resumable = 0;  ///< of the pending and failed ones
  std::vector<EntryStatus> entries;
  /// Directories in runs/ that no entry names (left by an earlier plan; never removed).
  std::vector<std::string> unplanned;
};
SweepStatus sweep_status(const Sweep& sweep);
nlohmann::json to_json(const SweepStatus& status);

}  // namespace dsrl::experiment
