// dsrl reproduce table1|table2: the paper's tables, trained, evaluated and bracketed by P* (a
// sweep planned into --out, run and collected);
// dsrl plot: training curves of any runs, or closed-loop trajectories.

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "command.h"
#include "dsrl/core/error.h"
#include "dsrl/experiment/plot/plot.h"
#include "dsrl/experiment/paper/reproduce.h"
#include "dsrl/experiment/plot/trajectory_plot.h"
#include "reproduce_command.h"

namespace dsrl::cli {
namespace {

struct TableOptions {
  std::string budget = "quick";
  std::string out;
  int seeds = 3;
  int jobs = 1;
  std::uint64_t seed = 0;
  std::string obs;
  std::int64_t steps = 0;
  std::string deadlines;
  std::vector<std::string> rewards;
  std::string stl_variant;
  bool no_plot = false;
  bool json = false;
  bool plan_only = false;
  bool overwrite = false;
};

void run_table(int table, const TableOptions& t) {
  experiment::ReproduceOptions o;
  o.table = table;
  o.budget = experiment::budget_by_name(t.budget);
  o.out = t.out;
  o.seeds = t.seeds;
  o.jobs = t.jobs;
  o.seed = t.seed;
  if (!t.obs.empty()) o.observation = t.obs;
  if (t.steps > 0) o.steps = t.steps;
  if (!t.deadlines.empty()) o.deadlines = experiment::parse_deadline_list(t.deadlines);
  o.rewards = t.rewards;
  if (!t.stl_variant.empty()) o.stl_variant = t.stl_variant;
  o.plot = !t.no_plot;
  o.progress = !t.json;
  o.plan_only = t.plan_only;
  o.overwrite = t.overwrite;
  const experiment::ReproduceResult r = experiment::reproduce_table(o);
  if (t.plan_only) {
    const std::string manifest = experiment::table_files(o).manifest;
    if (t.json) {
      print_json({{"manifest", manifest}, {"out", t.out}});
      return;
    }
    fmt::print("planned the table's runs in {}; run them (dsrl sweep run|slurm {}), then run this "
               "command again without --plan-only for the table\n",
               manifest, t.out);
    return;
  }
  if (t.json) {
    nlohmann::json j = experiment::to_json(r, o);
    j["out"] = t.out;
    print_json(j);
    return;
  }
  const experiment::TableFiles files = experiment::table_files(o);
  std::ifstream md(files.markdown);
  std::cout << md.rdbuf();
  fmt::print("wrote {}, {}, {}\n", files.markdown, files.csv, files.json);
}

void add_table(CLI::App* reproduce, int table) {
  auto t = std::make_shared<TableOptions>();
  CLI::App* cmd = reproduce->add_subcommand(
      fmt::format("table{}", table),
      table == 1 ? "Table I: DC motor reach-avoid, T = 15, 20, 30, rewards ds / stl / distance"
                 : "Table II: attitude reach and reach-avoid, T = 15, 20, 30, rewards ds / stl / "
                   "distance");
  cmd->add_option("--budget", t->budget, "quick, paper (or tiny, for tests)")->capture_default_str();
  cmd->add_option("--out", t->out,
                  "Output directory: a sweep (manifest.jsonl, runs/) with the tables and figures")
      ->required();
  cmd->add_option("--seeds", t->seeds, "Training seeds per cell")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--jobs", t->jobs, "Runs in parallel (threads)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--seed", t->seed, "First training seed")->capture_default_str();
  cmd->add_option("--obs", t->obs,
                  "Observation for every reward (ablation; default: rmdp for ds, plain for the "
                  "baselines, as the paper)");
  cmd->add_option("--steps", t->steps, "Training steps per run (overrides the budget)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--deadlines", t->deadlines, "Only these of the deadlines 15,20,30 (e.g. 15)");
  cmd->add_option("--rewards", t->rewards, "Only these of the rewards ds,stl,distance (e.g. stl)")
      ->delimiter(',');
  cmd->add_option("--stl-variant", t->stl_variant,
                  "The stl cells' reading of the dense STL reward: prefix (default), predicate, "
                  "prefix-normalized, predicate-normalized");
  cmd->add_flag("--no-plot", t->no_plot, "Skip the figures");
  cmd->add_flag("--json", t->json, "Print one JSON object (rows, optimal)");
  cmd->add_flag("--plan-only", t->plan_only,
                "Only write the runs' manifest (--out is a sweep: dsrl sweep run|slurm|status)");
  cmd->add_flag("--overwrite", t->overwrite,
                "Replace --out as a whole (without it, an earlier reproduction there is reused)");
  cmd->callback([t, table]() { run_table(table, *t); });
}

struct PlotCliOptions {
  std::vector<std::string> dirs;
  std::string out;
  std::optional<int> window;
  std::string trajectories;
  std::string dims;
  bool json = false;
};

void add_plot(CLI::App& app) {
  auto p = std::make_shared<PlotCliOptions>();
  CLI::App* cmd = app.add_subcommand(
      "plot", "Training curves (ds rate over steps, smoothed) of runs as PNG, or closed-loop "
              "trajectories (--trajectories), via gnuplot");
  cmd->add_option("dirs", p->dirs, "Run directories, or reproduce outputs (with runs/)");
  cmd->add_option("--out", p->out,
                  "Where the PNGs go (default: the first directory, or the trajectories file's)");
  cmd->add_option("--window", p->window,
                  "Centred smoothing window in progress rows (default: about 1/25 of them)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--trajectories", p->trajectories,
                  "A trajectories CSV (dsrl eval/rollout/simulate --trajectories): draws FILE-states.png "
                  "(each state over the steps, target and unsafe sets as bands) and FILE-phase.png (two "
                  "coordinates against each other, the sets drawn)");
  cmd->add_option("--dims", p->dims, "The phase portrait's coordinates i,j (1-based; default 1,2)");
  cmd->add_flag("--json", p->json, "Print {\"figures\": [...]}");
  cmd->callback([p]() {
    std::vector<std::string> figures, notes;
    if (!p->trajectories.empty()) {
      require(p->dirs.empty(), "plot: give run directories or --trajectories, not both");
      experiment::TrajectoryPlotOptions o;
      o.out_dir = p->out;
      if (!p->dims.empty()) {
        const std::vector<double> d = parse_number_list(p->dims, "--dims");
        require(d.size() == 2 && d[0] == std::floor(d[0]) && d[1] == std::floor(d[1]),
                "--dims takes two coordinates i,j (got '{}')", p->dims);
        o.dims = std::array<int, 2>{static_cast<int>(d[0]), static_cast<int>(d[1])};
      }
      const experiment::TrajectoryPlot plot = experiment::plot_trajectories(p->trajectories, o);
      figures = plot.figures;
      notes = plot.notes;
    } else {
      require(!p->dirs.empty(), "plot: give run directories (or --trajectories FILE.csv)");
      require(p->dims.empty(), "plot: --dims is for --trajectories");
      experiment::PlotOptions o;
      o.out_dir = p->out;
      o.window = p->window;
      figures = experiment::plot_runs(p->dirs, o);
    }
    for (const std::string& note : notes) fmt::print(stderr, "dsrl: note: {}\n", note);
    if (p->json) {
      print_json({{"figures", figures}, {"notes", notes}});
    } else {
      for (const std::string& f : figures) fmt::print("{}\n", f);
    }
  });
}

void add_commands(CLI::App& app) {
  CLI::App* reproduce = reproduce_command(app);
  add_table(reproduce, 1);
  add_table(reproduce, 2);
  add_plot(app);
}

}  // namespace
}  // namespace dsrl::cli

DSRL_REGISTER_COMMANDS(56, dsrl::cli::add_commands)
