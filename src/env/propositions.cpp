#include "dsrl/env/propositions.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "dsrl/core/error.h"
#include "dsrl/env/env.h"
#include "dsrl/task/registry.h"

namespace dsrl::env {

PropositionReport check_propositions(int chain_length, int deadline) {
  require(chain_length >= 1, fmt::format("chain length must be >= 1 (got {})", chain_length));
  require(deadline >= 1 && deadline <= 24,
          fmt::format("deadline must be in 1..24 for exhaustive enumeration (got {})", deadline));
  const task::Task chain = task::builtin_task(fmt::format("chain:{}", chain_length));
  const std::vector<std::pair<std::string, reward::RewardKind>> rewards = {
      {"pbrs", reward::RewardKind::pbrs}, {"ds", reward::RewardKind::ds}, {"episodic", reward::RewardKind::episodic}};
  std::vector<Env> envs;
  for (const auto& [name, kind] : rewards) {
    EnvConfig config;
    config.reward = kind;
    config.observation = ObservationKind::time;
    config.deadline = deadline;
    envs.emplace_back(chain, config);
  }

  struct Played {
    int reach = 0;  // first reach step, 0 if none
    bool deadline_safe = false;
    std::vector<double> returns;
  };
  const std::int64_t count = std::int64_t{1} << deadline;
  std::vector<Played> played(static_cast<std::size_t>(count));
  const Vector start = Vector::Zero(1);
  for (std::int64_t sequence = 0; sequence < count; ++sequence) {
    Played& p = played[static_cast<std::size_t>(sequence)];
    for (Env& env : envs) {
      env.reset(start);
      for (int t = 0; t < deadline && !env.episode_done(); ++t) env.step(static_cast<int>((sequence >> t) & 1));
      p.returns.push_back(env.summary().episode_return);
      p.reach = env.summary().reach_step.value_or(0);
      p.deadline_safe = env.summary().deadline_safe;
    }
  }

  PropositionReport report;
  report.chain_length = chain_length;
  report.deadline = deadline;
  report.policies_enumerated = count;
  int earliest = 0, latest_safe = 0;
  for (const Played& p : played) {
    if (p.reach > 0 && (earliest == 0 || p.reach < earliest)) earliest = p.reach;
    if (p.deadline_safe) {
      ++report.deadline_safe_count;
      latest_safe = std::max(latest_safe, p.reach);
    }
  }
  report.asap_subset_of_deadline_safe = true;
  std::vector<double> ds_returns;
  const Played* asap = nullptr;
  const Played* slowest = nullptr;
  for (const Played& p : played) {
    const bool is_asap = earliest > 0 && p.reach == earliest;
    if (is_asap) {
      ++report.asap_count;
      report.asap_subset_of_deadline_safe = report.asap_subset_of_deadline_safe && p.deadline_safe;
      if (asap == nullptr) asap = &p;
    }
    if (p.deadline_safe) {
      ds_returns.push_back(p.returns[1]);
      if (p.reach == latest_safe && slowest == nullptr) slowest = &p;
    }
  }
  std::sort(ds_returns.begin(), ds_returns.end());
  for (std::size_t i = 0; i < ds_returns.size(); ++i) {
    if (i == 0 || ds_returns[i] - ds_returns[i - 1] > 1e-9) ++report.ds_returns_distinct_over_deadline_safe;
  }
  for (std::size_t r = 0; r < rewards.size(); ++r) {
    RewardReturns returns;
    returns.asap = asap != nullptr ? asap->returns[r] : NAN;
    returns.slowest_deadline_safe = slowest != nullptr ? slowest->returns[r] : NAN;
    report.returns[rewards[r].first] = returns;
  }
  return report;
}

}  // namespace dsrl::env
