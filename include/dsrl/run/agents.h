#pragma once
// The learners a run can train, each described once: its name (a config's `agent`, the algorithm
// a policy file names), the actions it learns on, the config fields that are its own, the unit of
// its budget (steps or episodes), its defaults and its factory. Configurations, training, sweeps
// and evaluations ask the descriptor; nothing else compares agent names.

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "dsrl/agent/learner.h"
#include "dsrl/agent/sac_guide.h"
#include "dsrl/env/env.h"
#include "dsrl/run/config.h"
#include "dsrl/task/task.h"

namespace dsrl::run {

/// What a learner adds to a training summary after training.
struct AgentReport {
  std::vector<std::string> notes;        ///< one line each for the user
  std::vector<std::string> assumptions;  ///< its guarantee's assumptions, as far as checked
};

struct AgentDescriptor {
  std::string_view name;          ///< "agent" in a config; Learner::algorithm()
  bool discrete_actions = false;  ///< learns on discrete action sets (else continuous ones)
  agent::ProgressUnit unit = agent::ProgressUnit::step;  ///< of its budget and eval-every
  FieldScope fields = FieldScope::common;  ///< the scope of the config fields that are its own
  bool guided = false;                     ///< takes guide = witnesses (FieldScope::guided)
  std::int64_t default_eval_every = 1;     ///< eval-every when none is given, in unit
  /// The optional fields of its own that resolve() fills for `config` (TOML names).
  std::span<const std::string_view> (*task_defaults)(const RunConfig& config) = nullptr;
  /// The checks of its own settings that need nothing but the config. @throws InvalidArgument
  void (*validate)(const RunConfig& config) = nullptr;
  /// Fills task_defaults from the task and the other fields (common ones already resolved).
  void (*resolve)(RunConfig& config, const task::Task& task) = nullptr;
  /// The learner of a resolved config on env (whose actions fit); with guide = witnesses, taught
  /// by `demonstrations`. @throws InvalidArgument as the learner's constructor.
  std::unique_ptr<agent::Learner> (*make)(const RunConfig& config, const env::Env& env,
                                          std::vector<agent::Demonstration> demonstrations) =
      nullptr;
  /// What it says after training (metrics: those of the last progress row).
  AgentReport (*report)(const RunConfig& config, const env::Env& env,
                        const std::vector<agent::Metric>& metrics) = nullptr;

  /// The training budget of a resolved config in unit: steps, or episodes.
  /// @throws InvalidArgument if the config is not resolved (no episodes for an episode budget).
  std::int64_t budget(const RunConfig& config) const;
  /// Of a learner's (or a policy file's) steps and episodes, the one in unit.
  std::int64_t progress(std::int64_t steps, std::int64_t episodes) const {
    return unit == agent::ProgressUnit::step ? steps : episodes;
  }
};

/// Every learner, in the order help texts list them.
std::span<const AgentDescriptor> agents();
/// Their names, in that order.
std::vector<std::string> agent_names();
/// The descriptor named `name`, or null.
const AgentDescriptor* find_agent(std::string_view name);
/// The descriptor named `name`. @throws InvalidArgument listing the names.
const AgentDescriptor& agent_descriptor(std::string_view name);
/// The one learner for a task's actions (discrete or continuous).
const AgentDescriptor& agent_for_actions(bool discrete);

/// agent_descriptor(config.agent).budget(config).
std::int64_t training_budget(const RunConfig& config);

}  // namespace dsrl::run
