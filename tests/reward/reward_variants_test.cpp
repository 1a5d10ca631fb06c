// The STL reward variants and the termination rule of the rewards with a per-step cost
// (reward.h). Expected values are worked out by hand in the comments; the property test is the
// rule's promise: an episode that ends early never returns more than staying in it would.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "dsrl/core/error.h"
#include "dsrl/core/random.h"
#include "dsrl/reward/reward.h"
#include "dsrl/task/registry.h"

namespace dsrl::reward {
namespace {

constexpr double pi = std::numbers::pi;

/// Drives a reward with hand-made states: a step to `state` after `previous`.
struct Driver {
  const task::Task& task;
  Vector action = Vector::Zero(6);
  bool reached = false;

  Transition transition(int t, const Vector& previous, const Vector& state, bool collision,
                        bool failure) {
    Transition tr;
    tr.t = t;
    tr.previous_state = &previous;
    tr.state = &state;
    tr.action = &action;
    tr.previous_distance = task.target().distance_to_center(previous);
    tr.distance = task.target().distance_to_center(state);
    tr.in_target = task.target().contains(state);
    tr.first_reach = tr.in_target && !reached;
    reached = reached || tr.in_target;
    tr.reached = reached;
    tr.collision = collision;
    tr.failure = failure;
    return tr;
  }
};

Vector v1(double x) { return Vector::Constant(1, x); }

TEST(StlVariant, NamesRoundTrip) {
  for (const std::string& name : stl_variant_names())
    EXPECT_EQ(to_string(parse_stl_variant(name)), name);
  EXPECT_THROW(parse_stl_variant("dense"), InvalidArgument);
}

TEST(StlVariant, ValuesOnTheChainByHand) {
  // Chain: spec F[1,5](x1 >= 3 & x1 <= 3), observation box [0, 3] (half-width 1.5). States
  // s0 = 0, s1 = 1, s2 = 0. Raw: the predicate's robustness at x is min(x - 3, 3 - x) = -|x - 3|,
  // so -2 at s1, -3 at s2; prefix keeps the best so far (-2, -2), predicate reads the state (-2,
  // -3). Normalized: the distance from x / 1.5 to {2}, so 4/3 at s1 and 2 at s2: prefix -4/3,
  // -4/3; predicate -4/3, -2.
  const task::Task chain = task::builtin_task("chain");
  struct Case {
    StlVariant variant;
    double r1, r2;
  };
  for (const Case& k : {Case{StlVariant::prefix, -2, -2}, Case{StlVariant::predicate, -2, -3},
                        Case{StlVariant::prefix_normalized, -4.0 / 3, -4.0 / 3},
                        Case{StlVariant::predicate_normalized, -4.0 / 3, -2}}) {
    RewardParameters p;
    p.stl_variant = k.variant;
    auto reward = make_reward(RewardKind::stl, chain, 5, p);
    Driver d{chain, Vector::Zero(1)};
    const Vector s0 = v1(0), s1 = v1(1), s2 = v1(0);
    reward->reset(s0);
    EXPECT_NEAR(reward->step(d.transition(1, s0, s1, false, false)), k.r1, 1e-12) << to_string(k.variant);
    EXPECT_NEAR(reward->step(d.transition(2, s1, s2, false, false)), k.r2, 1e-12) << to_string(k.variant);
  }
}

TEST(StlVariant, NormalizedDistancesOnTheDcMotorByHand) {
  // Observation box [0, pi] x [-1, 1] x [-10, 10]: h = (pi/2, 1, 10). The target ball (pi/2, 0,
  // 0), radius 0.5, becomes the ellipsoid centred (1, 0, 0) with semi-axes (1/pi, 0.5, 0.05); the
  // unsafe ball (pi/4, 0, 0), radius 0.2, the one centred (0.5, 0, 0) with (0.4/pi, 0.2, 0.02).
  // At (pi, 0, 0), scaled (2, 0, 0): on the axes of both, so the nearest points are vertices:
  // y1 = 1 - 1/pi, y2 = 1.5 - 0.4/pi; r = min(-y1, y2) = -(1 - 1/pi).
  // At the target's centre: y1 = -0.05 (the smallest semi-axis), y2 = 0.5 - 0.4/pi; r = 0.05.
  const task::Task motor = task::builtin_task("dcmotor");
  RewardParameters p;
  p.stl_variant = StlVariant::predicate_normalized;
  auto reward = make_reward(RewardKind::stl, motor, 15, p);
  Driver d{motor, Vector::Zero(1)};
  Vector s0(3), far(3), centre(3);
  s0 << 0, 0, 0;
  far << pi, 0, 0;
  centre << pi / 2, 0, 0;
  reward->reset(s0);
  EXPECT_NEAR(reward->step(d.transition(1, s0, far, false, false)), -(1 - 1 / pi), 1e-9);
  EXPECT_NEAR(reward->step(d.transition(2, far, centre, false, false)), 0.05, 1e-9);
}

TEST(StlVariant, NormalizedNeedsTheDerivedSpec) {
  task::TaskDefinition d;
  d.name = "own-spec";
  d.plant = task::builtin_task("chain").plant().clone();
  d.actions = task::ActionSpace::discrete({v1(0), v1(1)});
  d.initial.emplace(v1(0), v1(0), "initial");
  d.target.emplace(Box(v1(3), v1(3), "target"));
  d.deadline = 5;
  d.spec = "F[1,{T}](x1 >= 2.5)";
  const task::Task own(std::move(d));
  RewardParameters p;
  p.stl_variant = StlVariant::prefix_normalized;
  EXPECT_THROW(make_reward(RewardKind::stl, own, 5, p), InvalidArgument);
  p.stl_variant = StlVariant::predicate;
  EXPECT_NO_THROW(make_reward(RewardKind::stl, own, 5, p));
}

TEST(TerminationRule, FloorsAndEarlyEndsByHand) {
  // attitude-reach: limit box [-10, 10]^6, target centred at 0, no unsafe set. The distance
  // reward's floor is minus the farthest corner, -sqrt(6 * 100); a failure at t = 3 of T = 15
  // pays it for the 13 steps 3..15.
  const task::Task reach = task::builtin_task("attitude-reach");
  const double floor = -std::sqrt(600.0);
  auto reward = make_reward(RewardKind::distance, reach, 15);
  ASSERT_TRUE(reward->step_floor().has_value());
  EXPECT_NEAR(*reward->step_floor(), floor, 1e-12);
  Driver d{reach};
  Vector s0 = Vector::Zero(6), s1 = Vector::Zero(6);
  s1[0] = 1;
  reward->reset(s0);
  EXPECT_NEAR(reward->step(d.transition(1, s0, s1, false, false)), -1.0, 1e-12);
  EXPECT_NEAR(reward->step(d.transition(3, s1, s1, false, true)), 13 * floor, 1e-9);
  // Without the rule, the failure pays -d(s_2) = -1: ending early beats any longer stay.
  RewardParameters off;
  off.termination_penalty = false;
  auto bare = make_reward(RewardKind::distance, reach, 15, off);
  EXPECT_FALSE(bare->step_floor().has_value());
  bare->reset(s0);
  EXPECT_NEAR(bare->step(d.transition(3, s1, s1, false, true)), -1.0, 1e-12);
  // attitude adds one unsafe set: the floor goes down by w_u m = 0.1.
  EXPECT_NEAR(*make_reward(RewardKind::distance, task::builtin_task("attitude"), 15)->step_floor(),
              floor - 0.1, 1e-12);
  // Pendulum-v1's largest cost: pi^2 + 0.1 * 8^2 + 0.001 * 2^2.
  EXPECT_NEAR(*make_reward(RewardKind::native, task::builtin_task("pendulum"), 200)->step_floor(),
              -(pi * pi + 6.4 + 0.004), 1e-12);
  // ds-pac needs no rule.
  EXPECT_FALSE(make_reward(RewardKind::ds_pac, reach, 15)->step_floor().has_value());
}

// The property, over random episodes on `attitude` (a limit box and an unsafe set): for the
// rewards with a per-step cost, an early end (a failure, or a collision) at step t returns at most
// what any continuation to the deadline returns; for the others, at most what staying at s_{t-1}
// returns (a failure only: ds pays a collision the shaping sum by design).
TEST(TerminationRule, AnEarlyEndNeverPaysMoreThanStaying) {
  const task::Task task = task::builtin_task("attitude");
  const int deadline = 15;
  const Box& limit = *task.state_limit();
  const Box& initial = task.initial();
  Rng rng(14);
  auto draw = [&](const Box& box) {
    Vector x(6);
    do {
      for (int i = 0; i < 6; ++i) x[i] = rng.uniform(box.low()[i], box.high()[i]);
    } while (task.in_unsafe(x));
    return x;
  };
  struct Kind {
    RewardKind kind;
    StlVariant variant;
  };
  const std::vector<Kind> kinds = {
      {RewardKind::ds, StlVariant::prefix},       {RewardKind::ds_pac, StlVariant::prefix},
      {RewardKind::pbrs, StlVariant::prefix},     {RewardKind::episodic, StlVariant::prefix},
      {RewardKind::distance, StlVariant::prefix}, {RewardKind::stl, StlVariant::prefix},
      {RewardKind::stl, StlVariant::predicate},   {RewardKind::stl, StlVariant::prefix_normalized},
      {RewardKind::stl, StlVariant::predicate_normalized}};
  for (const Kind& k : kinds) {
    RewardParameters p;
    p.stl_variant = k.variant;
    auto reward = make_reward(k.kind, task, deadline, p);
    const bool step_cost = has_step_cost(k.kind);
    for (int episode = 0; episode < 100; ++episode) {
      const int end = 1 + static_cast<int>(rng.uniform_index(deadline));
      std::vector<Vector> states = {draw(initial)};
      for (int t = 1; t < end; ++t) states.push_back(draw(rng.uniform() < 0.5 ? initial : limit));
      Driver d{task};
      reward->reset(states[0]);
      double prefix = 0.0;
      for (int t = 1; t < end; ++t)
        prefix += reward->step(d.transition(t, states[t - 1], states[t], false, false));
      const Vector last = states.back();
      // The early end.
      const bool collide = step_cost && rng.uniform() < 0.5;
      Vector hit(6);
      hit << 0, 0, 0.2, 0, 0, 0;  // the unsafe ball's centre
      auto ended = reward->clone();
      Driver de = d;
      const double early =
          collide ? ended->step(de.transition(end, last, hit, true, false))
                  : ended->step(de.transition(end, last, last, false, true));
      // A continuation to the deadline.
      auto stayed = reward->clone();
      Driver ds = d;
      double rest = 0.0;
      Vector previous = last;
      for (int t = end; t <= deadline; ++t) {
        const Vector next = step_cost ? draw(rng.uniform() < 0.5 ? initial : limit) : last;
        rest += stayed->step(ds.transition(t, previous, next, false, false));
        previous = next;
      }
      EXPECT_LE(prefix + early, prefix + rest + 1e-9)
          << to_string(k.kind) << " " << to_string(k.variant) << " episode " << episode
          << " end at " << end << (collide ? " (collision)" : " (failure)");
    }
  }
}

}  // namespace
}  // namespace dsrl::reward
