#pragma once
// What the paper fixes, in one place: its tables' tasks, deadlines and numbers, the training
// budgets (the paper's, and a quicker one measured here), and the configuration of its PAC case
// study. Reusable modules (agent, task, reward) know none of this.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dsrl/eval/optimal.h"
#include "dsrl/run/config.h"

namespace dsrl::experiment {

/// The deadlines of the paper's Tables I and II.
const std::vector<int>& paper_deadlines();

/// The paper's number (in percent) for a cell of Table I (kind "A") or II (kinds "R" and "A"),
/// if it gives one.
std::optional<double> paper_number(int table, std::string_view kind, int deadline,
                                   std::string_view reward);

/// How much each run trains. `paper` is the paper's setting (SB3's SAC defaults, 1M steps for the
/// attitude tasks); `quick` learns the same tables in minutes (docs/RESULTS.md has the sweep that
/// chose it); `tiny` exists for tests.
struct Budget {
  std::string name;
  std::int64_t dcmotor_steps = 0;
  std::int64_t attitude_steps = 0;
  std::vector<int> hidden;
  int batch = 256;
  double learning_rate = 3e-4;  ///< Adam, for actor, critics and entropy coefficient
  std::int64_t learning_starts = 100;
  std::int64_t eval_every = 1000;     ///< a training-curve row every this many steps
  std::int64_t checkpoint_every = 0;  ///< see RunConfig::checkpoint_every
  int curve_points = 100;             ///< initial states of each training-curve row
  int eval_points = 1000;             ///< initial states of the final evaluation (the paper's 1000)
  int optimal_points_linear = 1000;
  int optimal_points_nonlinear = 300;
  eval::SearchBudget optimal_budget;
};

/// @throws InvalidArgument listing the names unless `name` is tiny, quick or paper.
Budget budget_by_name(std::string_view name);

/// The training settings of a budget written into a run config (network, batch, learning rate,
/// evaluation and checkpoint intervals); `steps` as the budget gives it for `task`.
void apply_budget(const Budget& budget, const std::string& task, run::RunConfig& config);

/// The names `dsrl train --preset` takes: "quick" and "paper" (the budgets of the same names).
std::vector<std::string> preset_names();
/// Applies the preset's training settings (apply_budget of the budget of that name) to `config`,
/// for its task. @throws InvalidArgument listing the names if `name` is not a preset.
void apply_preset(std::string_view name, run::RunConfig& config);

/// The PAC case study (Section VI.D): DGPQ on dcmotor-discrete under ds-pac, on rmdp-compact
/// observations, 50 episodes evaluated every 2 on 50 test states.
run::RunConfig pac_run_config();

}  // namespace dsrl::experiment
