#pragma once
// Independent jobs (training runs, P* brackets) run by a few worker threads.

#include <functional>
#include <string>
#include <vector>

namespace dsrl::experiment {

/// A job does its work and returns one line saying what it did.
using Job = std::function<std::string()>;

/// Runs every job, `workers` at a time (the calling thread is one of them), in order of the list.
/// If `progress`, prints "[done/total seconds] line" on stderr as each finishes. After a job
/// throws, no new job starts; the first exception is rethrown once the running ones end.
/// @throws InvalidArgument if workers < 1.
void run_jobs(const std::vector<Job>& jobs, int workers, bool progress);

}  // namespace dsrl::experiment
