// dsrl sweep plan|run|slurm|status|collect: many runs planned once (a grid over dsrl train's
// options) and run by a Slurm job array, GNU parallel or local threads (docs/CLUSTER.md).

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "command.h"
#include "dsrl/core/error.h"
#include "dsrl/experiment/sweep/sweep.h"
#include "dsrl/experiment/sweep/sweep_collect.h"
#include "dsrl/experiment/sweep/sweep_run.h"
#include "dsrl/experiment/sweep/sweep_slurm.h"

namespace dsrl::cli {
namespace {

namespace ex = experiment;

struct PlanFlags {
  std::string grid, out;
  bool replace = false, json = false;
};

void add_plan(CLI::App* sweep) {
  auto f = std::make_shared<PlanFlags>();
  CLI::App* cmd = sweep->add_subcommand(
      "plan", "Expand GRID.toml (dsrl train's options; a list varies a field) into a manifest");
  cmd->add_option("grid", f->grid, "The grid (TOML)")->required();
  cmd->add_option("--out", f->out, "The sweep directory (manifest.jsonl, runs/, ...)")->required();
  cmd->add_flag("--replace", f->replace,
                "Replace another plan in --out (its finished runs are kept and found by hash)");
  cmd->add_flag("--json", f->json, "Print {\"entries\", \"manifest\", \"names\"}");
  cmd->callback([f]() {
    const ex::Grid grid = ex::read_grid_file(f->grid);
    const ex::Sweep s = ex::plan_sweep(f->out, grid.configs, grid.evaluation, f->replace);
    if (f->json) {
      std::vector<std::string> names;
      for (const ex::SweepEntry& e : s.entries()) names.push_back(e.name);
      print_json({{"entries", s.size()},
                  {"manifest", s.manifest_path()},
                  {"varying", grid.varying},
                  {"names", names}});
      return;
    }
    fmt::print("planned {} runs in {} (varying: {})\n", s.size(), s.manifest_path(),
               grid.varying.empty() ? "nothing" : fmt::format("{}", fmt::join(grid.varying, ", ")));
  });
}

struct RunFlags {
  std::string dir;
  std::optional<std::size_t> index;
  bool from_env = false;
  std::size_t stride = 0;
  int jobs = 1;
  std::string locked;
  bool json = false;
};

void add_run(CLI::App* sweep) {
  auto f = std::make_shared<RunFlags>();
  CLI::App* cmd = sweep->add_subcommand(
      "run", "Run a sweep's entries (all of them, or one per Slurm array task); done ones are "
             "skipped, interrupted ones resume");
  cmd->add_option("sweep", f->dir, "The sweep directory")->required();
  auto* index = cmd->add_option_function<std::size_t>(
      "--index", [f](std::size_t i) { f->index = i; }, "Run entry I (0-based) only");
  auto* env = cmd->add_flag("--index-from-env", f->from_env,
                            "Entry SLURM_ARRAY_TASK_ID (+ DSRL_SWEEP_OFFSET)");
  index->excludes(env);
  cmd->add_option("--stride", f->stride, "With an index: entries I, I+N, I+2N, ...")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--jobs", f->jobs, "Worker threads")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--locked", f->locked,
                  "When another worker holds an entry: wait or skip (default: wait for an index, "
                  "skip otherwise)")
      ->check(CLI::IsMember({"wait", "skip"}));
  cmd->add_flag("--json", f->json, "Print one JSON object at the end");
  cmd->callback([f]() {
    const ex::Sweep s = ex::Sweep::open(f->dir);
    ex::SweepRunOptions o;
    o.index = f->from_env ? std::optional<std::size_t>(ex::index_from_environment()) : f->index;
    o.stride = f->stride;
    o.jobs = f->jobs;
    if (!f->locked.empty())
      o.locked = f->locked == "wait" ? ex::LockPolicy::wait : ex::LockPolicy::skip;
    o.progress = true;
    const ex::StopOnSignals signals;
    o.stop = signals.flag();
    const ex::SweepRunResult r = ex::run_sweep(s, o);
    if (f->json) {
      nlohmann::json j = {{"entries", r.outcomes.size()},
                          {"failed", r.failed},
                          {"stopped", r.stopped},
                          {"locked", r.locked},
                          {"outcomes", nlohmann::json::array()}};
      for (const ex::EntryOutcome& out : r.outcomes)
        j["outcomes"].push_back({{"index", out.index},
                                 {"name", out.name},
                                 {"action", ex::to_string(out.action)},
                                 {"error", out.error},
                                 {"seconds", out.seconds}});
      print_json(j);
    }
    if (r.stopped > 0)
      throw Error(fmt::format("sweep run: stopped by signal {}; {} entries keep their checkpoints "
                              "and resume when run again",
                              signals.signal(), r.stopped));
    if (r.failed > 0) {
      for (const ex::EntryOutcome& out : r.outcomes)
        if (out.action == ex::EntryAction::failed)
          throw Error(fmt::format("sweep run: {} of {} entries failed (first: entry {} {}: {})",
                                  r.failed, r.outcomes.size(), out.index, out.name, out.error));
    }
    if (!f->json)
      fmt::print("{} entries: done ({} left to other workers)\n", r.outcomes.size(), r.locked);
  });
}

void add_slurm(CLI::App* sweep) {
  auto dir = std::make_shared<std::string>();
  auto o = std::make_shared<ex::SlurmOptions>();
  auto json = std::make_shared<bool>(false);
  CLI::App* cmd = sweep->add_subcommand(
      "slurm", "Write an sbatch script that runs the sweep as a job array (and its submit script)");
  cmd->add_option("sweep", *dir, "The sweep directory")->required();
  cmd->add_option("--partition", o->partition, "Partition (default: the cluster's)");
  cmd->add_option("--time", o->time, "Time limit per task, e.g. 2:00:00");
  cmd->add_option("--cpus-per-task", o->cpus_per_task, "CPUs per task")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option_function<int>(
      "--max-parallel", [o](int k) { o->max_parallel = k; }, "At most K tasks at once (%K)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--entries-per-task", o->entries_per_task,
                  "Entries each task runs one after another (fewer, longer tasks)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option_function<int>(
         "--max-array-size", [o](int m) { o->max_array_size = m; },
         "The cluster's MaxArraySize (default: from scontrol show config, else 1001)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--account", o->account, "Account to charge");
  cmd->add_option("--qos", o->qos, "Quality of service");
  cmd->add_option("--mem", o->mem, "Memory per task, e.g. 2G");
  cmd->add_option("--job-name", o->job_name, "Job name")->capture_default_str();
  cmd->add_option("--sbatch", o->extra, "Another #SBATCH option, as written after #SBATCH");
  cmd->add_option("--dsrl", o->dsrl_binary, "The dsrl binary the tasks run (default: this one)");
  cmd->add_flag("--json", *json, "Print one JSON object");
  cmd->callback([dir, o, json]() {
    const ex::Sweep s = ex::Sweep::open(*dir);
    const ex::SlurmScript r = ex::write_slurm_script(s, *o);
    if (*json) {
      print_json({{"script", r.script},
                  {"submit", r.submit},
                  {"tasks", r.tasks},
                  {"chunks", r.chunks},
                  {"stride", r.stride},
                  {"max_array_size", r.max_array_size},
                  {"max_array_size_from", r.max_array_size_from}});
      return;
    }
    fmt::print("wrote {} ({} array tasks in {} chunk(s); MaxArraySize {} from {})\nsubmit with: "
               "bash {}\n",
               r.script, r.tasks, r.chunks, r.max_array_size, r.max_array_size_from, r.submit);
  });
}

void add_status(CLI::App* sweep) {
  auto dir = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  CLI::App* cmd = sweep->add_subcommand(
      "status", "How many entries are done, running, failed (with their last error) and pending");
  cmd->add_option("sweep", *dir, "The sweep directory")->required();
  cmd->add_flag("--json", *json, "Print one JSON object");
  cmd->callback([dir, json]() {
    const ex::Sweep s = ex::Sweep::open(*dir);
    const ex::SweepStatus st = ex::sweep_status(s);
    if (*json) {
      print_json(ex::to_json(st));
      return;
    }
    fmt::print("{} entries: {} done, {} running, {} failed, {} pending", st.entries.size(), st.done,
               st.running, st.failed, st.pending);
    if (st.resumable > 0) fmt::print(" ({} with a checkpoint to resume from)", st.resumable);
    fmt::print("\n");
    for (const ex::EntryStatus& e : st.entries)
      if (e.state == ex::EntryState::failed)
        fmt::print("failed: entry {} {}: {}\n", e.index, e.name, e.error);
    if (!st.unplanned.empty())
      fmt::print("{} run directories in {}/runs belong to no entry (an earlier plan's; kept)\n",
                 st.unplanned.size(), s.dir());
  });
}

struct CollectFlags {
  std::string dir;
  bool json = false, no_plot = false;
};

void add_collect(CLI::App* sweep) {
  auto f = std::make_shared<CollectFlags>();
  CLI::App* cmd = sweep->add_subcommand(
      "collect", "Tables, CSV, JSON and curves of the finished entries; the missing ones listed");
  cmd->add_option("sweep", f->dir, "The sweep directory")->required();
  cmd->add_flag("--json", f->json, "Print {\"runs\": [...], \"missing\": [...]}");
  cmd->add_flag("--no-plot", f->no_plot, "Skip the figures");
  cmd->callback([f]() {
    const ex::Sweep s = ex::Sweep::open(f->dir);
    const ex::Collection c = ex::collect_sweep(s);
    const ex::CollectFiles files = ex::write_collection(s, c, !f->no_plot);
    if (f->json) {
      print_json(ex::to_json(c));
      return;
    }
    fmt::print("{}", ex::collection_markdown(c));
    fmt::print("wrote {}\n", fmt::join(files.files, ", "));
    for (const std::string& figure : files.figures) fmt::print("wrote {}\n", figure);
  });
}

void add_commands(CLI::App& app) {
  CLI::App* sweep = app.add_subcommand(
      "sweep", "Sweeps of many runs on Slurm, GNU parallel or locally (docs/CLUSTER.md)");
  sweep->require_subcommand(1);
  add_plan(sweep);
  add_run(sweep);
  add_slurm(sweep);
  add_status(sweep);
  add_collect(sweep);
}

}  // namespace
}  // namespace dsrl::cli

DSRL_REGISTER_COMMANDS(57, dsrl::cli::add_commands)
