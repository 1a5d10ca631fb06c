#include "dsrl/eval/discrete_witness.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <thread>
#include <unordered_set>

#include "dsrl/core/error.h"
#include "dsrl/env/rollout.h"
#include "dsrl/env/env.h"
#include "dsrl/plant/plant.h"
#include "optimal_internal.h"

namespace dsrl::eval {

void DiscreteWitnessConfig::validate() const {
  require(!deadline || *deadline >= 1, "witness search: deadline must be >= 1, got {}",
          deadline.value_or(0));
  require(beam_width >= 1, fmt::format("witness search: beam_width must be >= 1, got {}", beam_width));
  require(lookahead >= 0, fmt::format("witness search: lookahead must be >= 0, got {}", lookahead));
  require(std::isfinite(cell) && cell > 0.0,
          fmt::format("witness search: cell must be > 0, got {}", cell));
  require(threads >= 1, fmt::format("witness search: threads must be >= 1, got {}", threads));
}

bool replay_is_deadline_safe(const task::Task& task, int deadline, const Eigen::Ref<const Vector>& s0,
                             const std::vector<int>& actions) {
  require(static_cast<int>(actions.size()) == deadline,
          fmt::format("replay: {} actions for a deadline of {}", actions.size(), deadline));
  env::Env env = detail::judging_env(task, deadline, reward::RewardKind::ds_pac);
  return env::replay(env, s0, std::span<const int>(actions)).deadline_safe;
}

namespace {

// Precomputed pieces of a linear plant: Ad^k and G_k = sum_{j<k} Ad^j Bd for k = 0..horizon, and
// the reachability radii R_k.
struct LinearModel {
  std::vector<Matrix> power;  // Ad^k
  std::vector<Matrix> gain;   // G_k
  std::vector<double> radius;
};

std::optional<LinearModel> linear_model(const task::Task& task, int horizon) {
  const auto* linear = dynamic_cast<const plant::LinearPlant*>(&task.plant());
  if (linear == nullptr) return std::nullopt;
  LinearModel m;
  const int n = task.state_dim();
  m.power.assign(horizon + 1, Matrix::Identity(n, n));
  m.gain.assign(horizon + 1, Matrix::Zero(n, task.actions().dim()));
  m.radius.assign(horizon + 1, 0.0);
  for (int k = 1; k <= horizon; ++k) {
    m.power[k] = linear->Ad() * m.power[k - 1];
    const Matrix term = m.power[k - 1] * linear->Bd();  // Ad^(k-1) Bd
    m.gain[k] = m.gain[k - 1] + term;
    double largest = 0.0;
    for (const Vector& u : task.actions().actions()) largest = std::max(largest, (term * u).norm());
    m.radius[k] = m.radius[k - 1] + largest;
  }
  return m;
}

// A ball's radius, or half the diagonal of a bounded box target: every target point is within it
// of c. Sets without a centre use their exact distance instead (cannot_reach).
double target_radius(const Region& target) {
  if (!target.has_center()) return 0.0;
  if (target.is_ball()) return target.ball().radius();
  return target.bounding_box().half_width().norm();
}

struct Node {
  Vector state;
  int parent = -1;
  int action = -1;
  int reach_step = 0;  // 0: not reached yet
  double score = 0.0;  // lower is better
};

class Search {
 public:
  Search(const task::Task& task, const DiscreteWitnessConfig& config)
      : task_(task),
        config_(config),
        deadline_(config.deadline.value_or(task.deadline())),
        model_(linear_model(task, deadline_)),
        centre_(task.target().has_center() ? task.target().center() : Vector()),
        radius_(target_radius(task.target())),
        free_(task.state_dim()),
        probe_(task.state_dim()) {}

  DiscreteWitness run(const Eigen::Ref<const Vector>& s0) {
    DiscreteWitness out;
    out.initial_state = s0;
    if (cannot_reach(s0, deadline_)) {
      out.status = WitnessStatus::unreachable;
      return out;
    }
    // levels_[t] holds the beam after t steps; parents index into levels_[t - 1].
    std::vector<std::vector<Node>> levels(deadline_ + 1);
    levels[0].push_back(Node{s0, -1, -1, 0, 0.0});
    const auto& actions = task_.actions().actions();
    Vector next(task_.state_dim());
    std::vector<Node> children;
    std::unordered_set<std::uint64_t> seen;
    for (int t = 1; t <= deadline_; ++t) {
      children.clear();
      const auto& beam = levels[t - 1];
      for (int p = 0; p < static_cast<int>(beam.size()); ++p) {
        for (int a = 0; a < static_cast<int>(actions.size()); ++a) {
          ++out.expansions;
          if (task_.plant().step(beam[p].state, actions[a], next) != plant::StepStatus::ok) continue;
          if (!task_.within_limits(next) || task_.in_unsafe(next)) continue;
          Node child{next, p, a, beam[p].reach_step, 0.0};
          if (child.reach_step == 0 && task_.target().contains(next)) child.reach_step = t;
          if (child.reach_step > 0) {
            child.score = -unsafe_margin(next);  // reached: stay as far from unsafe as possible
          } else {
            if (cannot_reach(next, deadline_ - t)) {
              ++out.pruned;
              continue;
            }
            child.score = lookahead_score(next, deadline_ - t, out.expansions);
          }
          children.push_back(std::move(child));
        }
      }
      // Reached nodes first, then by score; the index breaks ties so the order is deterministic.
      std::vector<int> order(children.size());
      for (int i = 0; i < static_cast<int>(order.size()); ++i) order[i] = i;
      std::sort(order.begin(), order.end(), [&](int i, int j) {
        const bool ri = children[i].reach_step > 0;
        const bool rj = children[j].reach_step > 0;
        if (ri != rj) return ri;
        if (children[i].score != children[j].score) return children[i].score < children[j].score;
        return i < j;
      });
      seen.clear();
      auto& level = levels[t];
      for (int i : order) {
        if (static_cast<int>(level.size()) == config_.beam_width) break;
        if (!seen.insert(cell_key(children[i])).second) continue;
        level.push_back(std::move(children[i]));
      }
      if (level.empty()) return out;  // every continuation collided, failed or was pruned
    }
    const auto& last = levels[deadline_];
    if (last.front().reach_step == 0) return out;
    // Walk the parents back from the best reached node.
    out.actions.assign(deadline_, 0);
    int index = 0;
    for (int t = deadline_; t >= 1; --t) {
      out.actions[t - 1] = levels[t][index].action;
      index = levels[t][index].parent;
    }
    out.reach_step = last.front().reach_step;
    if (replay_is_deadline_safe(task_, deadline_, s0, out.actions)) {
      out.status = WitnessStatus::witness;
    } else {
      out.actions.clear();
      out.reach_step.reset();
    }
    return out;
  }

 private:
  // True when the linear bound shows that no action sequence of `remaining` steps from x enters
  // the target. Always false for nonlinear plants (no bound).
  bool cannot_reach(const Eigen::Ref<const Vector>& x, int remaining) const {
    // An expression set's g(x) is not a distance: no bound to prune by.
    if (!model_ || !task_.target().has_euclidean_distance()) return false;
    for (int k = 1; k <= remaining; ++k) {
      // x_k lies within radius[k] of Ad^k x; the target is out of reach if it is farther away.
      if (task_.target().has_center()) {
        if ((model_->power[k] * x - centre_).norm() - model_->radius[k] <= radius_) return false;
      } else if (task_.target().distance(model_->power[k] * x) <= model_->radius[k]) {
        return false;
      }
    }
    return true;
  }

  double unsafe_margin(const Vector& x) const {
    double margin = std::numeric_limits<double>::infinity();
    for (const Region& u : task_.unsafe()) margin = std::min(margin, u.signed_distance(x));
    return std::isfinite(margin) ? margin : 0.0;
  }

  // The smallest signed distance to the target along constant-action continuations of up to
  // `lookahead` steps (and the current state itself).
  double lookahead_score(const Vector& x, int remaining, std::int64_t& expansions) {
    const Region& target = task_.target();
    double best = target.signed_distance(x);
    const int horizon = std::min(config_.lookahead, remaining);
    const auto& actions = task_.actions().actions();
    if (model_) {
      for (int k = 1; k <= horizon; ++k) {
        free_ = model_->power[k] * x;
        for (const Vector& u : actions) {
          probe_ = free_ + model_->gain[k] * u;
          best = std::min(best, target.signed_distance(probe_));
        }
      }
      expansions += static_cast<std::int64_t>(horizon) * static_cast<std::int64_t>(actions.size());
      return best;
    }
    for (const Vector& u : actions) {
      probe_ = x;
      for (int k = 1; k <= horizon; ++k) {
        ++expansions;
        if (task_.plant().step(probe_, u, free_) != plant::StepStatus::ok) break;
        if (!task_.within_limits(free_)) break;
        probe_.swap(free_);
        best = std::min(best, target.signed_distance(probe_));
      }
    }
    return best;
  }

  std::uint64_t cell_key(const Node& node) const {
    const Box& box = task_.observation_box();
    std::uint64_t h = node.reach_step > 0 ? 0x9E3779B97F4A7C15ULL : 0;
    for (int i = 0; i < task_.state_dim(); ++i) {
      const double scaled = (node.state[i] - box.center()[i]) / box.half_width()[i];
      const auto c = static_cast<std::int64_t>(std::floor(scaled / config_.cell));
      h ^= static_cast<std::uint64_t>(c) + 0x9E3779B97F4A7C15ULL + (h << 6) + (h >> 2);
    }
    return h;
  }

  const task::Task& task_;
  const DiscreteWitnessConfig& config_;
  int deadline_;
  std::optional<LinearModel> model_;
  Vector centre_;
  double radius_;
  Vector free_, probe_;
};

}  // namespace

DiscreteWitness find_discrete_witness(const task::Task& task, const Eigen::Ref<const Vector>& s0,
                                      const DiscreteWitnessConfig& config) {
  config.validate();
  require(task.actions().is_discrete(),
          fmt::format("witness search: task '{}' has continuous actions", task.name()));
  require(s0.size() == task.state_dim(),
          fmt::format("witness search: initial state has {} entries, the task's state {}", s0.size(),
                      task.state_dim()));
  require(s0.allFinite(), "witness search: initial state is not finite");
  Search search(task, config);
  return search.run(s0);
}

DiscreteWitnessResult find_discrete_witnesses(const task::Task& task,
                                              const std::vector<Vector>& states,
                                              const DiscreteWitnessConfig& config) {
  config.validate();
  require(task.actions().is_discrete(),
          fmt::format("witness search: task '{}' has continuous actions", task.name()));
  for (const Vector& s0 : states) {
    require(s0.size() == task.state_dim() && s0.allFinite(),
            fmt::format("witness search: an initial state has {} entries or is not finite (the "
                        "task's state has {})",
                        s0.size(), task.state_dim()));
  }
  DiscreteWitnessResult result;
  result.task = task.name();
  result.deadline = config.deadline.value_or(task.deadline());
  result.points = static_cast<int>(states.size());
  result.results.resize(states.size());
  // Each state is searched on its own; a task copy per thread (plants keep scratch space).
  const int threads = std::min<int>(config.threads, std::max<int>(1, result.points));
  auto work = [&](int first) {
    const task::Task local(task);
    for (int i = first; i < result.points; i += threads) {
      result.results[i] = find_discrete_witness(local, states[i], config);
    }
  };
  if (threads == 1) {
    work(0);
  } else {
    std::vector<std::thread> pool;
    for (int w = 0; w < threads; ++w) pool.emplace_back(work, w);
    for (auto& th : pool) th.join();
  }
  for (const auto& r : result.results) {
    if (r.status == WitnessStatus::witness) ++result.witnesses;
    if (r.status == WitnessStatus::unreachable) ++result.certified_unreachable;
  }
  if (result.points > 0) {
    result.p_star_lo = static_cast<double>(result.witnesses) / result.points;
    result.p_star_hi = 1.0 - static_cast<double>(result.certified_unreachable) / result.points;
  }
  return result;
}

}  // namespace dsrl::eval
