// The shield's step rule (shield.h, docs/SHIELD.md). Every plan the shield keeps has passed its
// own check (plan_safe or controller_rollout) under the judging task, so the invariant "the
// fallback is deadline-safe from the current state" does not rest on the witness search.

#include "dsrl/shield/shield.h"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <ctime>

#include "dsrl/core/error.h"
#include "dsrl/eval/witness.h"
#include "shield_internal.h"

namespace dsrl::shield {

namespace {

using Clock = std::chrono::steady_clock;

double thread_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

void require_euclidean(const Region& region, const char* what) {
  require(region.has_euclidean_distance(),
          fmt::format("--margin: the {} is an expression set, which has no Euclidean margin", what));
}

Box grown_box(const Box& box, double margin) {
  return Box::with_infinite_bounds(box.low().array() - margin, box.high().array() + margin, "unsafe box");
}

Polytope moved_polytope(const Polytope& p, double margin) {
  Vector b = p.b();
  for (Eigen::Index i = 0; i < b.size(); ++i) b[i] += margin * p.A().row(i).norm();
  return Polytope(p.A(), b, "polytope");
}

Region grown(const Region& region, double margin) {
  std::vector<Region> out;
  for (const Region& m : region.members()) {
    switch (m.kind()) {
      case Region::Kind::ball:
        out.emplace_back(Ball(m.ball().center(), m.ball().radius() + margin));
        break;
      case Region::Kind::box: out.emplace_back(grown_box(m.box(), margin)); break;
      case Region::Kind::half_space: {
        const HalfSpace& h = m.half_space();
        out.emplace_back(HalfSpace(h.a(), h.b() + margin * h.a().norm()));
        break;
      }
      case Region::Kind::coordinate_ball: {
        const CoordinateBall& c = m.coordinate_ball();
        out.emplace_back(CoordinateBall(c.dims(), c.center(), c.radius() + margin, c.dim()));
        break;
      }
      case Region::Kind::polytope: out.emplace_back(moved_polytope(m.polytope(), margin)); break;
      case Region::Kind::expression:
      case Region::Kind::set_union: DSRL_ASSERT(false);
    }
  }
  return Region::union_of(std::move(out));
}

// The members that keep points at depth >= margin; none left empties the target.
std::optional<Region> shrunk(const Region& region, double margin) {
  std::vector<Region> out;
  for (const Region& m : region.members()) {
    switch (m.kind()) {
      case Region::Kind::ball:
        if (m.ball().radius() > margin) out.emplace_back(Ball(m.ball().center(), m.ball().radius() - margin));
        break;
      case Region::Kind::box: {
        const Box& b = m.box();
        if ((b.high() - b.low()).minCoeff() >= 2.0 * margin)
          out.emplace_back(Box::with_infinite_bounds(b.low().array() + margin, b.high().array() - margin));
        break;
      }
      case Region::Kind::half_space: {
        const HalfSpace& h = m.half_space();
        out.emplace_back(HalfSpace(h.a(), h.b() - margin * h.a().norm()));
        break;
      }
      case Region::Kind::coordinate_ball: {
        const CoordinateBall& c = m.coordinate_ball();
        if (c.radius() > margin) out.emplace_back(CoordinateBall(c.dims(), c.center(), c.radius() - margin, c.dim()));
        break;
      }
      case Region::Kind::polytope: out.emplace_back(moved_polytope(m.polytope(), -margin)); break;
      case Region::Kind::expression:
      case Region::Kind::set_union: DSRL_ASSERT(false);
    }
  }
  if (out.empty()) return std::nullopt;
  return Region::union_of(std::move(out));
}

}  // namespace

eval::SearchBudget parse_budget(std::string_view text) {
  const std::string s(text);
  std::string number = s;
  double unit = 0.0;  // 0: iterations
  if (s.size() > 2 && s.ends_with("ms")) {
    number = s.substr(0, s.size() - 2);
    unit = 1e-3;
  } else if (s.size() > 1 && s.ends_with("s")) {
    number = s.substr(0, s.size() - 1);
    unit = 1.0;
  }
  const std::optional<double> parsed = detail::finite_number(number);
  const double value = parsed.value_or(0.0);
  require(value > 0.0 && (unit > 0.0 || value == std::floor(value)),
          "--shield-budget '{}': expected iterations N >= 1, or a time like 5ms or 0.01s (> 0)", text);
  eval::SearchBudget budget = ShieldConfig{}.step_budget;
  if (unit > 0.0) {
    budget.max_seconds = value * unit;
  } else {
    require(value <= 1e9, "--shield-budget '{}': too many iterations", text);
    budget.max_iterations = static_cast<int>(value);
    budget.max_starts = 1;
  }
  return budget;
}

task::Task conservative_task(const task::Task& task, double margin) {
  require(std::isfinite(margin) && margin >= 0.0, "--margin must be >= 0 (got {})", margin);
  if (margin == 0.0) return task;
  require_euclidean(task.target(), "target");
  for (const Region& u : task.unsafe()) require_euclidean(u, "unsafe set");
  task::TaskDefinition d = task.definition();
  // The judging task's STL spec is derived from its own sets.
  d.spec.clear();
  d.unsafe.clear();
  std::optional<Region> target = shrunk(task.target(), margin);
  require(target.has_value(), "--margin {} empties the target of task '{}'", margin, task.name());
  d.target = std::move(target);
  for (const Region& u : task.unsafe()) d.unsafe.push_back(grown(u, margin));
  Vector low = task.initial().low(), high = task.initial().high();
  if (task.state_limit()) {
    const Box& limit = *task.state_limit();
    require((limit.high() - limit.low()).minCoeff() >= 2.0 * margin,
            "--margin {} empties the state limit of task '{}'", margin, task.name());
    d.state_limit = Box(limit.low().array() + margin, limit.high().array() - margin, "state limit");
    low = low.cwiseMax(d.state_limit->low());
    high = high.cwiseMin(d.state_limit->high());
    require((high - low).minCoeff() >= 0.0,
            "--margin {} leaves no initial state of task '{}' inside the state limit", margin, task.name());
  }
  d.initial = Box(low, high, "initial");
  return task::Task(std::move(d));
}

const char* to_string(Check check) {
  switch (check) {
    case Check::controller: return "controller";
    case Check::fallback: return "fallback";
    case Check::search: return "search";
    case Check::rejected: return "rejected";
    case Check::pass: return "pass";
  }
  DSRL_ASSERT(false);
  return "";
}

const char* to_string(PlanSource source) {
  switch (source) {
    case PlanSource::given: return "given";
    case PlanSource::search: return "search";
    case PlanSource::controller: return "controller";
    case PlanSource::none: return "none";
  }
  DSRL_ASSERT(false);
  return "";
}

namespace {

const env::Env& continuous(const env::Env& prototype) {
  require(!prototype.discrete_actions(),
          "--shield: task '{}' has discrete actions; the shield needs continuous ones", prototype.task().name());
  return prototype;
}

}  // namespace

Shield::Shield(const env::Env& prototype, env::Policy& controller, ShieldConfig config)
    : model_(continuous(prototype)),
      judge_(conservative_task(prototype.task(), config.margin)),
      controller_(controller),
      config_(config),
      trial_(prototype),
      rollout_(prototype),
      plan_(static_cast<std::size_t>(prototype.deadline()), Vector::Zero(prototype.action_dim())),
      candidate_(plan_),
      observation_(prototype.observation_dim(), 1),
      proposal_(prototype.action_dim(), 1) {
  decision_.action = Vector::Zero(prototype.action_dim());
  for (const eval::SearchBudget* b : {&config_.initial_budget, &config_.step_budget}) {
    require(b->max_iterations >= 1 && b->max_starts >= 1 && b->max_seconds > 0.0,
            "--shield-budget: iterations and starts must be >= 1 and seconds > 0 (got {} iterations, {} "
            "starts, {} s)", b->max_iterations, b->max_starts, b->max_seconds);
  }
}

std::span<const Vector> Shield::plan() const {
  if (!guaranteed_) return {};
  return std::span<const Vector>(plan_).subspan(static_cast<std::size_t>(t_));
}

void Shield::sync(env::Env& env, const env::Env& episode) const { env.assign_episode(episode); }

// After env stepped: is the state it reached admissible, and does it reach the (judging) target?
bool Shield::judge_last(const env::Env& env, bool& reached) const {
  const env::EpisodeSummary& s = env.summary();
  if (s.collision_step || s.failure_step) return false;
  const Vector& x = env.state();
  if (!judge_.within_limits(x) || judge_.in_unsafe(x)) return false;
  if (!reached && judge_.target().contains(x)) reached = true;
  return true;
}

// The controller from env's current state for `steps` steps; its inputs go to actions[t..].
bool Shield::controller_rollout(env::Env& env, int steps, bool reached, std::vector<Vector>& actions) {
  for (int j = 0; j < steps; ++j) {
    observation_.col(0) = env.observation();
    controller_.act(observation_, proposal_);
    if (!proposal_.allFinite()) return false;
    const int at = env.t();
    env.step(proposal_.col(0));
    actions[static_cast<std::size_t>(at)] = env.last_input();
    if (!judge_last(env, reached)) return false;
  }
  return reached;
}

bool Shield::plan_safe(env::Env& env, std::span<const Vector> plan, bool reached) {
  for (const Vector& u : plan) {
    env.step(u);
    if (!judge_last(env, reached)) return false;
  }
  return reached;
}

PlanSource Shield::reset(const env::Env& episode, Rng& rng, std::optional<std::span<const Vector>> initial_plan) {
  require(episode.t() == 0 && !episode.episode_done(), "shield: reset needs an episode at its start (t = 0)");
  require(episode.deadline() == model_.deadline() && episode.task().state_dim() == model_.task().state_dim() &&
              episode.action_dim() == model_.action_dim() && episode.observation_dim() == model_.observation_dim(),
          "shield: the episode does not fit the shield's model");
  const int T = model_.deadline();
  started_ = true;
  t_ = 0;
  reached_ = false;
  guaranteed_ = false;
  PlanSource source = PlanSource::none;
  if (initial_plan) {
    const std::span<const Vector> given = *initial_plan;
    require(static_cast<int>(given.size()) == T, "shield: the initial plan has {} inputs, expected T = {}",
            given.size(), T);
    for (std::size_t j = 0; j < given.size(); ++j) {
      require(given[j].size() == model_.action_dim() && given[j].allFinite(),
              "shield: initial plan input {} must have {} finite entries", j, model_.action_dim());
      plan_[j] = given[j];
    }
    sync(trial_, episode);
    require(plan_safe(trial_, plan_, false), "shield: the initial plan is not deadline-safe from s_0");
    source = PlanSource::given;
  } else if (config_.search) {
    eval::WitnessQuery query;
    query.state = episode.state();
    query.steps_left = T;
    eval::PointResult r = eval::search_witness(judge_, query, rng, config_.initial_budget);
    if (r.status == eval::PointStatus::witness) {
      for (int j = 0; j < T; ++j) plan_[static_cast<std::size_t>(j)] = r.actions[static_cast<std::size_t>(j)];
      sync(trial_, episode);
      if (plan_safe(trial_, plan_, false)) source = PlanSource::search;
    }
  }
  if (source == PlanSource::none && !config_.search && !initial_plan) {
    sync(trial_, episode);
    if (controller_rollout(trial_, T, false, plan_)) source = PlanSource::controller;
  }
  guaranteed_ = source != PlanSource::none;
  return source;
}

const StepDecision& Shield::step(const env::Env& episode, Rng& rng) {
  const Clock::time_point start = Clock::now();
  const double cpu_start = thread_cpu_seconds();
  require(started_, "shield: call reset() before step()");
  require(!episode.episode_done(), "shield: the episode has ended");
  require(episode.t() == t_, "shield: the episode is at step {}, the shield at step {}", episode.t(), t_);
  const int T = model_.deadline();
  const int k = T - t_;
  // Reached is judged on the episode's own states: under a model mismatch they are the truth.
  if (t_ > 0 && !reached_ && judge_.target().contains(episode.state())) reached_ = true;
  observation_.col(0) = episode.observation();
  controller_.act(observation_, proposal_);
  decision_.action = proposal_.col(0);
  if (!guaranteed_) {
    decision_.check = Check::pass;
  } else {
    decision_.check = Check::rejected;
    if (proposal_.allFinite()) {
      sync(trial_, episode);
      trial_.step(decision_.action);
      bool reached = reached_;
      if (judge_last(trial_, reached)) {
        const std::size_t next = static_cast<std::size_t>(t_ + 1);
        const std::span<const Vector> shifted = std::span<const Vector>(plan_).subspan(next);
        if (k == 1) {
          if (reached) decision_.check = Check::controller;
        } else {
          rollout_.assign_episode(trial_);
          if (controller_rollout(rollout_, k - 1, reached, candidate_)) {
            std::swap(plan_, candidate_);
            decision_.check = Check::controller;
          } else {
            rollout_.assign_episode(trial_);
            if (plan_safe(rollout_, shifted, reached)) {
              decision_.check = Check::fallback;
            } else if (config_.search) {
              eval::WitnessQuery query;
              query.state = trial_.state();
              query.steps_left = k - 1;
              query.reached = reached;
              query.warm_start.assign(shifted.begin(), shifted.end());
              eval::PointResult r = eval::search_witness(judge_, query, rng, config_.step_budget);
              if (r.status == eval::PointStatus::witness) {
                rollout_.assign_episode(trial_);
                if (plan_safe(rollout_, r.actions, reached)) {
                  for (int j = 0; j < k - 1; ++j)
                    plan_[next + static_cast<std::size_t>(j)] = r.actions[static_cast<std::size_t>(j)];
                  decision_.check = Check::search;
                }
              }
            }
          }
        }
      }
      // The applied input is the one the model stepped with (clipped as the episode clips).
      if (decision_.check != Check::rejected) decision_.action = trial_.last_input();
    }
    if (decision_.check == Check::rejected) decision_.action = plan_[static_cast<std::size_t>(t_)];
  }
  ++t_;
  decision_.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  decision_.cpu_seconds = thread_cpu_seconds() - cpu_start;
  return decision_;
}

}  // namespace dsrl::shield
