#include "dsrl/experiment/paper/presets.h"

#include <fmt/format.h>

#include <map>

#include "dsrl/core/error.h"

namespace dsrl::experiment {

const std::vector<int>& paper_deadlines() {
  static const std::vector<int> deadlines = {15, 20, 30};
  return deadlines;
}

std::optional<double> paper_number(int table, std::string_view kind, int deadline,
                                   std::string_view reward) {
  using Numbers = std::map<std::string, std::map<int, std::map<std::string, double>>, std::less<>>;
  // Tables I and II of the paper, in percent: [kind][deadline][reward].
  static const Numbers table1 = {
      {"A",
       {{15, {{"ds", 86.5}, {"stl", 76.1}, {"distance", 5.9}}},
        {20, {{"ds", 96.7}, {"stl", 94.8}, {"distance", 9.4}}},
        {30, {{"ds", 100.0}, {"stl", 99.9}, {"distance", 16.0}}}}}};
  static const Numbers table2 = {
      {"R",
       {{15, {{"ds", 63.6}, {"stl", 51.5}, {"distance", 8.8}}},
        {20, {{"ds", 81.6}, {"stl", 76.1}, {"distance", 7.8}}},
        {30, {{"ds", 96.9}, {"stl", 95.2}, {"distance", 10.2}}}}},
      {"A",
       {{15, {{"ds", 62.7}, {"stl", 54.0}, {"distance", 7.0}}},
        {20, {{"ds", 81.0}, {"stl", 70.4}, {"distance", 7.9}}},
        {30, {{"ds", 97.2}, {"stl", 93.8}, {"distance", 9.0}}}}}};
  if (table != 1 && table != 2) return std::nullopt;
  const Numbers& t = table == 1 ? table1 : table2;
  const auto k = t.find(kind);
  if (k == t.end()) return std::nullopt;
  const auto d = k->second.find(deadline);
  if (d == k->second.end()) return std::nullopt;
  const auto r = d->second.find(std::string(reward));
  if (r == d->second.end()) return std::nullopt;
  return r->second;
}

Budget budget_by_name(std::string_view name) {
  Budget b;
  b.name = std::string(name);
  if (name == "tiny") {
    b.dcmotor_steps = 300;
    b.attitude_steps = 300;
    b.hidden = {16, 16};
    b.batch = 32;
    b.eval_every = 100;
    b.curve_points = 10;
    b.eval_points = 100;
    b.optimal_points_linear = 50;
    b.optimal_points_nonlinear = 10;
    b.optimal_budget.max_iterations = 30;
    b.optimal_budget.max_starts = 3;
  } else if (name == "quick") {
    // Tuned on the DC motor at T = 15, 20 (docs/RESULTS.md): batch 64 costs a quarter of batch 256
    // per update and, with lr 1e-3, learns as fast per step, so 150k steps fit Table I's 20 minutes
    // and 300k steps (a third of the paper's 1M) Table II's 60.
    b.dcmotor_steps = 150'000;
    b.attitude_steps = 300'000;
    b.hidden = {64, 64};
    b.batch = 64;
    b.learning_rate = 1e-3;
    b.checkpoint_every = 25'000;
    b.eval_every = 1000;
    b.curve_points = 100;
    b.eval_points = 1000;
    b.optimal_points_linear = 1000;
    b.optimal_points_nonlinear = 300;
  } else if (name == "paper") {
    // SB3's SAC defaults; 1M steps on the attitude tasks as in the paper. The paper does not give
    // the DC motor's budget; 200k steps is where its Fig. 4 curves have flattened at our input bound.
    b.dcmotor_steps = 200'000;
    b.attitude_steps = 1'000'000;
    b.hidden = {256, 256};
    b.eval_every = 5000;
    b.checkpoint_every = 50'000;
    b.curve_points = 1000;
    b.eval_points = 1000;
    b.optimal_points_linear = 1000;
    b.optimal_points_nonlinear = 1000;
  } else {
    throw InvalidArgument(fmt::format("unknown budget '{}' (valid: quick, paper, tiny)", name));
  }
  return b;
}

void apply_budget(const Budget& budget, const std::string& task, run::RunConfig& config) {
  config.steps = task.starts_with("attitude") ? budget.attitude_steps : budget.dcmotor_steps;
  config.hidden = budget.hidden;
  config.batch = budget.batch;
  config.lr = budget.learning_rate;
  config.learning_starts = budget.learning_starts;
  config.buffer_size = std::min<std::int64_t>(config.steps, 1'000'000);
  config.eval_every = std::min(budget.eval_every, config.steps);
  config.checkpoint_every = budget.checkpoint_every;
  config.eval_points = budget.curve_points;
}

std::vector<std::string> preset_names() { return {"quick", "paper"}; }

void apply_preset(std::string_view name, run::RunConfig& config) {
  require(name == "quick" || name == "paper", "unknown preset '{}' (valid: quick, paper)", name);
  apply_budget(budget_by_name(name), config.task, config);
}

run::RunConfig pac_run_config() {
  run::RunConfig c;
  c.task = "dcmotor-discrete";
  c.agent = agent::kDgpqName;
  c.reward = "ds-pac";
  c.obs = "rmdp-compact";
  c.episodes = 50;
  c.eval_every = 2;
  c.eval_points = 50;
  c.eval_seed = 2024;
  // Tuned on this task (docs/DGPQ.md): exact U-form, gamma = 1, a narrow kernel, a small Lipschitz
  // constant so that one failure lowers Q̂ over a wide region, and the current's feature shrunk
  // (it ranges over +-5, ten times the angle's scaled range).
  c.relative_to_balance = true;
  c.epsilon1 = 0.025;
  c.lipschitz = 2.0;
  c.sigma2_tol = 0.3;
  c.gamma = 1.0;
  c.bandwidth = 0.03;
  c.gp_signal_variance = 1.0;
  c.noise = 0.1;
  c.gp_budget = 100;
  c.feature_weights = {1.0, 1.0, 0.05, 0.3, 0.0, 1.0};  // theta, omega, i, time left, balance, K
  return c;
}

}  // namespace dsrl::experiment
