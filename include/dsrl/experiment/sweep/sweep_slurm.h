#pragma once
// A sweep (sweep.h) as a Slurm job array: SWEEP/slurm/sweep.sbatch runs `dsrl sweep run SWEEP
// --index-from-env` in each array task (one thread, --requeue so that a pre-empted or requeued task
// resumes from its checkpoint), and SWEEP/slurm/submit.sh submits it in chunks of at most
// MaxArraySize tasks (task ids 0..MaxArraySize-1, each chunk's first entry in DSRL_SWEEP_OFFSET),
// each chunk throttled to --max-parallel tasks at once and, when throttled, started after the
// previous chunk so that the throttle holds for the whole sweep.

#include <optional>
#include <string>
#include <vector>

#include "dsrl/experiment/sweep/sweep.h"

namespace dsrl::experiment {

struct SlurmOptions {
  std::string partition;  ///< empty: the cluster's default
  std::string time;       ///< Slurm's time limit format (e.g. 2:00:00); empty: the partition's
  std::string account, qos, mem;
  int cpus_per_task = 1;
  std::optional<int> max_parallel;  ///< the %K throttle
  int entries_per_task = 1;  ///< > 1: fewer tasks, each running entries i, i + tasks, ...
  /// The cluster's MaxArraySize; none: asked from `scontrol show config`, else 1001 (Slurm's
  /// default).
  std::optional<int> max_array_size;
  std::string job_name = "dsrl-sweep";
  std::vector<std::string> extra;  ///< more #SBATCH options, as written after "#SBATCH "
  /// The dsrl binary the tasks run; empty: this program (/proc/self/exe).
  std::string dsrl_binary;
};

struct SlurmScript {
  std::string script;  ///< SWEEP/slurm/sweep.sbatch
  std::string submit;  ///< SWEEP/slurm/submit.sh
  std::size_t tasks = 0;
  std::size_t chunks = 0;
  int max_array_size = 0;
  std::string max_array_size_from;  ///< "option", "scontrol" or "default"
  std::size_t stride = 0;           ///< --stride of each task (0: one entry per task)
};

/// MaxArraySize from `scontrol show config`, if scontrol runs and says it.
std::optional<int> query_max_array_size();

/// Writes the two files. @throws InvalidArgument naming the option if a value is malformed (or
/// holds a line break); Error if the files cannot be written.
SlurmScript write_slurm_script(const Sweep& sweep, const SlurmOptions& options);

}  // namespace dsrl::experiment
