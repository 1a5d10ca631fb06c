// The witness search from one state with k steps left (witness.h): the bracket's shooting search
// (optimal_internal.h) from s_t, a warm start first, and witnesses as trajectory files.

#include "dsrl/eval/witness.h"

#include <fmt/format.h>

#include "dsrl/core/error.h"
#include "dsrl/env/env.h"
#include "dsrl/env/trajectory_csv.h"
#include "optimal_internal.h"

namespace dsrl::eval {

PointResult search_witness(const task::Task& task, const WitnessQuery& query, Rng& rng,
                           const SearchBudget& budget) {
  require(!task.actions().is_discrete(),
          fmt::format("witness search: task '{}' has discrete actions", task.name()));
  detail::check_budget(budget);
  require(query.steps_left >= 1,
          fmt::format("witness search: steps left must be >= 1 (got {})", query.steps_left));
  require(query.state.size() == task.state_dim() && query.state.allFinite(),
          fmt::format("witness search: the state must have {} finite entries", task.state_dim()));
  const int m = task.actions().dim();
  for (const Vector& u : query.warm_start)
    require(u.size() == m && u.allFinite(),
            fmt::format("witness search: a warm-start input must have {} finite entries", m));
  const detail::Clock::time_point stop = detail::stop_time(budget);
  const int k = query.steps_left;
  PointResult result;
  result.initial_state = query.state;
  detail::Shooter shooter(task, k, query.state, query.reached);
  detail::Starts starts = detail::structured_starts(shooter, task, query.state, rng, result);
  if (result.status == PointStatus::unreachable) return result;
  if (!query.warm_start.empty()) {
    std::vector<Vector> plan(k);
    for (int j = 0; j < k; ++j)
      plan[j] = query.warm_start[std::min<std::size_t>(j, query.warm_start.size() - 1)];
    // Aim where the plan reaches already (the end if it does not): a shifted witness is mostly
    // still one, and the descent then has nothing to move.
    int aim = shooter.reached() ? shooter.no_aim() : k;
    if (!shooter.reached()) {
      const env::Trajectory path = env::simulate(task, query.state, plan);
      for (std::size_t j = 1; j < path.marks.size(); ++j) {
        if (path.marks[j].in_target) {
          aim = static_cast<int>(j);
          break;
        }
      }
    }
    starts.seeds.insert(starts.seeds.begin(), {aim, shooter.to_z(plan)});
  }
  detail::run_starts(shooter, task, query.state, starts, rng, budget, stop, result);
  return result;
}

std::vector<Vector> shift_plan(std::span<const Vector> plan) {
  require(!plan.empty(), "shift_plan: the plan is empty");
  std::vector<Vector> shifted(plan.begin() + 1, plan.end());
  shifted.push_back(plan.back());
  return shifted;
}

WitnessTrajectories witness_trajectories(const task::Task& task, const OptimalResult& result) {
  WitnessTrajectories out;
  env::Env env = detail::judging_env(task, result.deadline);
  for (std::size_t i = 0; i < result.per_point.size(); ++i) {
    const PointResult& p = result.per_point[i];
    if (p.status != PointStatus::witness) continue;
    env::Trajectory trajectory;
    env::replay(env, p.initial_state, std::span<const Vector>(p.actions), &trajectory);
    out.labels.push_back(static_cast<int>(i));
    out.trajectories.push_back(std::move(trajectory));
  }
  require(!out.labels.empty(),
          fmt::format("witnesses: no witness was found on task '{}' at T = {} to write",
                      result.task, result.deadline));
  return out;
}

void write_witnesses_csv(const std::string& path, const task::Task& task,
                         const OptimalResult& result) {
  const WitnessTrajectories w = witness_trajectories(task, result);
  env::write_trajectories_csv_file(
      path, task, w.trajectories, w.labels,
      fmt::format("dsrl optimal witnesses: task {}, T = {}, {} of {} states (labels: the state's "
                  "index)",
                  result.task, result.deadline, w.labels.size(), result.points));
}

}  // namespace dsrl::eval
