#include "dsrl/experiment/sweep/sweep_run.h"

#include <fmt/chrono.h>
#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <thread>

#include "dsrl/core/error.h"
#include "dsrl/core/output_directory.h"
#include "dsrl/experiment/sweep/jobs.h"
#include "dsrl/run/agents.h"
#include "dsrl/run/directory.h"
#include "dsrl/run/loaded_run.h"
#include "dsrl/run/train.h"
#include "sweep_internal.h"

namespace dsrl::experiment {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

bool stop_requested(const std::atomic<bool>* stop) { return stop != nullptr && stop->load(); }

// How long a worker that does not wait tries for an entry's lock: `dsrl sweep status` probes locks
// for an instant, and a worker must not take that for another worker.
constexpr std::chrono::seconds kLockPatience{1};

// Stops training when a stop is requested.
class StopCallback final : public agent::Callback {
 public:
  explicit StopCallback(const std::atomic<bool>* stop) : stop_(stop) {}
  bool on_step(agent::Learner& /*learner*/) override { return !stop_requested(stop_); }

 private:
  const std::atomic<bool>* stop_;
};

void append_error(const Sweep& sweep, std::size_t index, const std::string& message) {
  std::error_code ec;
  fs::create_directories(sweep.run_dir(index), ec);
  char host[256] = "?";
  ::gethostname(host, sizeof host - 1);
  const auto now = std::chrono::system_clock::now();
  std::ofstream out(sweep.error_path(index), std::ios::app);
  out << fmt::format("{:%Y-%m-%dT%H:%M:%SZ} {} pid {}: {}\n",
                     std::chrono::floor<std::chrono::seconds>(now), host, ::getpid(), message);
}

eval::EvaluationConfig evaluation_config(const SweepEvaluation& e) {
  eval::EvaluationConfig c;
  c.points = e.points;
  c.seed = e.seed;
  c.interval = e.interval;
  return c;
}

// A worker killed between writing the final checkpoint and the policy beside it leaves an older
// policy; the checkpoint has the final learner, so the policy is written again from it.
void ensure_final_policy(const SweepEntry& entry, const run::RunDirectory& dir) {
  const run::AgentDescriptor& agent = run::agent_descriptor(entry.config.agent);
  if (dir.has_policy()) {
    const run::PolicyHeader h = dir.read_policy_header();
    if (agent.progress(h.steps, h.episodes) == agent.budget(entry.config)) return;
  }
  const run::RunTask task = dir.read_task(entry.config);
  const env::Env env(task.task, run::env_config(entry.config));
  auto learner = run::make_learner(entry.config, env);
  dir.read_checkpoint(entry.config, *learner);
  dir.write_policy(entry.config, *learner);
}

EntryOutcome work_on(const Sweep& sweep, std::size_t index, const EntryRunOptions& options) {
  const SweepEntry& entry = sweep.entry(index);
  EntryOutcome out;
  out.index = index;
  out.name = entry.name;
  const DoneCheck done = check_done(sweep, index);
  if (!done.mismatch.empty()) throw Error(done.mismatch);
  const std::string path = sweep.run_dir(index);
  const run::RunDirectory dir(path);
  if (done.done) {
    out.action = EntryAction::skipped;
    out.ds_rate = dir.read_eval().value("ds_rate", 0.0);
    return out;
  }
  if (stop_requested(options.stop)) {
    out.action = EntryAction::stopped;
    return out;
  }
  if (done.evaluated_elsewise) {
    out.action = EntryAction::evaluated;
  } else {
    const bool resume = dir.has_checkpoint();
    // Without a checkpoint nothing of the run is kept; a partial directory is started over.
    if (!resume) fs::remove_all(path);
    StopCallback stop(options.stop);
    run::TrainOptions train;
    train.resume = resume;
    train.progress_line = 0;
    train.callback = &stop;
    const run::TrainSummary summary = run::train(entry.config, dir, train);
    if (summary.stopped) {
      out.action = EntryAction::stopped;
      out.error = fmt::format("stopped at {} {}s; resumes from its last checkpoint",
                              summary.unit == "step" ? summary.steps : summary.episodes,
                              summary.unit);
      return out;
    }
    ensure_final_policy(entry, dir);
    out.action = resume ? EntryAction::resumed : EntryAction::trained;
  }
  const run::RunEvaluation e = run::evaluate_run(path, evaluation_config(entry.evaluation));
  out.ds_rate = e.result.ds_rate;
  std::error_code ec;
  fs::remove(sweep.error_path(index), ec);
  return out;
}

std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};
std::atomic<bool> g_installed{false};
struct sigaction g_previous[3];
constexpr int kSignals[3] = {SIGTERM, SIGINT, SIGUSR1};

extern "C" void on_stop_signal(int signal) {
  g_signal.store(signal);
  g_stop.store(true);
}

}  // namespace

const char* to_string(EntryAction action) {
  switch (action) {
    case EntryAction::skipped: return "done already";
    case EntryAction::locked: return "left to the worker that holds its lock";
    case EntryAction::trained: return "trained";
    case EntryAction::resumed: return "resumed from its checkpoint";
    case EntryAction::evaluated: return "evaluated again";
    case EntryAction::stopped: return "stopped";
    case EntryAction::failed: return "failed";
  }
  return "?";
}

EntryOutcome run_entry(const Sweep& sweep, std::size_t index, const EntryRunOptions& options) {
  const SweepEntry& entry = sweep.entry(index);
  const auto t0 = Clock::now();
  EntryOutcome out;
  out.index = index;
  out.name = entry.name;
  try {
    const std::string lock_path = sweep.lock_path(index);
    std::error_code ec;
    fs::create_directories(fs::path(lock_path).parent_path(), ec);
    const std::optional<FileLock> lock =
        options.locked == LockPolicy::wait
            ? FileLock::acquire(lock_path, [&] { return stop_requested(options.stop); })
            : FileLock::try_acquire(lock_path, kLockPatience);
    const bool ours = lock.has_value();
    if (!ours) {
      out.action = options.locked == LockPolicy::wait ? EntryAction::stopped : EntryAction::locked;
    } else {
      try {
        out = work_on(sweep, index, options);
      } catch (const std::exception& e) {
        out.action = EntryAction::failed;
        out.error = e.what();
        append_error(sweep, index, out.error);
      }
    }
  } catch (const std::exception& e) {
    out.action = EntryAction::failed;
    out.error = e.what();
    append_error(sweep, index, out.error);
  }
  out.seconds = seconds_since(t0);
  return out;
}

std::vector<std::size_t> selected_entries(const Sweep& sweep, const SweepRunOptions& o) {
  std::vector<std::size_t> out;
  if (!o.index) {
    require(o.stride == 0, "sweep run: --stride needs --index or --index-from-env");
    for (std::size_t i = 0; i < sweep.size(); ++i) out.push_back(i);
    return out;
  }
  require(*o.index < sweep.size(),
          "sweep run: index {} is past the end of the manifest ({} entries: 0..{})", *o.index,
          sweep.size(), sweep.size() - 1);
  if (o.stride == 0) return {*o.index};
  for (std::size_t i = *o.index; i < sweep.size(); i += o.stride) out.push_back(i);
  return out;
}

SweepRunResult run_sweep(const Sweep& sweep, const SweepRunOptions& o) {
  require(o.jobs >= 1, "sweep run: --jobs must be >= 1 (got {})", o.jobs);
  const std::vector<std::size_t> chosen = selected_entries(sweep, o);
  EntryRunOptions entry_options;
  entry_options.locked = o.locked.value_or(o.index ? LockPolicy::wait : LockPolicy::skip);
  entry_options.stop = o.stop;
  SweepRunResult result;
  result.outcomes.resize(chosen.size());
  std::vector<Job> jobs;
  for (std::size_t k = 0; k < chosen.size(); ++k) {
    jobs.push_back([&, k]() {
      EntryOutcome& out = result.outcomes[k];
      out = run_entry(sweep, chosen[k], entry_options);
      std::string line = fmt::format("entry {} {}: {}", out.index, out.name, to_string(out.action));
      if (out.action == EntryAction::failed || out.action == EntryAction::stopped) {
        if (!out.error.empty()) line += ": " + out.error;
      } else if (out.action != EntryAction::locked) {
        line += fmt::format(", ds {:.3f}", out.ds_rate);
      }
      return line + fmt::format(" ({:.0f} s)", out.seconds);
    });
  }
  run_jobs(jobs, o.jobs, o.progress);
  for (const EntryOutcome& out : result.outcomes) {
    if (out.action == EntryAction::failed) ++result.failed;
    if (out.action == EntryAction::stopped) ++result.stopped;
    if (out.action == EntryAction::locked) ++result.locked;
  }
  return result;
}

std::size_t index_from_environment() {
  auto read = [](const char* name, bool needed) -> std::size_t {
    const char* text = std::getenv(name);
    if (text == nullptr || *text == '\0') {
      require(!needed, "sweep run: --index-from-env: {} is not set (not a Slurm array task?)",
              name);
      return 0;
    }
    std::size_t value = 0;
    const char* end = text + std::strlen(text);
    const auto [ptr, ec] = std::from_chars(text, end, value);
    require(ec == std::errc() && ptr == end, "sweep run: {} = '{}' is not a whole number >= 0",
            name, text);
    return value;
  };
  return read("SLURM_ARRAY_TASK_ID", true) + read("DSRL_SWEEP_OFFSET", false);
}

StopOnSignals::StopOnSignals() {
  DSRL_ASSERT(!g_installed.exchange(true));
  g_stop.store(false);
  g_signal.store(0);
  for (int i = 0; i < 3; ++i) {
    struct sigaction action {};
    action.sa_handler = on_stop_signal;
    sigemptyset(&action.sa_mask);
    // No SA_RESTART: a blocking call returns EINTR and its loop sees the flag. A second ^C ends
    // the process as usual.
    action.sa_flags = kSignals[i] == SIGINT ? SA_RESETHAND : 0;
    sigaction(kSignals[i], &action, &g_previous[i]);
  }
}

StopOnSignals::~StopOnSignals() {
  for (int i = 0; i < 3; ++i) sigaction(kSignals[i], &g_previous[i], nullptr);
  g_installed.store(false);
}

const std::atomic<bool>* StopOnSignals::flag() const { return &g_stop; }
int StopOnSignals::signal() const { return g_signal.load(); }

}  // namespace dsrl::experiment
