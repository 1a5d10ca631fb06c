#include "dsrl/eval/evaluate.h"

#include <fmt/format.h>

#include <cmath>

#include "dsrl/core/error.h"
#include "dsrl/core/parallel.h"
#include "dsrl/env/rollout.h"

namespace dsrl::eval {

std::vector<Vector> evaluation_states(const task::Task& task, int points, std::uint64_t seed) {
  require(points >= 1, fmt::format("evaluate: points must be >= 1 (got {})", points));
  Rng rng(seed);
  std::vector<Vector> states(points, Vector(task.state_dim()));
  for (Vector& s : states) task.initial().sample(rng, s);
  return states;
}

EvaluationResult evaluate(const env::Env& prototype, const env::PolicyFactory& policy,
                          const EvaluationConfig& config) {
  return evaluate_states(prototype, policy,
                         evaluation_states(prototype.task(), config.points, config.seed), config);
}

EvaluationResult evaluate_states(const env::Env& prototype, const env::PolicyFactory& policy,
                                 const std::vector<Vector>& states,
                                 const EvaluationConfig& config) {
  require(!states.empty(), "evaluate: no initial states");
  require(config.threads >= 1,
          fmt::format("evaluate: threads must be >= 1 (got {})", config.threads));
  require(config.confidence > 0.0 && config.confidence < 1.0,
          fmt::format("evaluate: confidence must be in (0, 1) (got {})", config.confidence));
  require(static_cast<bool>(policy), "evaluate: no policy factory");
  const int n = static_cast<int>(states.size());
  const int batches = (n + kEvaluationBatch - 1) / kEvaluationBatch;
  std::vector<env::EpisodeSummary> episodes(n);

  struct Scratch {
    std::vector<env::Env> envs;
    env::RolloutScratch rollout;
  };
  parallel_for_index(
      batches, config.threads,
      // Allocated once per thread, reused by every batch.
      [&] {
        std::vector<env::Env> envs(std::min(n, kEvaluationBatch), prototype);
        const int size = static_cast<int>(envs.size());
        return Scratch{std::move(envs), env::RolloutScratch(prototype, size)};
      },
      [&](Scratch& scratch, int b) {
        const int begin = b * kEvaluationBatch;
        const int count = std::min(n, begin + kEvaluationBatch) - begin;
        // One policy object per batch: a policy's own state (a tie-breaking generator) then
        // depends on the batch only, not on which thread took it.
        std::unique_ptr<env::Policy> controller = policy();
        require(controller != nullptr, "evaluate: the policy factory returned no policy");
        env::rollout_batch(scratch.envs, *controller,
                           std::span<const Vector>(states).subspan(begin, count),
                           std::span<env::EpisodeSummary>(episodes).subspan(begin, count),
                           scratch.rollout);
      });

  return summarize(std::move(episodes), prototype.deadline(), config);
}

EvaluationResult summarize(std::vector<env::EpisodeSummary> episodes, int deadline,
                           const EvaluationConfig& config) {
  require(!episodes.empty(), "evaluate: no episodes");
  require(config.confidence > 0.0 && config.confidence < 1.0,
          fmt::format("evaluate: confidence must be in (0, 1) (got {})", config.confidence));
  const int n = static_cast<int>(episodes.size());
  EvaluationResult r;
  r.points = n;
  r.deadline = deadline;
  double reach_steps = 0.0, returns = 0.0, returns_to_reach = 0.0;
  for (const env::EpisodeSummary& e : episodes) {
    returns += e.episode_return;
    returns_to_reach += e.return_to_reach;
    if (e.reach_step) {
      ++r.reached;
      reach_steps += *e.reach_step;
    }
    switch (classify(e)) {
      case Outcome::deadline_safe: ++r.deadline_safe; break;
      case Outcome::collision: ++r.collided; break;
      case Outcome::failure: ++r.failed; break;
      case Outcome::miss: ++r.missed; break;
    }
  }
  r.ds_rate = static_cast<double>(r.deadline_safe) / n;
  r.ci = binomial_interval(r.deadline_safe, n, config.confidence, config.interval);
  r.reach_rate = static_cast<double>(r.reached) / n;
  r.collision_rate = static_cast<double>(r.collided) / n;
  r.failure_rate = static_cast<double>(r.failed) / n;
  r.miss_rate = static_cast<double>(r.missed) / n;
  if (r.reached > 0) r.mean_reach_step = reach_steps / r.reached;
  r.mean_return = returns / n;
  r.mean_return_to_reach = returns_to_reach / n;
  if (config.keep_episodes) r.episodes = std::move(episodes);
  return r;
}

Outcome classify(const env::EpisodeSummary& episode) {
  if (episode.deadline_safe) return Outcome::deadline_safe;
  if (episode.collision_step) return Outcome::collision;
  if (episode.failure_step) return Outcome::failure;
  return Outcome::miss;
}

const char* outcome_name(Outcome outcome) {
  switch (outcome) {
    case Outcome::deadline_safe: return "deadline-safe";
    case Outcome::collision: return "collision";
    case Outcome::failure: return "failure";
    case Outcome::miss: return "miss";
  }
  return "?";
}

void write_episodes_csv(std::ostream& out, const std::vector<Vector>& states,
                        const std::vector<env::EpisodeSummary>& episodes) {
  require(states.size() == episodes.size(),
          "write_episodes_csv: {} states but {} episodes", states.size(), episodes.size());
  require(!states.empty(), "write_episodes_csv: no episodes");
  const auto dim = states.front().size();
  out << "index";
  for (Eigen::Index k = 0; k < dim; ++k) out << ",x0_" << (k + 1);
  out << ",outcome,reach_step,collision_step,failure_step,return\n";
  auto step = [](const std::optional<int>& k) { return k ? std::to_string(*k) : std::string(); };
  for (std::size_t i = 0; i < states.size(); ++i) {
    require(states[i].size() == dim, "write_episodes_csv: state {} has size {}, not {}", i,
            states[i].size(), dim);
    const env::EpisodeSummary& e = episodes[i];
    out << i;
    for (Eigen::Index k = 0; k < dim; ++k) out << fmt::format(",{:.17g}", states[i](k));
    out << ',' << outcome_name(classify(e)) << ',' << step(e.reach_step) << ','
        << step(e.collision_step) << ',' << step(e.failure_step) << ','
        << fmt::format("{:.17g}", e.episode_return) << '\n';
  }
}

}  // namespace dsrl::eval
