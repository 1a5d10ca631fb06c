// Rewards driven with hand-written transitions; the expected values are worked out by hand from
// docs/SEMANTICS.md (Eq. 14, 15, 16, 19 of the paper).
#include "dsrl/reward/reward.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "dsrl/core/error.h"
#include "dsrl/task/registry.h"

namespace dsrl::reward {
namespace {

// Feeds a chain-like distance sequence d_0..d_n (target reached when d == 0) to a reward.
std::vector<double> run(Reward& reward, const std::vector<double>& distances,
                        int collision_at = 0) {
  Vector s = Vector::Zero(1), a = Vector::Zero(1);
  reward.reset(s);
  std::vector<double> rewards;
  bool reached = false;
  for (int t = 1; t < static_cast<int>(distances.size()); ++t) {
    Transition tr;
    tr.t = t;
    tr.previous_state = tr.state = &s;
    tr.action = &a;
    tr.previous_distance = distances[static_cast<std::size_t>(t - 1)];
    tr.distance = distances[static_cast<std::size_t>(t)];
    tr.in_target = tr.distance == 0.0;
    tr.first_reach = tr.in_target && !reached;
    reached = reached || tr.in_target;
    tr.reached = reached;
    tr.collision = t == collision_at;
    rewards.push_back(reward.step(tr));
    if (tr.collision) break;
  }
  return rewards;
}

const task::Task& chain() {
  static const task::Task task = task::builtin_task("chain");
  return task;
}

TEST(DsReward, AsapEpisodeOnChainPaysShapingThenReachThenInstalments) {
  auto reward = make_reward(RewardKind::ds, chain(), 5);
  // next, next, next, stay, stay: d = 3, 2, 1, 0, 0, 0.
  const auto r = run(*reward, {3, 2, 1, 0, 0, 0});
  const std::vector<double> expected = {1, 1, 10, -1, -1};  // balance 2 paid back as 2/2, 1/1
  ASSERT_EQ(r.size(), expected.size());
  for (std::size_t i = 0; i < r.size(); ++i) EXPECT_DOUBLE_EQ(r[i], expected[i]) << i;
}

TEST(DsReward, FirstReachAtTheDeadlinePaysTheBalanceBackAtOnce) {
  auto reward = make_reward(RewardKind::ds, chain(), 5);
  // stay, stay, next, next, next: first reach at t = T = 5 -> 10 - balance(2) = 8.
  const auto r = run(*reward, {3, 3, 3, 2, 1, 0});
  const std::vector<double> expected = {0, 0, 1, 1, 8};
  for (std::size_t i = 0; i < r.size(); ++i) EXPECT_DOUBLE_EQ(r[i], expected[i]) << i;
  EXPECT_DOUBLE_EQ(reward->balance(), 0.0);
}

TEST(DsReward, CollisionReturnsTheShapingSumAlsoAfterReach) {
  auto reward = make_reward(RewardKind::ds, chain(), 6);
  // Reach at t = 2 (return so far 1 + 10), collide at t = 4 with d(s_4) = 0.5:
  // the episode must return d(s_0) - d(s_4) = 1.5.
  const auto r = run(*reward, {2, 1, 0, 0, 0.5}, 4);
  double total = 0;
  for (double x : r) total += x;
  EXPECT_NEAR(total, 1.5, 1e-12);
}

TEST(DsPacReward, ValuesByHand) {
  // Chain target is the point {3}: mu = 0.
  auto reward = make_reward(RewardKind::ds_pac, chain(), 5);
  auto r = run(*reward, {3, 2, 1, 0, 0, 0});
  std::vector<double> expected = {-2, -1, 10, 1.5, 1.5};
  for (std::size_t i = 0; i < r.size(); ++i) EXPECT_DOUBLE_EQ(r[i], expected[i]) << i;
  // Never reached: -3 four times, then R_fail - balance = -10 + 12 = 2.
  r = run(*reward, {3, 3, 3, 3, 3, 3});
  expected = {-3, -3, -3, -3, 2};
  for (std::size_t i = 0; i < r.size(); ++i) EXPECT_DOUBLE_EQ(r[i], expected[i]) << i;
  // Collision at t = 2: R_fail - paid = -10 - (-2) = -8.
  r = run(*reward, {3, 2, 1, 0, 0, 0}, 2);
  expected = {-2, -8};
  ASSERT_EQ(r.size(), 2u);
  for (std::size_t i = 0; i < r.size(); ++i) EXPECT_DOUBLE_EQ(r[i], expected[i]) << i;
}

TEST(PbrsAndEpisodic, PreferAsapVersusEqualAtDeadline) {
  auto pbrs = make_reward(RewardKind::pbrs, chain(), 5);
  auto episodic = make_reward(RewardKind::episodic, chain(), 5);
  auto sum = [](const std::vector<double>& r) {
    double s = 0;
    for (double x : r) s += x;
    return s;
  };
  EXPECT_DOUBLE_EQ(sum(run(*pbrs, {3, 2, 1, 0, 0, 0})), 13.0);  // 1+1+1+0+10
  EXPECT_DOUBLE_EQ(sum(run(*pbrs, {3, 3, 3, 2, 1, 0})), 12.0);  // 0+0+1+1+10
  EXPECT_DOUBLE_EQ(sum(run(*episodic, {3, 2, 1, 0, 0, 0})), 10.0);
  EXPECT_DOUBLE_EQ(sum(run(*episodic, {3, 3, 3, 2, 1, 0})), 10.0);
  EXPECT_DOUBLE_EQ(sum(run(*episodic, {3, 2, 1, 0, 1, 1})), 0.0);  // left the target by T
}

TEST(DistanceReward, PenalisesTheUnsafeMargin) {
  const task::Task motor = task::builtin_task("dcmotor");
  RewardParameters p;
  p.unsafe_weight = 2.0;
  p.unsafe_margin = 0.1;
  auto reward = make_reward(RewardKind::distance, motor, 15, p);
  // At theta = pi/4 + 0.25 on the axis: distance to the unsafe centre 0.25, r_u + m = 0.3,
  // penalty 2 * 0.05; distance to the target centre pi/4 - 0.25.
  Vector s(3), a(1);
  s << 3.141592653589793 / 4 + 0.25, 0, 0;
  a << 0;
  reward->reset(s);
  Transition tr;
  tr.t = 1;
  tr.previous_state = tr.state = &s;
  tr.action = &a;
  tr.distance = 3.141592653589793 / 4 - 0.25;
  EXPECT_NEAR(reward->step(tr), -(3.141592653589793 / 4 - 0.25) - 2 * 0.05, 1e-12);
}

TEST(MakeReward, RejectsWhatDoesNotApply) {
  EXPECT_THROW(make_reward(RewardKind::native, chain(), 5), InvalidArgument);
  RewardParameters p;
  p.reach_reward = -20;
  EXPECT_THROW(make_reward(RewardKind::ds, chain(), 5, p), InvalidArgument);
  EXPECT_THROW(make_reward(RewardKind::ds, chain(), 0), InvalidArgument);
  EXPECT_THROW(parse_reward_kind("dense"), InvalidArgument);
  EXPECT_EQ(parse_reward_kind("ds-pac"), RewardKind::ds_pac);
  for (const auto& name : reward_kind_names()) EXPECT_EQ(to_string(parse_reward_kind(name)), name);
}

TEST(Reward, AssignTakesTheEpisodeStateOfTheSameClassOnly) {
  const auto shaped = make_reward(RewardKind::ds, chain(), 5);
  run(*shaped, {3, 2, 1});  // two shaping steps paid and not yet paid back
  const auto fresh = make_reward(RewardKind::ds, chain(), 5);
  fresh->assign(*shaped);
  EXPECT_EQ(fresh->balance(), shaped->balance());
  EXPECT_NE(fresh->balance(), 0.0);
  const auto distance = make_reward(RewardKind::distance, chain(), 5);
  EXPECT_THROW(fresh->assign(*distance), InvalidArgument);
}

TEST(StlReward, IsThePrefixRobustnessOfTheTaskSpec) {
  // Chain spec F[1,5](x1 >= 3 & x1 <= 3); prefix robustness after s_1 = 1: min(1-3, 3-1) = -2.
  auto reward = make_reward(RewardKind::stl, chain(), 5);
  Vector s0 = Vector::Zero(1), s1 = Vector::Constant(1, 1.0), s2 = Vector::Constant(1, 3.0), a = s0;
  reward->reset(s0);
  Transition tr;
  tr.action = &a;
  tr.t = 1;
  tr.previous_state = &s0;
  tr.state = &s1;
  EXPECT_DOUBLE_EQ(reward->step(tr), -2.0);
  tr.t = 2;
  tr.previous_state = &s1;
  tr.state = &s2;
  EXPECT_DOUBLE_EQ(reward->step(tr), 0.0);
}


// A 2-D task: target x1 >= 1 (a half-space), unsafe x1 >= 1.6 (an unbounded box) and
// x1 + x2 <= -3 (a half-space).
const task::Task& half_planes() {
  static const task::Task task = [] {
    constexpr double inf = std::numeric_limits<double>::infinity();
    task::TaskDefinition d;
    d.name = "half-planes";
    d.plant = std::make_unique<plant::LinearPlant>(Matrix::Zero(2, 2), Matrix::Identity(2, 2), 0.1,
                                                   plant::LinearPlant::Time::continuous);
    d.actions = task::ActionSpace::box(make_vector({-1, -1}), make_vector({1, 1}));
    d.initial = Box(make_vector({-1, -1}), make_vector({0, 0}));
    d.target = Region(HalfSpace(make_vector({-1, 0}), -1));
    d.unsafe = {Region(Box::with_infinite_bounds(make_vector({1.6, -inf}), make_vector({inf, inf}))),
                Region(HalfSpace(make_vector({1, 1}), -3))};
    d.deadline = 5;
    return task::Task(std::move(d));
  }();
  return task;
}

TEST(DistanceReward, HalfSpacesAndUnboundedBoxes) {
  const task::Task& task = half_planes();
  RewardParameters p;
  p.termination_penalty = false;  // the second state lies outside the observation box
  auto reward = make_reward(RewardKind::distance, task, 5, p);
  Vector s(2), a = Vector::Zero(2);
  Transition tr;
  tr.t = 1;
  tr.previous_state = tr.state = &s;
  tr.action = &a;
  // 0.05 from the box x1 >= 1.6 (penalty 0.1 - 0.05), far from the other set; d(s) = 0 in the target.
  s << 1.55, 0;
  reward->reset(s);
  tr.distance = task.target().distance_to_center(s);
  EXPECT_DOUBLE_EQ(tr.distance, 0.0);
  EXPECT_NEAR(reward->step(tr), -0.05, 1e-12);
  // 0.05/sqrt(2) inside x1 + x2 <= -3 (penalty 0.1 + 0.05/sqrt(2)); d(s) = 1 - x1 = 3.
  s << -2, -1.05;
  tr.distance = task.target().distance_to_center(s);
  EXPECT_NEAR(tr.distance, 3.0, 1e-15);
  EXPECT_NEAR(reward->step(tr), -3.0 - (0.1 + 0.05 / std::sqrt(2.0)), 1e-12);
}

TEST(DsPacReward, ATargetWithoutCentreHasThresholdZero) {
  // d(s) is the distance to the half-space, mu = 0: before the reach r = -d(s_t).
  auto reward = make_reward(RewardKind::ds_pac, half_planes(), 5);
  const auto r = run(*reward, {0.5, 0.3, 0, 0, 0, 0});
  const std::vector<double> expected = {-0.3, 10, 0.1, 0.1, 0.1};  // balance -0.3 paid back by T
  ASSERT_EQ(r.size(), expected.size());
  double total = 0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    EXPECT_NEAR(r[i], expected[i], 1e-15) << i;
    total += r[i];
  }
  EXPECT_NEAR(total, 10.0, 1e-12);  // Lemma V.1
}

TEST(StlReward, MonitorsTheSpecOfHalfSpacesAndUnboundedBoxes) {
  const task::Task& task = half_planes();
  EXPECT_EQ(task.spec(5), "F[1,5](-x1 <= -1) & G[1,5](x1 < 1.6) & G[1,5](x1 + x2 > -3)");
  auto reward = make_reward(RewardKind::stl, task, 5);
  Vector s0 = Vector::Zero(2), s1(2), s2(2), a = s0;
  s1 << 0.5, 0;  // reach: 0.5 - 1; x1 < 1.6: 1.1; x1 + x2 > -3: 3.5
  s2 << 1.2, 0;  // reach: max(-0.5, 0.2); 1.6 - 1.2 = 0.4; 4.2
  reward->reset(s0);
  Transition tr;
  tr.action = &a;
  tr.t = 1;
  tr.previous_state = &s0;
  tr.state = &s1;
  EXPECT_DOUBLE_EQ(reward->step(tr), -0.5);
  tr.t = 2;
  tr.previous_state = &s1;
  tr.state = &s2;
  EXPECT_NEAR(reward->step(tr), 0.2, 1e-15);
}

}  // namespace
}  // namespace dsrl::reward
