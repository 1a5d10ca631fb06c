// The driver of the optimal-rate bracket: per initial state, the relaxation's certificate (linear
// plants) and then the shooting search from structured and random starts; over states, the
// thread pool and the rates. The two searches are in optimal_relaxation.cpp and
// optimal_shooting.cpp.

#include "dsrl/eval/optimal.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "dsrl/core/error.h"
#include "dsrl/core/parallel.h"
#include "dsrl/env/rollout.h"
#include "dsrl/env/env.h"
#include "optimal_internal.h"

namespace dsrl::eval {

namespace {

using detail::Clock;
using detail::descend;
using detail::LinearRelaxation;
using detail::Shooter;
using detail::StartOutcome;
using detail::check_budget;

void check_task(const task::Task& task) {
  require(!task.actions().is_discrete(),
          fmt::format("optimal: task '{}' has discrete actions; the bracket needs a box of "
                      "actions (use the discrete witness search for discrete tasks)",
                      task.name()));
}

int resolve_deadline(const task::Task& task, const std::optional<int>& deadline) {
  require(!deadline || *deadline >= 1, "optimal: deadline must be >= 1 (got {})", deadline.value_or(0));
  return deadline.value_or(task.deadline());
}

constexpr const char* kTrivialUpperBound = "hi: 1 (no sound bound for nonlinear plants)";

std::string method_text(bool linear, const Region& target) {
  if (linear) {
    std::string text =
        "lo: shooting witness (projected gradient on hinge penalties, QP seeds, random "
        "restarts) replayed through env semantics; hi: convex relaxation ignoring unsafe sets "
        "(box-constrained QP per k <= T, Frank-Wolfe certificate)";
    const auto members = target.members();
    if (std::any_of(members.begin(), members.end(), [](const Region& m) { return m.is_half_space(); })) {
      text += "; a half-space target is a linear constraint, decided exactly";
    }
    if (!target.has_euclidean_distance()) {
      text += "; an expression set in the target is not convex, so no state is ruled out (hi = 1)";
    }
    if (target.is_union()) text += "; a union target is ruled out only where every member is";
    return text;
  }
  return std::string("lo: shooting witness (projected gradient, finite-difference step Jacobians + "
                     "adjoint, random restarts) replayed through env semantics; ") +
         kTrivialUpperBound;
}

}  // namespace

nlohmann::json to_json(const OptimalResult& r) {
  return {{"task", r.task},
          {"deadline", r.deadline},
          {"p_star_lo", r.p_star_lo},
          {"p_star_hi", r.p_star_hi},
          {"points", r.points},
          {"witnesses", r.witnesses},
          {"certified_unreachable", r.certified_unreachable},
          {"undecided", r.points - r.witnesses - r.certified_unreachable},
          {"ci95", {r.ci95.lo, r.ci95.hi}},
          {"method", r.method}};
}

void count_bracket(OptimalResult& result, double confidence) {
  require(result.points >= 1 && result.per_point.size() == static_cast<std::size_t>(result.points),
          "optimal: the bracket has no per-state results to count");
  result.witnesses = 0;
  result.certified_unreachable = 0;
  for (const PointResult& p : result.per_point) {
    result.witnesses += p.status == PointStatus::witness;
    result.certified_unreachable += p.status == PointStatus::unreachable;
  }
  const double n = result.points;
  result.p_star_lo = result.witnesses / n;
  result.p_star_hi = 1.0 - result.certified_unreachable / n;
  result.ci95 = {wilson_interval(result.witnesses, result.points, confidence).lo,
                 wilson_interval(result.points - result.certified_unreachable, result.points,
                                 confidence)
                     .hi};
}

void add_upper_bound_method(OptimalResult& result, const std::string& text) {
  const std::string trivial = kTrivialUpperBound;
  const std::size_t at = result.method.find(trivial);
  if (at != std::string::npos)
    result.method.replace(at, trivial.size(), "hi: " + text);
  else
    result.method += "; hi also: " + text;
}

SearchBudget SearchBudget::combine(const SearchBudget& other) const {
  return {std::min(max_iterations, other.max_iterations), std::min(max_starts, other.max_starts),
          std::min(max_seconds, other.max_seconds)};
}

std::string to_string(PointStatus status) {
  switch (status) {
    case PointStatus::witness: return "witness";
    case PointStatus::unreachable: return "unreachable";
    case PointStatus::undecided: return "undecided";
  }
  return "undecided";
}

std::optional<int> replay_deadline_safe(const task::Task& task, int deadline, const Vector& s0,
                                        const std::vector<Vector>& actions) {
  require(deadline >= 1, fmt::format("replay: deadline must be >= 1 (got {})", deadline));
  require(static_cast<int>(actions.size()) >= deadline,
          fmt::format("replay: {} actions for deadline {}", actions.size(), deadline));
  for (int j = 0; j < deadline; ++j)
    require(actions[j].size() == task.actions().dim(),
            fmt::format("replay: action {} has {} entries, the task takes {}", j + 1,
                        actions[j].size(), task.actions().dim()));
  env::Env env = detail::judging_env(task, deadline);
  const env::EpisodeSummary summary = env::replay(env, s0, std::span<const Vector>(actions));
  if (!summary.deadline_safe) return std::nullopt;
  return summary.reach_step;
}

PointResult bracket_point(const task::Task& task, int deadline, const Vector& s0, Rng& rng,
                          const SearchBudget& budget) {
  check_task(task);
  check_budget(budget);
  require(deadline >= 1, "optimal: deadline must be >= 1 (got {})", deadline);
  require(s0.size() == task.state_dim() && s0.allFinite(),
          fmt::format("optimal: initial state must have {} finite entries", task.state_dim()));
  const Clock::time_point stop = detail::stop_time(budget);
  PointResult result;
  result.initial_state = s0;
  Shooter shooter(task, deadline, s0);
  const detail::Starts starts = detail::structured_starts(shooter, task, s0, rng, result);
  if (result.status == PointStatus::unreachable) return result;
  detail::run_starts(shooter, task, s0, starts, rng, budget, stop, result);
  return result;
}

namespace detail {

void check_budget(const SearchBudget& budget) {
  require(budget.max_iterations >= 1,
          fmt::format("search budget: max_iterations must be >= 1 (got {})", budget.max_iterations));
  require(budget.max_starts >= 1,
          fmt::format("search budget: max_starts must be >= 1 (got {})", budget.max_starts));
  require(budget.max_seconds > 0.0,
          fmt::format("search budget: max_seconds must be > 0 (got {})", budget.max_seconds));
}

Clock::time_point stop_time(const SearchBudget& budget) {
  return std::isfinite(budget.max_seconds)
             ? Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                  std::chrono::duration<double>(budget.max_seconds))
             : Clock::time_point::max();
}

Starts structured_starts(Shooter& shooter, const task::Task& task, const Vector& s0, Rng& rng,
                         PointResult& result) {
  // Linear plants get QP seeds aimed at the first steps the relaxation allows (at each member of
  // a union target); other plants, and episodes that only need to stay safe, greedy rollouts.
  Starts starts;
  const int deadline = shooter.deadline();
  const plant::LinearPlant* linear = shooter.linear();
  if (linear && !shooter.reached()) {
    const LinearRelaxation relaxation(*linear, task, deadline, s0);
    const int k_first = relaxation.first_unrefuted_step(&result.iterations);
    result.first_relaxed_step = k_first;
    if (k_first == 0) {
      result.status = PointStatus::unreachable;
      return starts;
    }
    std::vector<int> aims = {k_first, std::min(deadline, k_first + 2), deadline,
                             (k_first + deadline) / 2};
    for (size_t i = 0; i < aims.size(); ++i) {
      if (std::find(aims.begin(), aims.begin() + static_cast<long>(i), aims[i]) !=
          aims.begin() + static_cast<long>(i))
        continue;
      for (int member = 0; member < static_cast<int>(task.target().members().size()); ++member) {
        if (task.target().members()[static_cast<std::size_t>(member)].is_expression()) continue;  // no convex aim
        starts.seeds.emplace_back(aims[i], shooter.to_z(relaxation.seed(aims[i], member, *linear)));
      }
    }
    starts.k_random_low = k_first;
    return starts;
  }
  const auto aim = [&](int k) { return shooter.reached() ? shooter.no_aim() : k; };
  starts.seeds.emplace_back(aim(deadline), shooter.greedy_seed(1, 0, rng));
  starts.seeds.emplace_back(aim(std::max(1, (2 * deadline + 2) / 3)), shooter.greedy_seed(3, 0, rng));
  starts.seeds.emplace_back(aim(std::max(1, deadline / 2)), shooter.greedy_seed(5, 0, rng));
  starts.k_random_low = linear ? 1 : std::max(1, deadline / 3);
  return starts;
}

void run_starts(Shooter& shooter, const task::Task& task, const Vector& s0, const Starts& starts,
                Rng& rng, const SearchBudget& budget, Clock::time_point stop, PointResult& result) {
  const int deadline = shooter.deadline();
  for (int start = 0; start < budget.max_starts; ++start) {
    if (Clock::now() > stop) break;
    int k = 0;
    Vector z;
    if (start < static_cast<int>(starts.seeds.size())) {
      k = starts.seeds[start].first;
      z = starts.seeds[start].second;
    } else {
      k = starts.k_random_low +
          static_cast<int>(rng.uniform_index(deadline - starts.k_random_low + 1));
      if (shooter.reached()) k = shooter.no_aim();
      if (shooter.linear()) {
        z.resize(shooter.size());
        for (Eigen::Index i = 0; i < z.size(); ++i) z[i] = rng.uniform(-1.0, 1.0);
      } else {
        // Random sequences mostly diverge on plants that escape in finite time; randomised
        // greedy rollouts stay bounded and still differ from start to start.
        z = shooter.greedy_seed(1 + static_cast<int>(rng.uniform_index(6)), 8, rng);
      }
    }
    ++result.starts;
    const StartOutcome outcome = descend(shooter, task, s0, z, k, budget.max_iterations, stop,
                                         &result.actions, &result.reach_step);
    result.iterations += outcome.iterations;
    if (outcome.success) {
      result.status = PointStatus::witness;
      return;
    }
  }
}

env::Env judging_env(const task::Task& task, int deadline, reward::RewardKind reward) {
  env::EnvConfig config;
  config.reward = reward;
  config.observation = env::ObservationKind::plain;
  config.deadline = deadline;
  return env::Env(task, config);
}

bool replay_stays_safe(const task::Task& task, int deadline, const Vector& s0,
                       const std::vector<Vector>& actions) {
  env::Env env = judging_env(task, deadline);
  const env::EpisodeSummary summary = env::replay(env, s0, std::span<const Vector>(actions));
  return !summary.collision_step && !summary.failure_step && summary.steps == deadline;
}

}  // namespace detail

OptimalResult optimal_bracket(const task::Task& task, const OptimalConfig& config) {
  check_task(task);
  check_budget(config.budget);
  require(config.points >= 1, fmt::format("optimal: points must be >= 1 (got {})", config.points));
  require(config.threads >= 1,
          fmt::format("optimal: threads must be >= 1 (got {})", config.threads));
  const int deadline = resolve_deadline(task, config.deadline);

  Rng master(config.seed);
  std::vector<Vector> states(config.points, Vector(task.state_dim()));
  for (Vector& s : states) task.initial().sample(master, s);
  std::vector<Rng> generators;
  generators.reserve(config.points);
  for (int i = 0; i < config.points; ++i) generators.push_back(master.split());

  OptimalResult result;
  result.task = task.name();
  result.deadline = deadline;
  result.points = config.points;
  result.per_point.resize(config.points);
  parallel_for_index(
      config.points, config.threads, [] { return 0; },
      [&](int, int i) {
        result.per_point[i] = bracket_point(task, deadline, states[i], generators[i], config.budget);
      });

  count_bracket(result, config.confidence);
  result.method =
      method_text(dynamic_cast<const plant::LinearPlant*>(&task.plant()) != nullptr, task.target());
  return result;
}

}  // namespace dsrl::eval
