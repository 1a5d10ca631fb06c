#include "dsrl/shield/closed_loop.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>

#include "dsrl/core/error.h"
#include "dsrl/core/parallel.h"

namespace dsrl::shield {

int ShieldedEpisode::interventions() const {
  return static_cast<int>(std::count(checks.begin(), checks.end(), Check::rejected));
}

ShieldedEpisode run_shielded(const env::Env& prototype, env::Policy& controller, const Eigen::Ref<const Vector>& s0,
                             const ShieldConfig& config, Rng& rng,
                             std::optional<std::span<const Vector>> initial_plan,
                             const Disturbance* disturbance, std::uint64_t stream) {
  Shield shield(prototype, controller, config);
  env::Env episode = disturbance ? env::Env(disturbed_task(prototype.task(), *disturbance, stream), prototype.config())
                                 : prototype;
  episode.reset(s0);
  ShieldedEpisode out;
  out.source = shield.reset(episode, rng, initial_plan);
  out.initial_plan.assign(shield.plan().begin(), shield.plan().end());
  const int T = prototype.deadline();
  env::Trajectory& path = out.trajectory;
  path.states.reserve(static_cast<std::size_t>(T) + 1);
  path.states.push_back(episode.state());
  path.marks.push_back(env::mark_state(prototype.task(), episode.state()));
  out.checks.reserve(static_cast<std::size_t>(T));
  out.seconds.reserve(static_cast<std::size_t>(T));
  while (!episode.episode_done()) {
    const StepDecision& d = shield.step(episode, rng);
    out.checks.push_back(d.check);
    out.seconds.push_back(d.seconds);
    const env::StepResult r = episode.step(d.action);
    path.actions.push_back(episode.last_input());
    path.rewards.push_back(r.reward);
    path.states.push_back(episode.produced_state());
    path.marks.push_back(env::mark_state(prototype.task(), episode.produced_state()));
  }
  out.episode = episode.summary();
  return out;
}

namespace {

nlohmann::json times_json(const TimeStats& t) { return {{"median", t.median}, {"p99", t.p99}, {"max", t.max}}; }

}  // namespace

nlohmann::json to_json(const ShieldedEpisode& episode, double dt) {
  nlohmann::json plan = nlohmann::json::array();
  for (const Vector& u : episode.initial_plan) plan.push_back(std::vector<double>(u.data(), u.data() + u.size()));
  nlohmann::json checks = nlohmann::json::array(), interventions = nlohmann::json::array();
  for (std::size_t k = 0; k < episode.checks.size(); ++k) {
    checks.push_back(to_string(episode.checks[k]));
    if (episode.checks[k] == Check::rejected) interventions.push_back(k);
  }
  nlohmann::json out = {{"source", to_string(episode.source)},
                        {"guaranteed", episode.source != PlanSource::none},
                        {"initial_plan", plan},
                        {"checks", checks},
                        {"interventions", interventions},
                        {"dt", dt}};
  if (!episode.seconds.empty()) out["seconds"] = times_json(time_stats(episode.seconds));
  return out;
}

nlohmann::json to_json(const ShieldedEvaluation& e) {
  const eval::EvaluationResult& r = e.result;
  return {{"shielded_rate", r.ds_rate},
          {"shielded_ci", {r.ci.lo, r.ci.hi}},
          {"deadline_safe", r.deadline_safe},
          {"collided", r.collided},
          {"failed", r.failed},
          {"missed", r.missed},
          {"points", r.points},
          {"guaranteed_rate", e.guaranteed_rate()},
          {"guaranteed_safe_rate", e.guaranteed ? static_cast<double>(e.guaranteed_safe) / e.guaranteed : 0.0},
          {"intervention_rate", e.intervention_rate()},
          {"search_rate", e.steps ? static_cast<double>(e.searched) / e.steps : 0.0},
          {"steps", e.steps},
          {"shield_seconds", times_json(e.time)},
          {"dt", e.dt}};
}

std::string summary_line(const ShieldedEpisode& episode) {
  if (episode.source == PlanSource::none)
    return "shield: no deadline-safe first plan from this state (no guarantee); the controller passed through\n";
  std::vector<std::string> steps;
  int searched = 0;
  for (std::size_t k = 0; k < episode.checks.size(); ++k) {
    if (episode.checks[k] == Check::rejected) steps.push_back(std::to_string(k));
    if (episode.checks[k] == Check::search) ++searched;
  }
  const char* source = episode.source == PlanSource::given    ? "given"
                       : episode.source == PlanSource::search ? "the witness search"
                                                              : "the controller's own rollout";
  return fmt::format("shield: first plan from {}; {} intervention{}{} in {} steps, {} decided by a search\n", source,
                     steps.size(), steps.size() == 1 ? "" : "s",
                     steps.empty() ? "" : fmt::format(" (at steps {})", fmt::join(steps, ", ")),
                     episode.checks.size(), searched);
}

TimeStats time_stats(std::vector<double> seconds) {
  require(!seconds.empty(), "time_stats: no times");
  std::sort(seconds.begin(), seconds.end());
  const auto at = [&](double q) {
    const std::size_t i = static_cast<std::size_t>(std::ceil(q * static_cast<double>(seconds.size()))) - 1;
    return seconds[std::min(i, seconds.size() - 1)];
  };
  TimeStats s;
  s.median = at(0.5);
  s.p99 = at(0.99);
  s.max = seconds.back();
  return s;
}

ShieldedEvaluation evaluate_shielded(const env::Env& prototype, const env::PolicyFactory& policy,
                                     const std::vector<Vector>& states, const ShieldConfig& shield,
                                     const eval::EvaluationConfig& config, const Disturbance* disturbance) {
  require(!states.empty(), "evaluate: no initial states");
  require(config.threads >= 1, "evaluate: threads must be >= 1 (got {})", config.threads);
  require(static_cast<bool>(policy), "evaluate: no policy factory");
  const int n = static_cast<int>(states.size());
  std::vector<ShieldedEpisode> episodes(static_cast<std::size_t>(n));
  // Each state's generator is split from the seed in state order, before any thread starts.
  std::vector<Rng> rngs;
  rngs.reserve(static_cast<std::size_t>(n));
  Rng root(config.seed);
  for (int i = 0; i < n; ++i) rngs.push_back(root.split());
  parallel_for_index(
      n, config.threads, [] { return 0; },
      [&](int&, int i) {
        // One controller per episode: its own state then depends on the episode only.
        std::unique_ptr<env::Policy> controller = policy();
        require(controller != nullptr, "evaluate: the policy factory returned no policy");
        episodes[static_cast<std::size_t>(i)] =
            run_shielded(prototype, *controller, states[static_cast<std::size_t>(i)], shield,
                         rngs[static_cast<std::size_t>(i)], std::nullopt, disturbance, static_cast<std::uint64_t>(i));
      });
  ShieldedEvaluation out;
  std::vector<env::EpisodeSummary> summaries;
  summaries.reserve(episodes.size());
  std::vector<double> seconds;
  for (const ShieldedEpisode& e : episodes) {
    summaries.push_back(e.episode);
    if (e.source != PlanSource::none) {
      ++out.guaranteed;
      if (e.episode.deadline_safe) ++out.guaranteed_safe;
    }
    out.steps += static_cast<long>(e.checks.size());
    out.interventions += e.interventions();
    out.searched += std::count(e.checks.begin(), e.checks.end(), Check::search);
    seconds.insert(seconds.end(), e.seconds.begin(), e.seconds.end());
  }
  out.result = eval::summarize(std::move(summaries), prototype.deadline(), config);
  out.time = time_stats(std::move(seconds));
  out.dt = prototype.task().dt();
  if (config.keep_episodes) out.episodes = std::move(episodes);
  return out;
}

}  // namespace dsrl::shield
