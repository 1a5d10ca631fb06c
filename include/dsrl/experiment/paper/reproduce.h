#pragma once
// The paper's Tables I and II (Sec. VI) reproduced: every (task kind, deadline, reward) cell trained
// with SAC for several seeds, each run evaluated on the same test states, and beside each deadline
// the bracket on P*, the best rate any controller can reach, computed on those same states.
//
// A reproduction is a sweep (sweep.h) planned into its output directory: OUT/manifest.jsonl holds
// the table's runs (cells x seeds), OUT/runs/NAME their run directories. reproduce_table plans,
// runs the entries that are not done yet (together with the P* brackets) and collects the table;
// with plan_only it only plans, so that the runs can go to a cluster (dsrl sweep slurm OUT) and a
// later reproduce_table finds them done and writes the table.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dsrl/eval/record.h"
#include "dsrl/eval/optimal.h"
#include "dsrl/experiment/paper/presets.h"
#include "dsrl/run/config.h"
#include "dsrl/task/task.h"

namespace dsrl::experiment {

struct Cell {
  std::string task;  ///< built-in task name
  std::string kind;  ///< "R" (reach) or "A" (reach-avoid), as the paper's tables say
  int deadline = 0;
  std::string reward;       ///< ds, stl, distance
  std::string observation;  ///< rmdp for ds, plain for the baselines unless overridden
  /// The paper's number for this cell, in percent.
  std::optional<double> paper_percent;
};

/// The cells of table 1 (dcmotor, A) or table 2 (attitude-reach R, attitude A), each at T = 15, 20,
/// 30 with rewards ds, stl, distance. `observation` (if given) replaces every cell's observation.
/// @throws InvalidArgument if table is not 1 or 2 or the observation name is unknown.
std::vector<Cell> table_cells(int table, const std::optional<std::string>& observation = {});

/// The cells of Table I's comparison on any task (a built-in name or a task file): every deadline
/// with every reward, kind "A" if the task has unsafe sets and "R" otherwise, no paper numbers.
/// `observation` as table_cells; by default ds on train's default observation (run::RunConfig's
/// obs, rmdp-compact), the other rewards on plain.
/// @throws InvalidArgument if a list is empty, a deadline is < 1, a reward or observation is
/// unknown, or the task does not load.
std::vector<Cell> comparison_cells(const std::string& task, const std::vector<int>& deadlines,
                                   const std::vector<std::string>& rewards,
                                   const std::optional<std::string>& observation = {});

struct ReproduceOptions {
  /// 1 or 2: the paper's table; 0: a comparison of the given `cells` (dsrl compare).
  int table = 1;
  std::vector<Cell> cells;
  Budget budget;
  std::string out;  ///< DIR: the sweep (manifest.jsonl, runs/), tableN.{md,csv,json}, figures
  int seeds = 3;
  int jobs = 1;
  std::uint64_t seed = 0;            ///< run k of a cell trains with seed + k
  std::uint64_t eval_seed = 20240;   ///< the test states (the same for every run and for P*)
  std::optional<std::string> observation;
  std::optional<std::int64_t> steps;  ///< overrides the budget's steps (all tasks)
  /// P*'s states (the first of the runs' test states); default: the budget's eval points, capped
  /// by its optimal_points_linear / optimal_points_nonlinear for the task's plant.
  std::optional<int> optimal_points;
  std::vector<int> deadlines;  ///< a subset of the table's 15, 20, 30; empty: all three
  std::vector<std::string> rewards;  ///< a subset of ds, stl, distance; empty: all three
  std::optional<std::string> stl_variant;  ///< the stl cells' variant (default: prefix)
  /// The runs' guide (run::RunConfig::guide): none for the paper's tables (the paper's method);
  /// dsrl compare gives train's default, auto.
  std::string guide = "none";
  bool plot = true;
  bool progress = false;  ///< one line on stderr per finished job
  bool plan_only = false;  ///< write OUT/manifest.jsonl and stop
  /// Replace OUT as a whole (its finished runs too). Without it, OUT is reused if it holds a sweep
  /// (finished runs found again by their hash) and refused if it holds anything else.
  bool overwrite = false;
};

/// The number of states P* is bracketed on for `task` (ReproduceOptions::optimal_points).
int optimal_points(const ReproduceOptions& o, const task::Task& task);

/// One line saying what the reproduction or comparison uses: each reward's observation (and train's
/// default), the runs' evaluation states and P*'s, with the cap that chose them.
/// @throws InvalidArgument if a task does not load.
std::string describe_setup(const ReproduceOptions& o);

struct RunRow {
  Cell cell;
  std::uint64_t seed = 0;
  std::string dir;  ///< OUT/runs/NAME (NAME: the run's identity hash)
  eval::Rates rates;
  double train_seconds = 0.0;
  bool reused = false;  ///< the run was done already (its eval.json found in DIR)
};

struct OptimalRow {
  std::string task;
  std::string kind;
  int deadline = 0;
  eval::OptimalResult result;
  double seconds = 0.0;
};

struct ReproduceResult {
  std::vector<RunRow> rows;
  std::vector<OptimalRow> optimal;
  double wall_seconds = 0.0;
  std::vector<std::string> figures;  ///< PNG paths written
};

/// The run config of one cell's run with training seed `seed`.
run::RunConfig cell_run_config(const ReproduceOptions& options, const Cell& cell,
                               std::uint64_t seed);

/// Plans the table's sweep in OUT, trains and evaluates every entry that is not done, brackets
/// P* per deadline, `jobs` at a time (threads), then writes OUT/tableN.md, .csv and .json and the
/// training-curve figures. Entries done already (by an earlier call, or by workers of the sweep
/// elsewhere) are not trained again; an interrupted one resumes from its checkpoint.
/// @throws InvalidArgument on bad options; Error naming the first failed entry if some run did
/// not finish (the others are kept); rethrows a P* job's failure.
ReproduceResult reproduce_table(const ReproduceOptions& options);

/// What OUT/tableN.json holds: {"rows":[{task, kind, deadline, reward, obs, seed, ds_rate, ci95,
/// reach/collision/miss/failure_rate, train_seconds, paper, dir}], "optimal":[{task, kind,
/// deadline, p_star_lo, p_star_hi, points, ci95, seconds}], budget, seeds, jobs, wall_seconds,
/// figures}.
nlohmann::json to_json(const ReproduceResult& result, const ReproduceOptions& options);

/// The table in Markdown: per cell the mean ds rate over seeds, its spread (min-max), the mean
/// of the Wilson intervals' ends, the paper's number, and per deadline the P* bracket.
std::string table_markdown(int table, const ReproduceOptions& options,
                           const ReproduceResult& result);

/// The outputs' file stem: "table1", "table2", or "compare" for a comparison.
std::string output_stem(const ReproduceOptions& options);

/// The files a table's reproduction writes in OUT: the plan, and the table in three forms.
struct TableFiles {
  std::string manifest;            ///< OUT/manifest.jsonl
  std::string markdown, csv, json;  ///< OUT/STEM.md, .csv, .json (STEM: output_stem)
};
TableFiles table_files(const ReproduceOptions& options);

/// The deadlines of a comma list "10,20,30", as --deadlines takes them: whole numbers >= 1.
/// @throws InvalidArgument naming --deadlines and the entry that is not one.
std::vector<int> parse_deadline_list(std::string_view text);

/// Writes table_files(options)'s markdown, csv and json.
void write_table_files(const ReproduceOptions& options, const ReproduceResult& result);

}  // namespace dsrl::experiment
