// dsrl compare: Table I's comparison (rewards x deadlines, seeds, intervals, P*, curves) on any
// task, built on the machinery of dsrl reproduce (a sweep planned into --out, run and collected).

#include <fmt/format.h>

#include <cmath>
#include <iostream>
#include <memory>
#include <sstream>
#include <vector>

#include "command.h"
#include "dsrl/core/archive.h"
#include "dsrl/core/error.h"
#include "dsrl/experiment/paper/reproduce.h"
#include "dsrl/run/config.h"
#include "dsrl/task/registry.h"

namespace dsrl::cli {
namespace {

struct CompareOptions {
  std::string task, out, budget = "quick", deadlines, rewards = "ds,stl,distance", obs, stl_variant,
      guide = run::RunConfig{}.guide;
  int seeds = 3, jobs = 1, optimal_points = 0;
  std::uint64_t seed = 0;
  std::int64_t steps = 0;
  bool no_plot = false, json = false, plan_only = false, overwrite = false;
};

void run_compare(const CompareOptions& c) {
  const std::vector<int> deadlines = c.deadlines.empty()
                                         ? std::vector<int>{task::load_task(c.task).deadline()}
                                         : experiment::parse_deadline_list(c.deadlines);
  experiment::ReproduceOptions o;
  o.table = 0;
  o.cells = experiment::comparison_cells(c.task, deadlines, split_names(c.rewards),
                                         c.obs.empty() ? std::nullopt : std::optional(c.obs));
  o.budget = experiment::budget_by_name(c.budget);
  o.out = c.out;
  o.seeds = c.seeds;
  o.jobs = c.jobs;
  o.seed = c.seed;
  if (c.steps > 0) o.steps = c.steps;
  if (c.optimal_points > 0) o.optimal_points = c.optimal_points;
  if (!c.stl_variant.empty()) o.stl_variant = c.stl_variant;
  o.guide = c.guide;
  o.plot = !c.no_plot;
  o.progress = !c.json;
  o.plan_only = c.plan_only;
  o.overwrite = c.overwrite;
  const std::string setup = experiment::describe_setup(o);
  if (!c.json) fmt::print("compare: {}\n", setup);
  const experiment::ReproduceResult r = experiment::reproduce_table(o);
  if (c.plan_only) {
    fmt::print("planned the comparison's runs in {}; run them (dsrl sweep run|slurm {}), then run "
               "this command again without --plan-only\n",
               experiment::table_files(o).manifest, c.out);
    return;
  }
  if (c.json) {
    nlohmann::json j = experiment::to_json(r, o);
    j["out"] = c.out;
    j["setup"] = setup;
    print_json(j);
    return;
  }
  const experiment::TableFiles files = experiment::table_files(o);
  std::cout << read_text_file(files.markdown);
  fmt::print("wrote {}, {}, {}\n", files.markdown, files.csv, files.json);
}

void add_compare(CLI::App& app) {
  auto c = std::make_shared<CompareOptions>();
  CLI::App* cmd = app.add_subcommand(
      "compare", "Table I's comparison of rewards over deadlines and seeds, with P*, on any task");
  cmd->add_option("--task", c->task, "Built-in task name or .toml task file")->required();
  cmd->add_option("--out", c->out, "Output directory (runs/, compare.md/.csv/.json, figures)")
      ->required();
  cmd->add_option("--deadlines", c->deadlines, "Deadlines, e.g. 10,20,30 (default: the task's)");
  cmd->add_option("--rewards", c->rewards, "Rewards to compare")->capture_default_str();
  cmd->add_option("--stl-variant", c->stl_variant,
                  "The stl cells' reading of the dense STL reward: prefix (default), predicate, "
                  "prefix-normalized, predicate-normalized");
  cmd->add_option("--seeds", c->seeds, "Training seeds per cell")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--guide", c->guide,
                  "auto (as dsrl train: SAC taught by witnesses, unguided where none is found), "
                  "witnesses or none (the paper's method, as dsrl reproduce)")
      ->capture_default_str()
      ->check(CLI::IsMember(std::vector<std::string>(std::begin(run::kGuideNames),
                                                     std::end(run::kGuideNames))));
  cmd->add_option("--budget", c->budget, "quick or paper (docs/TRAINING.md)")->capture_default_str();
  cmd->add_option("--jobs", c->jobs, "Runs in parallel (threads)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--seed", c->seed, "First training seed")->capture_default_str();
  cmd->add_option("--obs", c->obs,
                  "Observation for every reward (default: train's, rmdp-compact, for ds; plain for "
                  "the others)");
  cmd->add_option("--optimal-points", c->optimal_points,
                  "States P* is bracketed on (default: the runs' evaluation states, capped by the "
                  "budget for nonlinear plants: 300 of 1000 under quick); printed first")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--steps", c->steps, "Training steps per run (overrides the budget)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--no-plot", c->no_plot, "Skip the figures");
  cmd->add_flag("--plan-only", c->plan_only, "Only plan the runs (for dsrl sweep run or slurm)");
  cmd->add_flag("--json", c->json, "Print one JSON object (rows, optimal)");
  cmd->add_flag("--overwrite", c->overwrite,
                "Replace --out as a whole (without it, an earlier comparison there is reused)");
  cmd->callback([c] { run_compare(*c); });
}

}  // namespace
}  // namespace dsrl::cli

DSRL_REGISTER_COMMANDS(57, dsrl::cli::add_compare)
