#pragma once
// A run directory: what `dsrl train` writes and every later command reads. This class is the only
// place that names its files:
//   config.toml      the resolved RunConfig (what `dsrl train --config` takes back)
//   task.toml        the task as it was at training time, fully resolved (the run stands alone)
//   progress.csv     the progress log (progress.h)
//   checkpoint.dsrl  the learner's whole state, to resume (written atomically)
//   policy.dsrl      the deterministic policy, small, for evaluation and export
//   eval.json        the latest evaluation (run/loaded_run.h)
//   dsrl.lock        held (flock) by the process that trains the run (core/output_directory.h)
// Every file is written whole to a temporary and renamed, so a reader never sees half of one.
// Every reader checks what it reads and throws an error naming the file and the field, so a run
// written by another dsrl version or edited by hand gives one line, not a crash.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "dsrl/agent/learner.h"
#include "dsrl/run/config.h"
#include "dsrl/task/task.h"

namespace dsrl::run {

/// Format versions of the binary files. Policy files of version 2 hold no input map; they are
/// read with the one of the run's own task (open_run).
inline constexpr std::uint32_t kCheckpointVersion = 2;
inline constexpr std::uint32_t kPolicyVersion = 3;
inline constexpr std::uint32_t kOldestPolicyVersion = 2;

/// How the policy's state inputs are made (env::Env's observation): the state indices observed as
/// (cos, sin), whether the other entries are scaled, and the box they are scaled by — the task's
/// at training time, kept so that the policy is the same function on any task.
struct PolicyInputMap {
  std::vector<int> angles;
  bool scale = true;
  Box box;

  /// The map of an environment: its task's features and env.observation_scale().
  static PolicyInputMap of(const env::Env& env);
};

/// What a run's policy file says about itself besides the policy.
struct PolicyHeader {
  std::string config_hash;  ///< result_hash() of the config it was trained with
  std::int64_t steps = 0;
  std::int64_t episodes = 0;
  /// None in files older than version 3.
  std::optional<PolicyInputMap> inputs;
};

/// The task a run uses, and what the caller should tell the user about it.
struct RunTask {
  task::Task task;
  /// One-line notes: "task file X has changed since training; using the run's copy", "--task
  /// overrides the run's task".
  std::vector<std::string> notes;
};

class RunDirectory {
 public:
  explicit RunDirectory(std::string path);

  const std::string& path() const { return path_; }
  std::string config_path() const;
  std::string task_path() const;
  std::string progress_path() const;
  std::string checkpoint_path() const;
  std::string policy_path() const;
  std::string eval_path() const;
  std::string lock_path() const;

  bool has_config() const;
  bool has_checkpoint() const;
  bool has_policy() const;
  bool has_eval() const;
  /// True if any of the run's files is there (what `dsrl train` refuses to write over).
  bool holds_run() const;

  /// Creates the directory (and parents). @throws Error if that fails.
  void create() const;

  void write_config(const RunConfig& config) const;
  /// @throws Error if there is no config.toml; as from_toml if it is malformed.
  RunConfig read_config() const;

  /// Saves the task the run trains on.
  void write_task(const task::Task& task) const;
  /// The run's task: a built-in task by its name (the copy is only compared), a task file by the
  /// run's copy, or `override_task` if given (a built-in name or a file). Notes say when the copy
  /// and the original differ and when the override is used.
  /// @throws Error if the copy is missing for a task file; as task::load_task otherwise.
  RunTask read_task(const RunConfig& config, const std::optional<std::string>& override_task = {}) const;

  /// checkpoint.dsrl: the config, `run_state` (the trainer's own counters) and the learner.
  void write_checkpoint(const RunConfig& config, const ArchiveWriter& run_state,
                        const agent::Learner& learner) const;
  /// Restores the learner from checkpoint.dsrl and returns the run state's bytes.
  /// @throws Error if it is missing or belongs to a run whose result fields differ from `config`
  /// (naming them); ParseError if it is corrupt or of another format version.
  std::string read_checkpoint(const RunConfig& config, agent::Learner& learner) const;

  /// policy.dsrl: the header (PolicyInputMap::of the learner's environment) and the policy.
  void write_policy(const RunConfig& config, const agent::Learner& learner) const;
  PolicyHeader read_policy_header() const;
  /// @throws Error if there is no policy.dsrl; ParseError if it is malformed.
  agent::PolicyModel read_policy(PolicyHeader* header = nullptr) const;

  void write_eval(const nlohmann::json& record) const;
  /// @throws Error if missing; ParseError if it is not JSON.
  nlohmann::json read_eval() const;

 private:
  std::string file(const char* name) const;
  std::string path_;
};

}  // namespace dsrl::run
