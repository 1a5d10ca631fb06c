#include "dsrl/shield/shielded_episodes.h"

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

namespace {

// The episode with the controller behind a shield, or alone (shield null).
ShieldedEpisode run_episode(const env::Env& prototype, env::Policy& controller, const Eigen::Ref<const Vector>& s0,
                            const ShieldConfig* config, Rng& rng, std::optional<std::span<const Vector>> initial_plan,
                            const Disturbance* disturbance, std::uint64_t stream) {
  std::optional<Shield> shield;
  if (config) shield.emplace(prototype, controller, *config);
  env::Env episode = disturbance ? env::Env(disturbed_task(prototype.task(), *disturbance, stream), prototype.config())
                                 : prototype;
  episode.reset(s0);
  ShieldedEpisode out;
  if (shield) {
    out.source = shield->reset(episode, rng, initial_plan);
    out.initial_plan.assign(shield->plan().begin(), shield->plan().end());
  }
  const int T = prototype.deadline();
  env::Trajectory& path = out.trajectory;
  path.start(episode);
  path.states.reserve(static_cast<std::size_t>(T) + 1);
  out.checks.reserve(static_cast<std::size_t>(T));
  Matrix observation(prototype.observation_dim(), 1), action(prototype.action_dim(), 1);
  while (!episode.episode_done()) {
    env::StepResult r;
    if (shield) {
      const StepDecision& d = shield->step(episode, rng);
      out.checks.push_back(d.check);
      out.seconds.push_back(d.seconds);
      out.cpu_seconds.push_back(d.cpu_seconds);
      r = episode.step(d.action);
    } else {
      observation.col(0) = episode.observation();
      controller.act(observation, action);
      out.checks.push_back(Check::pass);
      r = episode.step(action.col(0));
    }
    path.record(episode, r.reward);
  }
  out.episode = episode.summary();
  if (shield) {
    path.intervened.reserve(out.checks.size());
    for (Check c : out.checks) path.intervened.push_back(c == Check::rejected);
  }
  return out;
}

}  // namespace

ShieldedEpisode run_shielded(const env::Env& prototype, env::Policy& controller, const Eigen::Ref<const Vector>& s0,
                             const ShieldConfig& config, Rng& rng,
                             std::optional<std::span<const Vector>> initial_plan,
                             const Disturbance* disturbance, std::uint64_t stream) {
  return run_episode(prototype, controller, s0, &config, rng, initial_plan, disturbance, stream);
}

std::vector<ShieldedEpisode> play_shielded(const env::Env& prototype, env::Policy& controller, Rng& rng,
                                           int episodes, const ShieldConfig& config) {
  require(episodes >= 1, "episodes must be >= 1 (got {})", episodes);
  std::vector<ShieldedEpisode> out;
  out.reserve(static_cast<std::size_t>(episodes));
  Vector s0(prototype.task().state_dim());
  for (int e = 0; e < episodes; ++e) {
    prototype.task().initial().sample(rng, s0);
    out.push_back(run_shielded(prototype, controller, s0, config, rng));
  }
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
  if (!episode.seconds.empty()) {
    out["seconds"] = times_json(time_stats(episode.seconds));
    out["cpu_seconds"] = times_json(time_stats(episode.cpu_seconds));
  }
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
          {"shield_cpu_seconds", times_json(e.cpu_time)},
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
                                     const std::vector<Vector>& states, const ShieldConfig* shield,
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
            run_episode(prototype, *controller, states[static_cast<std::size_t>(i)], shield,
                        rngs[static_cast<std::size_t>(i)], std::nullopt, disturbance, static_cast<std::uint64_t>(i));
      });
  ShieldedEvaluation out;
  std::vector<env::EpisodeSummary> summaries;
  summaries.reserve(episodes.size());
  std::vector<double> seconds, cpu_seconds;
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
    cpu_seconds.insert(cpu_seconds.end(), e.cpu_seconds.begin(), e.cpu_seconds.end());
  }
  out.result = eval::summarize(std::move(summaries), prototype.deadline(), config);
  if (!seconds.empty()) {
    out.time = time_stats(std::move(seconds));
    out.cpu_time = time_stats(std::move(cpu_seconds));
  }
  out.dt = prototype.task().dt();
  if (config.keep_episodes) out.episodes = std::move(episodes);
  return out;
}

nlohmann::json shield_record(const env::Env& prototype, const env::PolicyFactory& policy,
                             const std::vector<Vector>& states, const ShieldConfig* shield,
                             const eval::EvaluationConfig& config, const Disturbance* disturbance) {
  require(shield != nullptr || disturbance != nullptr, "shield_record: give a shield or a disturbance");
  nlohmann::json out = nlohmann::json::object();
  if (disturbance) {
    out["disturbance"] = {{"state", disturbance->state}, {"parameters", disturbance->parameters},
                          {"seed", disturbance->seed}};
    nlohmann::json alone = to_json(evaluate_shielded(prototype, policy, states, nullptr, config, disturbance));
    out["disturbed"] = {{"ds_rate", alone["shielded_rate"]}, {"ci", alone["shielded_ci"]},
                        {"deadline_safe", alone["deadline_safe"]}, {"collided", alone["collided"]},
                        {"failed", alone["failed"]}, {"missed", alone["missed"]}, {"points", alone["points"]}};
  }
  if (shield) {
    nlohmann::json s = to_json(evaluate_shielded(prototype, policy, states, shield, config, disturbance));
    const eval::SearchBudget& b = shield->step_budget;
    s["search"] = shield->search;
    s["margin"] = shield->margin;
    s["step_budget"] = {{"max_iterations", b.max_iterations},
                        {"max_starts", b.max_starts},
                        {"max_seconds", std::isfinite(b.max_seconds) ? nlohmann::json(b.max_seconds) : nlohmann::json(nullptr)}};
    out["shield"] = std::move(s);
  }
  return out;
}

std::string shield_record_text(const nlohmann::json& record) {
  std::string out;
  if (record.contains("disturbed")) {
    const nlohmann::json& d = record["disturbed"];
    const nlohmann::json& w = record["disturbance"];
    out += fmt::format("disturbed (state +-{}, parameters +-{}, seed {}): deadline-safe {:.3f} [{:.3f}, {:.3f}] without "
                       "the shield\n",
                       w["state"].get<double>(), w["parameters"].get<double>(), w["seed"].get<std::uint64_t>(),
                       d["ds_rate"].get<double>(), d["ci"][0].get<double>(), d["ci"][1].get<double>());
  }
  if (record.contains("shield")) {
    const nlohmann::json& s = record["shield"];
    const nlohmann::json& t = s["shield_seconds"];
    const nlohmann::json& c = s["shield_cpu_seconds"];
    out += fmt::format("shielded{}: deadline-safe {:.3f} [{:.3f}, {:.3f}]; first plan on {:.3f} of the states ({:.3f} of "
                       "those deadline-safe); interventions {:.4f} of steps, searches {:.4f}; shield time per step "
                       "median {:.3g} s, p99 {:.3g} s, max {:.3g} s (CPU: p99 {:.3g} s, max {:.3g} s; dt {} s)\n",
                       s["margin"].get<double>() > 0 ? fmt::format(" (margin {})", s["margin"].get<double>()) : "",
                       s["shielded_rate"].get<double>(), s["shielded_ci"][0].get<double>(),
                       s["shielded_ci"][1].get<double>(), s["guaranteed_rate"].get<double>(),
                       s["guaranteed_safe_rate"].get<double>(), s["intervention_rate"].get<double>(),
                       s["search_rate"].get<double>(), t["median"].get<double>(), t["p99"].get<double>(),
                       t["max"].get<double>(), c["p99"].get<double>(), c["max"].get<double>(),
                       s["dt"].get<double>());
  }
  return out;
}

}  // namespace dsrl::shield
