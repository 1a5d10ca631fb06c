#include "dsrl/run/agents.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>

#include "dsrl/agent/dgpq.h"
#include "dsrl/agent/dgpq_theorem.h"
#include "dsrl/agent/sac_learner.h"
#include "dsrl/controller/sac_export.h"
#include "dsrl/core/error.h"
#include "dsrl/run/guide.h"

namespace dsrl::run {

namespace {

// ---- SAC: continuous actions, a budget in environment steps --------------------------------------

constexpr std::string_view kSacDefaults[] = {"target-entropy"};

// A run guided by witnesses leaves the target entropy to its learner (agent::guided_target_entropy).
std::span<const std::string_view> sac_defaults(const RunConfig& config) {
  if (config.guide == "witnesses") return {};
  return kSacDefaults;
}

void validate_sac(const RunConfig& config) { sac_settings(config).validate(); }

void resolve_sac(RunConfig& config, const task::Task& task) {
  if (!config.target_entropy) config.target_entropy = default_target_entropy(config, task);
}

std::unique_ptr<agent::Learner> make_sac(const RunConfig& config, const env::Env& env,
                                         std::vector<agent::Demonstration> demonstrations) {
  agent::SacGuide guide;
  if (config.guide == "witnesses") guide = sac_guide(config, env.task(), std::move(demonstrations));
  return std::make_unique<agent::SacLearner>(env, sac_config(config, env.task()), config.seed,
                                             config.steps, std::move(guide));
}

AgentReport report_sac(const RunConfig&, const env::Env& env, const std::vector<agent::Metric>&) {
  AgentReport report;
  if (std::optional<std::string> note = controller::export_limitation(env.task()))
    report.notes.push_back(*note);
  return report;
}

// ---- DGPQ: discrete actions, a budget in episodes ------------------------------------------------

constexpr std::string_view kDgpqDefaults[] = {"episodes"};

std::span<const std::string_view> dgpq_defaults(const RunConfig&) { return kDgpqDefaults; }

void validate_dgpq(const RunConfig&) {}

void resolve_dgpq(RunConfig& config, const task::Task&) {
  if (!config.episodes) config.episodes = std::max<std::int64_t>(1, config.steps / *config.deadline);
}

std::unique_ptr<agent::Learner> make_dgpq(const RunConfig& config, const env::Env& env,
                                          std::vector<agent::Demonstration>) {
  return std::make_unique<agent::DgpqLearner>(env, dgpq_config(config), config.seed);
}

AgentReport report_dgpq(const RunConfig& config, const env::Env& env,
                        const std::vector<agent::Metric>& metrics) {
  AgentReport report;
  report.assumptions = agent::dgpq_assumption_report(env, dgpq_config(config), config.pac_epsilon,
                                                     config.pac_delta);
  for (const auto& [name, value] : metrics) {
    if (name != "lipschitz_lower_bound" || value <= 0.0) continue;
    report.assumptions.push_back(fmt::format(
        "{}: L_Q = {} against {:.4g}, the lower bound on Q*'s Lipschitz constant from this run's "
        "terminal samples",
        value > config.lipschitz ? "not met" : "not refuted", config.lipschitz, value));
  }
  return report;
}

const AgentDescriptor kAgents[] = {
    {.name = agent::kSacName,
     .discrete_actions = false,
     .unit = agent::ProgressUnit::step,
     .fields = FieldScope::sac,
     .guided = true,
     .default_eval_every = 5000,
     .task_defaults = sac_defaults,
     .validate = validate_sac,
     .resolve = resolve_sac,
     .make = make_sac,
     .report = report_sac},
    {.name = agent::kDgpqName,
     .discrete_actions = true,
     .unit = agent::ProgressUnit::episode,
     .fields = FieldScope::dgpq,
     .guided = false,
     .default_eval_every = 2,
     .task_defaults = dgpq_defaults,
     .validate = validate_dgpq,
     .resolve = resolve_dgpq,
     .make = make_dgpq,
     .report = report_dgpq},
};

}  // namespace

std::int64_t AgentDescriptor::budget(const RunConfig& config) const {
  if (unit == agent::ProgressUnit::step) return config.steps;
  require(config.episodes.has_value(), "agent {}: the configuration is not resolved (no episodes)",
          name);
  return *config.episodes;
}

std::span<const AgentDescriptor> agents() { return kAgents; }

std::vector<std::string> agent_names() {
  std::vector<std::string> names;
  for (const AgentDescriptor& a : agents()) names.emplace_back(a.name);
  return names;
}

const AgentDescriptor* find_agent(std::string_view name) {
  for (const AgentDescriptor& a : agents())
    if (a.name == name) return &a;
  return nullptr;
}

const AgentDescriptor& agent_descriptor(std::string_view name) {
  const AgentDescriptor* a = find_agent(name);
  require(a != nullptr, "agent must be {} (got '{}')", fmt::join(agent_names(), " or "), name);
  return *a;
}

const AgentDescriptor& agent_for_actions(bool discrete) {
  for (const AgentDescriptor& a : agents())
    if (a.discrete_actions == discrete) return a;
  DSRL_ASSERT(false);
  return agents().front();
}

std::int64_t training_budget(const RunConfig& config) {
  return agent_descriptor(config.agent).budget(config);
}

}  // namespace dsrl::run
