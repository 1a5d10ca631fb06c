#include "dsrl/experiment/paper/reproduce.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "dsrl/core/error.h"
#include "dsrl/core/output_directory.h"
#include "dsrl/core/text.h"
#include "dsrl/reward/reward.h"
#include "dsrl/experiment/sweep/jobs.h"
#include "dsrl/experiment/plot/plot.h"
#include "dsrl/experiment/sweep/sweep.h"
#include "dsrl/experiment/sweep/sweep_collect.h"
#include "dsrl/experiment/sweep/sweep_run.h"
#include "dsrl/task/registry.h"

namespace dsrl::experiment {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

SweepEvaluation table_evaluation(const ReproduceOptions& o) {
  SweepEvaluation e;
  e.points = o.budget.eval_points;
  e.seed = o.eval_seed;
  return e;
}

void check_options(const ReproduceOptions& o) {
  require(o.table >= 0 && o.table <= 2, "reproduce: table must be 1 or 2 (got {})", o.table);
  require(o.table != 0 || !o.cells.empty(), "compare: no cells to run");
  require(!o.out.empty(), "reproduce: --out is required");
  require(o.seeds >= 1, fmt::format("reproduce: seeds must be >= 1 (got {})", o.seeds));
  require(o.jobs >= 1, fmt::format("reproduce: jobs must be >= 1 (got {})", o.jobs));
  require(!o.steps || *o.steps >= 1, "reproduce: steps must be >= 1");
  for (int d : o.deadlines)
    require(o.table == 0 || std::find(paper_deadlines().begin(), paper_deadlines().end(), d) !=
                                paper_deadlines().end(),
            fmt::format("reproduce: the tables' deadlines are 15, 20 and 30 (got {})", d));
  for (const std::string& r : o.rewards)
    require(o.table == 0 || r == "ds" || r == "stl" || r == "distance",
            fmt::format("reproduce: the tables' rewards are ds, stl and distance (got '{}')", r));
  if (o.stl_variant) reward::parse_stl_variant(*o.stl_variant);
  require(o.budget.eval_points >= 1 && o.budget.curve_points >= 1,
          "reproduce: the budget's evaluation points must be >= 1");
  require(!o.optimal_points || *o.optimal_points >= 1, "reproduce: P*'s points must be >= 1");
}

}  // namespace

run::RunConfig cell_run_config(const ReproduceOptions& o, const Cell& cell, std::uint64_t seed) {
  run::RunConfig c;
  c.task = cell.task;
  c.deadline = cell.deadline;
  c.reward = cell.reward;
  c.obs = cell.observation;
  c.seed = seed;
  c.guide = o.guide;
  if (cell.reward == "stl" && o.stl_variant) c.stl_variant = *o.stl_variant;
  apply_budget(o.budget, cell.task, c);
  if (o.steps) {
    c.steps = *o.steps;
    c.buffer_size = std::min<std::int64_t>(c.steps, 1'000'000);
    c.eval_every = std::min(o.budget.eval_every, c.steps);
  }
  // The curve's states differ from the test states, so the table's number is not measured on
  // states the training run was watched on.
  c.eval_seed = o.eval_seed + 1;
  return c;
}

std::vector<Cell> table_cells(int table, const std::optional<std::string>& observation) {
  require(table == 1 || table == 2, fmt::format("table must be 1 or 2 (got {})", table));
  if (observation) env::parse_observation_kind(*observation);
  std::vector<std::pair<std::string, std::string>> tasks;
  if (table == 1) {
    tasks = {{"dcmotor", "A"}};
  } else {
    tasks = {{"attitude-reach", "R"}, {"attitude", "A"}};
  }
  std::vector<Cell> cells;
  for (const auto& [task, kind] : tasks) {
    for (int deadline : paper_deadlines()) {
      for (const char* reward : {"ds", "stl", "distance"}) {
        Cell c;
        c.task = task;
        c.kind = kind;
        c.deadline = deadline;
        c.reward = reward;
        // As the paper ran them: the deadline-safe reward on the R-MDP, the baselines on the state.
        c.observation = observation.value_or(c.reward == "ds" ? "rmdp" : "plain");
        c.paper_percent = paper_number(table, kind, deadline, c.reward);
        cells.push_back(c);
      }
    }
  }
  return cells;
}

std::vector<Cell> comparison_cells(const std::string& task_name, const std::vector<int>& deadlines,
                                   const std::vector<std::string>& rewards,
                                   const std::optional<std::string>& observation) {
  require(!deadlines.empty(), "compare: give at least one deadline");
  require(!rewards.empty(), "compare: give at least one reward");
  if (observation) env::parse_observation_kind(*observation);
  const task::Task task = task::load_task(task_name);
  std::vector<Cell> cells;
  for (int deadline : deadlines) {
    require(deadline >= 1, "compare: deadlines must be >= 1 (got {})", deadline);
    for (const std::string& reward : rewards) {
      reward::parse_reward_kind(reward);
      Cell c;
      c.task = task_name;
      c.kind.assign(1, task.is_reach_avoid() ? 'A' : 'R');  // assign(char): GCC 12 -Wrestrict false positive on literals
      c.deadline = deadline;
      c.reward = reward;
      // ds on train's default observation, so that compare's ds cell is what `dsrl train` gives.
      c.observation = observation.value_or(reward == "ds" ? run::RunConfig{}.obs : "plain");
      cells.push_back(c);
    }
  }
  return cells;
}

int optimal_points(const ReproduceOptions& o, const task::Task& task) {
  if (o.optimal_points) return *o.optimal_points;
  const bool linear = dynamic_cast<const plant::LinearPlant*>(&task.plant()) != nullptr;
  return std::min(o.budget.eval_points,
                  linear ? o.budget.optimal_points_linear : o.budget.optimal_points_nonlinear);
}

std::string describe_setup(const ReproduceOptions& o) {
  std::vector<std::string> observations, tasks;
  for (const Cell& c : o.table == 0 ? o.cells : table_cells(o.table, o.observation)) {
    const std::string entry = fmt::format("{} on {}", c.reward, c.observation);
    if (std::find(observations.begin(), observations.end(), entry) == observations.end()) observations.push_back(entry);
    if (std::find(tasks.begin(), tasks.end(), c.task) == tasks.end()) tasks.push_back(c.task);
  }
  std::vector<std::string> stars;
  for (const std::string& name : tasks) {
    const int points = optimal_points(o, task::load_task(name));
    stars.push_back(points == o.budget.eval_points
                        ? fmt::format("{} states", points)
                        : fmt::format("the first {} of them{}", points,
                                      o.optimal_points ? "" : fmt::format(" (the {} budget's cap for this plant)", o.budget.name)));
  }
  const std::string guide = o.guide == "none"        ? "unguided (the paper's method)"
                            : o.guide == "witnesses" ? "guided by witnesses"
                                                     : "guided by witnesses where found (auto)";
  return fmt::format("{}; train's default observation is {}; {}; each run evaluated on {} states "
                     "(seed {}); P* bracketed on {}",
                     fmt::join(observations, ", "), run::RunConfig{}.obs, guide,
                     o.budget.eval_points, o.eval_seed, fmt::join(stars, ", "));
}

std::string output_stem(const ReproduceOptions& o) {
  return o.table == 0 ? "compare" : fmt::format("table{}", o.table);
}

TableFiles table_files(const ReproduceOptions& o) {
  const std::string base = fmt::format("{}/{}", o.out, output_stem(o));
  return {fmt::format("{}/manifest.jsonl", o.out), base + ".md", base + ".csv", base + ".json"};
}

std::vector<int> parse_deadline_list(std::string_view text) {
  std::vector<int> deadlines;
  for (double d : parse_number_list(text, "--deadlines")) {
    require(d == std::floor(d) && d >= 1 && d < 1e6, "--deadlines: {} is not a whole number >= 1", d);
    deadlines.push_back(static_cast<int>(d));
  }
  return deadlines;
}

ReproduceResult reproduce_table(const ReproduceOptions& o) {
  check_options(o);
  const auto start = Clock::now();
  const char* command = o.table == 0 ? "compare" : "reproduce";
  const bool is_sweep = std::filesystem::is_regular_file(table_files(o).manifest);
  // Replaced at once: the new output shows at OUT as it is made.
  OutputDirectory out = OutputDirectory::open(
      o.out, o.overwrite ? EarlierOutput::replace : is_sweep ? EarlierOutput::keep : EarlierOutput::refuse,
      &OutputDirectory::holds_files, command,
      fmt::format("{}: {} holds files that are not an earlier {}'s (no manifest.jsonl); give another "
                  "--out, or --overwrite to replace it",
                  command, o.out, command));
  out.commit();
  std::vector<Cell> cells = o.table == 0 ? o.cells : table_cells(o.table, o.observation);
  if (!o.deadlines.empty()) {
    std::erase_if(cells, [&](const Cell& c) {
      return std::find(o.deadlines.begin(), o.deadlines.end(), c.deadline) == o.deadlines.end();
    });
  }
  if (!o.rewards.empty()) {
    std::erase_if(cells, [&](const Cell& c) {
      return std::find(o.rewards.begin(), o.rewards.end(), c.reward) == o.rewards.end();
    });
  }
  // The plan: every cell's runs, in the table's order (cell by cell, seed by seed).
  std::vector<run::RunConfig> configs;
  for (const Cell& c : cells)
    for (int k = 0; k < o.seeds; ++k)
      configs.push_back(cell_run_config(o, c, o.seed + static_cast<std::uint64_t>(k)));
  // Another plan in OUT (other seeds, another budget) is replaced; its finished runs stay in
  // OUT/runs and are found again by their hash.
  const Sweep sweep = plan_sweep(o.out, configs, table_evaluation(o), /*replace=*/true);
  ReproduceResult result;
  if (o.plan_only) {
    result.wall_seconds = seconds_since(start);
    return result;
  }

  // P* per (task, deadline), on the test states: optimal_bracket and evaluate draw the states the
  // same way from the same seed.
  for (const Cell& c : cells) {
    const bool known = std::any_of(result.optimal.begin(), result.optimal.end(), [&](const auto& r) {
      return r.task == c.task && r.deadline == c.deadline;
    });
    if (!known) result.optimal.push_back({c.task, c.kind, c.deadline, {}, 0.0});
  }
  result.rows.resize(configs.size());

  std::vector<Job> jobs;
  for (OptimalRow& row : result.optimal) {
    jobs.push_back([&o, &row]() {
      const auto t0 = Clock::now();
      const task::Task task = task::load_task(row.task);
      eval::OptimalConfig config;
      config.deadline = row.deadline;
      config.points = optimal_points(o, task);
      config.seed = o.eval_seed;
      config.budget = o.budget.optimal_budget;
      row.result = eval::optimal_bracket(task, config);
      row.result.per_point.clear();
      row.seconds = seconds_since(t0);
      return fmt::format("P* {} T={}: [{:.3f}, {:.3f}] ({:.0f} s)", row.task, row.deadline,
                         row.result.p_star_lo, row.result.p_star_hi, row.seconds);
    });
  }
  std::vector<EntryOutcome> outcomes(configs.size());
  for (std::size_t i = 0; i < configs.size(); ++i) {
    jobs.push_back([&o, &sweep, &cells, &result, &outcomes, i]() {
      const Cell& cell = cells[i / o.seeds];
      RunRow& row = result.rows[i];
      row.cell = cell;
      row.seed = o.seed + static_cast<std::uint64_t>(i % o.seeds);
      row.dir = sweep.run_dir(i);
      EntryOutcome& out = outcomes[i];
      out = run_entry(sweep, i);
      if (out.action == EntryAction::failed || out.action == EntryAction::stopped)
        return fmt::format("{} T={} {} seed {}: {}: {}", cell.task, cell.deadline, cell.reward,
                           row.seed, to_string(out.action), out.error);
      const CollectedRun r = collect_run(sweep, i);
      row.rates = r.rates;
      row.train_seconds = r.train_seconds;
      row.reused = out.action == EntryAction::skipped;
      return fmt::format("{} T={} {} seed {}: ds {:.3f}{} ({:.0f} s)", cell.task, cell.deadline,
                         cell.reward, row.seed, row.rates.ds_rate, row.reused ? " (reused)" : "",
                         row.train_seconds);
    });
  }

  run_jobs(jobs, o.jobs, o.progress);
  std::size_t failed = 0;
  const EntryOutcome* first = nullptr;
  for (const EntryOutcome& out : outcomes) {
    if (out.action != EntryAction::failed && out.action != EntryAction::stopped) continue;
    ++failed;
    if (first == nullptr) first = &out;
  }
  if (first != nullptr)
    throw Error(fmt::format("reproduce: {} of {} runs did not finish (first: entry {}: {}); the "
                            "finished ones are kept (dsrl sweep status {})",
                            failed, outcomes.size(), first->index, first->error, o.out));

  if (o.plot) {
    PlotOptions plot;
    plot.out_dir = o.out;
    plot.title_prefix = o.table == 0 ? fmt::format("{} budget: ", o.budget.name)
                                     : fmt::format("Table {} ({} budget): ",
                                                   o.table == 1 ? "I" : "II", o.budget.name);
    std::vector<std::string> dirs;
    for (const RunRow& row : result.rows) dirs.push_back(row.dir);
    result.figures = plot_runs(dirs, plot);
  }
  result.wall_seconds = seconds_since(start);

  write_table_files(o, result);
  return result;
}


}  // namespace dsrl::experiment
