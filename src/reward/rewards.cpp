// The rewards of docs/SEMANTICS.md §3. Each class keeps what it has paid so far (`paid_`), which
// is what a collision's reward is computed from, and, for the deadline-safe rewards, the running
// balance. The rewards with a per-step cost apply the termination rule (reward.h).

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cmath>

#include "dsrl/core/error.h"
#include "dsrl/plant/plant.h"
#include "dsrl/reward/reward.h"
#include "reward_internal.h"

namespace dsrl::reward {

namespace {

/// Eq. 16 (`ds`) and Eq. 19 (`ds-pac`); they differ only before the first reach and at failures.
class DeadlineSafeReward final : public CopyableReward<DeadlineSafeReward> {
 public:
  DeadlineSafeReward(bool pac, double reach_threshold, int deadline, const RewardParameters& p)
      : pac_(pac), deadline_(deadline), mu_(reach_threshold), reach_(p.reach_reward),
        fail_(p.fail_reward) {}

  RewardKind kind() const override { return pac_ ? RewardKind::ds_pac : RewardKind::ds; }
  double balance() const override { return balance_; }

  void reset(const Vector&) override {
    balance_ = paid_ = 0.0;
    reached_ = false;
    initial_distance_ = NAN;
  }

  double step(const Transition& tr) override {
    if (tr.t == 1) initial_distance_ = tr.previous_distance;
    double r = 0.0;
    if (tr.collision || tr.failure) {
      // ds-pac: the episode returns exactly R_fail. ds: what an episode that never reached gets,
      // the shaping sum d(s_0) - d(s_t).
      const double episode_return = pac_ ? fail_ : initial_distance_ - tr.distance;
      r = episode_return - paid_;
    } else if (!reached_ && tr.in_target) {
      reached_ = true;
      r = tr.t < deadline_ ? reach_ : reach_ - balance_;
      if (tr.t == deadline_) balance_ = 0.0;
    } else if (!reached_) {
      if (!pac_) {
        r = tr.previous_distance - tr.distance;
      } else {
        r = tr.t < deadline_ ? mu_ - tr.distance : fail_ - balance_;
      }
      balance_ += r;
    } else {
      // Equal instalments pay the balance back by the deadline.
      r = -balance_ / static_cast<double>(deadline_ - tr.t + 1);
      balance_ += r;
    }
    paid_ += r;
    return r;
  }

 private:
  bool pac_;
  int deadline_;
  double mu_, reach_, fail_;
  double balance_ = 0.0, paid_ = 0.0, initial_distance_ = NAN;
  bool reached_ = false;
};

/// Eq. 15: R_reach at t = T in the target, the potential difference d(s_{t-1}) - d(s_t) otherwise.
class PbrsReward final : public CopyableReward<PbrsReward> {
 public:
  PbrsReward(int deadline, double reach) : deadline_(deadline), reach_(reach) {}
  RewardKind kind() const override { return RewardKind::pbrs; }
  void reset(const Vector&) override {}
  double step(const Transition& tr) override {
    if (tr.t == deadline_ && tr.in_target && !tr.collision && !tr.failure) return reach_;
    return tr.previous_distance - tr.distance;
  }

 private:
  int deadline_;
  double reach_;
};

/// Eq. 14: R_reach at t = T in the target, 0 otherwise.
class EpisodicReward final : public CopyableReward<EpisodicReward> {
 public:
  EpisodicReward(int deadline, double reach) : deadline_(deadline), reach_(reach) {}
  RewardKind kind() const override { return RewardKind::episodic; }
  void reset(const Vector&) override {}
  double step(const Transition& tr) override {
    return tr.t == deadline_ && tr.in_target && !tr.collision && !tr.failure ? reach_ : 0.0;
  }

 private:
  int deadline_;
  double reach_;
};

/// Baseline 2: -d(s_t) - w_u * sum over unsafe sets of max(0, m - signed distance to the set).
/// Its floor: -D - w_u m (number of unsafe sets), D the largest d over the reward box; a step
/// that does not end the episode is outside every unsafe set, so its penalty is at most w_u m each.
class DistanceReward final : public CopyableReward<DistanceReward> {
 public:
  DistanceReward(const task::Task& task, int deadline, const RewardParameters& p)
      : unsafe_(task.unsafe()), weight_(p.unsafe_weight), margin_(p.unsafe_margin) {
    rule_.enabled = p.termination_penalty;
    rule_.deadline = deadline;
    require(task.target().has_euclidean_distance(),
            "reward 'distance': the target has an expression set, whose d(s) = max(0, g(s)) has no "
            "floor over the reward box (use ds, ds-pac, pbrs, episodic or stl)");
    rule_.floor = -task.target().max_distance_to_center(reward_box(task)) -
                  weight_ * margin_ * static_cast<double>(unsafe_.size());
  }
  RewardKind kind() const override { return RewardKind::distance; }
  std::optional<double> step_floor() const override {
    return rule_.enabled ? std::optional<double>(rule_.floor) : std::nullopt;
  }
  void reset(const Vector&) override {}
  double step(const Transition& tr) override {
    double penalty = 0.0;
    for (const Region& set : unsafe_) penalty += std::max(0.0, margin_ - set.signed_distance(*tr.state));
    return rule_.apply(-tr.distance - weight_ * penalty, tr);
  }

 private:
  std::vector<Region> unsafe_;
  double weight_, margin_;
  TerminationRule rule_;
};

/// Gymnasium Pendulum-v1's own reward: minus the cost of s_{t-1} and the torque applied. Its
/// floor is minus the largest cost: pi^2 + 0.1 max_speed^2 + 0.001 max_torque^2.
class NativePendulumReward final : public CopyableReward<NativePendulumReward> {
 public:
  NativePendulumReward(int deadline, const RewardParameters& p) {
    rule_.enabled = p.termination_penalty;
    rule_.deadline = deadline;
    constexpr double pi = 3.14159265358979323846;
    constexpr double speed = plant::PendulumPlant::kMaxSpeed, torque = plant::PendulumPlant::kMaxTorque;
    rule_.floor = -(pi * pi + 0.1 * speed * speed + 0.001 * torque * torque);
  }
  RewardKind kind() const override { return RewardKind::native; }
  std::optional<double> step_floor() const override {
    return rule_.enabled ? std::optional<double>(rule_.floor) : std::nullopt;
  }
  void reset(const Vector&) override {}
  double step(const Transition& tr) override {
    return rule_.apply(-plant::PendulumPlant::cost(*tr.previous_state, (*tr.action)[0]), tr);
  }

 private:
  TerminationRule rule_;
};

}  // namespace

std::string to_string(RewardKind kind) {
  switch (kind) {
    case RewardKind::ds: return "ds";
    case RewardKind::ds_pac: return "ds-pac";
    case RewardKind::pbrs: return "pbrs";
    case RewardKind::episodic: return "episodic";
    case RewardKind::distance: return "distance";
    case RewardKind::stl: return "stl";
    case RewardKind::native: return "native";
  }
  DSRL_ASSERT(false);
  return "";
}

std::string to_string(StlVariant variant) {
  switch (variant) {
    case StlVariant::prefix: return "prefix";
    case StlVariant::predicate: return "predicate";
    case StlVariant::prefix_normalized: return "prefix-normalized";
    case StlVariant::predicate_normalized: return "predicate-normalized";
  }
  DSRL_ASSERT(false);
  return "";
}

std::vector<std::string> stl_variant_names() {
  return {"prefix", "predicate", "prefix-normalized", "predicate-normalized"};
}

StlVariant parse_stl_variant(std::string_view name) {
  for (StlVariant v : {StlVariant::prefix, StlVariant::predicate, StlVariant::prefix_normalized,
                       StlVariant::predicate_normalized}) {
    if (to_string(v) == name) return v;
  }
  throw InvalidArgument(fmt::format("unknown STL reward variant '{}' (expected one of: {})", name,
                                    fmt::join(stl_variant_names(), ", ")));
}

bool has_step_cost(RewardKind kind) {
  return kind == RewardKind::distance || kind == RewardKind::stl || kind == RewardKind::native;
}

const Box& reward_box(const task::Task& task) {
  return task.state_limit() ? *task.state_limit() : task.observation_box();
}

std::vector<std::string> reward_kind_names() {
  return {"ds", "ds-pac", "pbrs", "episodic", "distance", "stl", "native"};
}

RewardKind parse_reward_kind(std::string_view name) {
  for (RewardKind kind : {RewardKind::ds, RewardKind::ds_pac, RewardKind::pbrs, RewardKind::episodic,
                          RewardKind::distance, RewardKind::stl, RewardKind::native}) {
    if (to_string(kind) == name) return kind;
  }
  throw InvalidArgument(fmt::format("unknown reward '{}' (expected one of: {})", name,
                                    fmt::join(reward_kind_names(), ", ")));
}

std::unique_ptr<Reward> make_reward(RewardKind kind, const task::Task& task, int deadline,
                                    const RewardParameters& parameters) {
  require(deadline >= 1, fmt::format("deadline must be >= 1 (got {})", deadline));
  require(std::isfinite(parameters.reach_reward) && std::isfinite(parameters.fail_reward),
          "reach and fail rewards must be finite");
  require(parameters.reach_reward > parameters.fail_reward,
          fmt::format("reach reward ({}) must exceed the fail reward ({})", parameters.reach_reward,
                      parameters.fail_reward));
  require(parameters.unsafe_weight >= 0 && parameters.unsafe_margin >= 0,
          "unsafe weight and margin must be >= 0");
  switch (kind) {
    case RewardKind::ds:
    case RewardKind::ds_pac:
      return std::make_unique<DeadlineSafeReward>(kind == RewardKind::ds_pac,
                                                  task.target().reach_threshold(), deadline,
                                                  parameters);
    case RewardKind::pbrs: return std::make_unique<PbrsReward>(deadline, parameters.reach_reward);
    case RewardKind::episodic:
      return std::make_unique<EpisodicReward>(deadline, parameters.reach_reward);
    case RewardKind::distance: return std::make_unique<DistanceReward>(task, deadline, parameters);
    case RewardKind::native:
      require(task.plant().kind() == "pendulum",
              fmt::format("reward 'native' exists only for the pendulum task, not '{}'", task.name()));
      return std::make_unique<NativePendulumReward>(deadline, parameters);
    case RewardKind::stl: return make_stl_reward(task, deadline, parameters);
  }
  DSRL_ASSERT(false);
  return nullptr;
}

}  // namespace dsrl::reward
