#include "dsrl/eval/optimal.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "dsrl/core/error.h"
#include "integrator_task.h"

namespace dsrl::eval {
namespace {

Vector v(std::initializer_list<double> values) { return make_vector(values); }

task::Task integrator(int deadline, bool wall) { return testing::integrator_task(deadline, wall); }

TEST(Replay, FollowsEnvironmentSemantics) {
  const task::Task t = integrator(3, true);
  EXPECT_EQ(replay_deadline_safe(t, 3, v({2}), {v({-1}), v({-1}), v({0})}), 2);
  EXPECT_EQ(replay_deadline_safe(t, 3, v({2}), {v({-1}), v({0}), v({0})}), std::nullopt);
  // s0 is not judged: starting inside the wall and stepping out of it is fine.
  EXPECT_EQ(replay_deadline_safe(t, 4, v({4.4}), {v({-1}), v({-1}), v({-1}), v({-1})}), 4);
  // A step into the wall ends the episode, whatever the later actions would have done.
  EXPECT_EQ(replay_deadline_safe(t, 5, v({3.4}), {v({0.5}), v({-1}), v({-1}), v({-1}), v({-1})}),
            std::nullopt);
  // Reaching does not end the episode: leaving the target afterwards is allowed.
  EXPECT_EQ(replay_deadline_safe(t, 2, v({1}), {v({-1}), v({1})}), 1);
  EXPECT_THROW(replay_deadline_safe(t, 3, v({2}), {v({-1})}), InvalidArgument);
}

TEST(OptimalBracket, IntegratorWithoutObstaclesIsExact) {
  const task::Task t = integrator(3, false);
  OptimalConfig config;
  config.points = 200;
  config.seed = 7;
  const OptimalResult r = optimal_bracket(t, config);
  int reachable = 0;
  for (const PointResult& p : r.per_point) {
    const double x0 = p.initial_state[0];
    reachable += x0 <= 3.5;
    if (x0 < 3.5 - 1e-9) {
      EXPECT_EQ(p.status, PointStatus::witness) << x0;
      ASSERT_TRUE(p.reach_step.has_value());
      EXPECT_EQ(*p.reach_step, std::max(1, static_cast<int>(std::ceil(x0 - 0.5)))) << x0;
    }
    if (x0 > 3.5 + 1e-9) {
      EXPECT_EQ(p.status, PointStatus::unreachable) << x0;
    }
  }
  EXPECT_DOUBLE_EQ(r.p_star_lo, reachable / 200.0);
  EXPECT_DOUBLE_EQ(r.p_star_hi, reachable / 200.0);
  EXPECT_NEAR(r.p_star_lo, 0.35, 0.1);  // the uniform-x0 answer, sampling error aside
  EXPECT_LE(r.ci95.lo, r.p_star_lo);
  EXPECT_GE(r.ci95.hi, r.p_star_hi);
}

TEST(OptimalBracket, IntegratorWithWallBracketsTheTruth) {
  const task::Task t = integrator(8, true);
  OptimalConfig config;
  config.points = 200;
  config.seed = 3;
  const OptimalResult r = optimal_bracket(t, config);
  int below_wall = 0, beyond_reach = 0;
  for (const PointResult& p : r.per_point) {
    const double x0 = p.initial_state[0];
    below_wall += x0 < 4.5;
    beyond_reach += x0 > 8.5;
    if (x0 < 4.5 - 1e-9) {
      EXPECT_EQ(p.status, PointStatus::witness) << x0;
    }
    if (x0 > 4.5 + 1e-9 && x0 <= 8.5) {
      EXPECT_EQ(p.status, PointStatus::undecided) << x0;
    }
    if (x0 > 8.5 + 1e-9) {
      EXPECT_EQ(p.status, PointStatus::unreachable) << x0;
    }
  }
  // Truth is P(x0 < 4.5) = 0.45; the relaxation cannot see the wall, so hi is P(x0 <= 8.5).
  EXPECT_DOUBLE_EQ(r.p_star_lo, below_wall / 200.0);
  EXPECT_DOUBLE_EQ(r.p_star_hi, 1.0 - beyond_reach / 200.0);
}

TEST(OptimalBracket, SameResultForAnyThreadCount) {
  const task::Task t = integrator(8, true);
  OptimalConfig config;
  config.points = 40;
  config.seed = 11;
  const OptimalResult one = optimal_bracket(t, config);
  config.threads = 3;
  const OptimalResult three = optimal_bracket(t, config);
  ASSERT_EQ(one.per_point.size(), three.per_point.size());
  for (size_t i = 0; i < one.per_point.size(); ++i) {
    EXPECT_EQ(one.per_point[i].initial_state, three.per_point[i].initial_state);
    EXPECT_EQ(one.per_point[i].status, three.per_point[i].status);
    EXPECT_EQ(one.per_point[i].iterations, three.per_point[i].iterations);
  }
}

TEST(OptimalBracket, RejectsBadConfiguration) {
  const task::Task t = integrator(3, false);
  OptimalConfig config;
  config.points = 0;
  EXPECT_THROW(optimal_bracket(t, config), InvalidArgument);
  config.points = 5;
  config.threads = 0;
  EXPECT_THROW(optimal_bracket(t, config), InvalidArgument);
  config.threads = 1;
  config.budget.max_starts = 0;
  EXPECT_THROW(optimal_bracket(t, config), InvalidArgument);
  Rng rng(1);
  EXPECT_THROW(bracket_point(t, 3, v({1, 2}), rng, SearchBudget{}), InvalidArgument);
}


// ---- targets and unsafe sets of every form, on plants whose answer is known by hand ----------

constexpr double kInf = std::numeric_limits<double>::infinity();

// The integrator of integrator_task.h (x_{k+1} = x_k + u_k, |u| <= 1, x0 uniform in [0, 10]) with
// other sets: x_k can be anywhere in [x0 - k, x0 + k].
task::Task integrator_with(Region target, std::vector<Region> unsafe, int deadline) {
  task::TaskDefinition d;
  d.name = "integrator-sets";
  d.plant = std::make_unique<plant::LinearPlant>(Matrix::Zero(1, 1), Matrix::Ones(1, 1), 1.0,
                                                 plant::LinearPlant::Time::continuous);
  d.actions = task::ActionSpace::box(v({-1}), v({1}));
  d.initial = Box(v({0}), v({10}));
  d.target = std::move(target);
  d.unsafe = std::move(unsafe);
  d.deadline = deadline;
  return task::Task(std::move(d));
}

OptimalResult bracket(const task::Task& task, int points, std::uint64_t seed) {
  OptimalConfig config;
  config.points = points;
  config.seed = seed;
  return optimal_bracket(task, config);
}

// Every state's status against the truth: `reachable` (the relaxation's answer) and `safe` (a
// deadline-safe sequence exists); states within `margin` of a boundary of either may go either way.
// The bounds must be sound everywhere: no witness where the truth is unsafe, no certificate where
// the target is reachable.
template <typename Reachable, typename Safe>
void expect_statuses(const OptimalResult& r, const Reachable& reachable, const Safe& safe, double margin) {
  int witnesses = 0, unreachable = 0;
  for (const PointResult& p : r.per_point) {
    const Vector& x0 = p.initial_state;
    const bool is_safe = safe(x0, 0.0), is_reachable = reachable(x0, 0.0);
    witnesses += p.status == PointStatus::witness;
    unreachable += p.status == PointStatus::unreachable;
    if (p.status == PointStatus::witness) {
      EXPECT_TRUE(is_safe) << "unsound witness at " << x0.transpose();
    }
    if (p.status == PointStatus::unreachable) {
      EXPECT_FALSE(is_reachable) << "unsound certificate at " << x0.transpose();
    }
    if (safe(x0, margin)) {
      EXPECT_EQ(p.status, PointStatus::witness) << x0.transpose();
    } else if (!reachable(x0, -margin)) {
      EXPECT_EQ(p.status, PointStatus::unreachable) << x0.transpose();
    } else if (!safe(x0, -margin)) {
      EXPECT_NE(p.status, PointStatus::witness) << x0.transpose();
    }
  }
  EXPECT_DOUBLE_EQ(r.p_star_lo, witnesses / static_cast<double>(r.points));
  EXPECT_DOUBLE_EQ(r.p_star_hi, 1.0 - unreachable / static_cast<double>(r.points));
}

TEST(OptimalSets, HalfSpaceTargetIsDecidedExactly) {
  // x <= 0.5 by T = 3 iff x0 <= 3.5, the same answer as the ball [-0.5, 0.5]; the relaxation
  // decides it in closed form, so the bracket closes.
  const task::Task t = integrator_with(Region(HalfSpace(v({1}), 0.5)), {}, 3);
  const OptimalResult r = bracket(t, 200, 7);
  auto reachable = [](const Vector& x0, double m) { return x0[0] <= 3.5 - m; };
  expect_statuses(r, reachable, reachable, 1e-9);
  EXPECT_DOUBLE_EQ(r.p_star_lo, r.p_star_hi);
  EXPECT_NE(r.method.find("half-space"), std::string::npos);
}

TEST(OptimalSets, UnboundedBoxTargetHasNoNaNAndClosesTheBracket) {
  // x >= 11 (the box [11, inf]) by T = 3 iff x0 >= 8.
  const task::Task t = integrator_with(Region(Box::with_infinite_bounds(v({11}), v({kInf}))), {}, 3);
  const OptimalResult r = bracket(t, 200, 8);
  auto reachable = [](const Vector& x0, double m) { return x0[0] >= 8 + m; };
  expect_statuses(r, reachable, reachable, 1e-6);
  EXPECT_NEAR(r.p_star_lo, 0.2, 0.1);
}

TEST(OptimalSets, UnionTargetIsRuledOutOnlyWhereEveryMemberIs) {
  // x <= 0.5 or x >= 12 by T = 3: iff x0 <= 3.5 or x0 >= 9.
  const Region target = Region::union_of({Region(HalfSpace(v({1}), 0.5)), Region(HalfSpace(v({-1}), -12))});
  const task::Task t = integrator_with(target, {}, 3);
  const OptimalResult r = bracket(t, 200, 9);
  auto reachable = [](const Vector& x0, double m) { return x0[0] <= 3.5 - m || x0[0] >= 9 + m; };
  expect_statuses(r, reachable, reachable, 1e-9);
  EXPECT_NEAR(r.p_star_lo, 0.45, 0.1);
  EXPECT_DOUBLE_EQ(r.p_star_lo, r.p_star_hi);
}

TEST(OptimalSets, UnionTargetBehindAWallStaysSound) {
  // Target x <= 0.5 or x >= 12, T = 8, the wall [3.5, 6.5] unsafe. Every x0 can reach a member
  // (left iff x0 <= 8.5, right iff x0 >= 4), so nothing is certified; a first step from
  // 4.5 < x0 < 5.5 lands in the wall, and from anywhere else one side is free.
  const Region target = Region::union_of({Region(HalfSpace(v({1}), 0.5)), Region(HalfSpace(v({-1}), -12))});
  const task::Task t = integrator_with(target, {Region(Ball(v({5}), 1.5))}, 8);
  const OptimalResult r = bracket(t, 200, 10);
  auto reachable = [](const Vector&, double) { return true; };
  auto safe = [](const Vector& x0, double m) { return x0[0] < 4.5 - m || x0[0] > 5.5 + m; };
  expect_statuses(r, reachable, safe, 1e-6);
  EXPECT_DOUBLE_EQ(r.p_star_hi, 1.0);
}

TEST(OptimalSets, UnboundedUnsafeBoxIsAvoided) {
  // Ball target [-0.5, 0.5], T = 8, unsafe x >= 6 (the box [6, inf]): from x0 > 7 every first
  // step is unsafe; from x0 < 7 the target is reached safely (x0 <= 8.5 is reachable).
  const task::Task t =
      integrator_with(Region(Ball(v({0}), 0.5)), {Region(Box::with_infinite_bounds(v({6}), v({kInf})))}, 8);
  const OptimalResult r = bracket(t, 200, 11);
  auto reachable = [](const Vector& x0, double m) { return x0[0] <= 8.5 - m; };
  auto safe = [](const Vector& x0, double m) { return x0[0] < 7 - m; };
  expect_statuses(r, reachable, safe, 0.2);
}

TEST(OptimalSets, PolytopeTargetClosesTheBracket) {
  // The polytope -0.5 <= x <= 0.5 (two rows) by T = 3: iff x0 <= 3.5, as for the ball; the
  // relaxation's mean squared row excess decides it.
  const Matrix A = (Matrix(2, 1) << 1, -1).finished();
  const task::Task t = integrator_with(Region(Polytope(A, v({0.5, 0.5}))), {}, 3);
  const OptimalResult r = bracket(t, 200, 13);
  auto reachable = [](const Vector& x0, double m) { return x0[0] <= 3.5 - m; };
  expect_statuses(r, reachable, reachable, 1e-6);
  EXPECT_DOUBLE_EQ(r.p_star_lo, r.p_star_hi);
}

TEST(OptimalSets, ExpressionTargetIsNeverRuledOut) {
  // x^2 - 0.25 <= 0 is the same set, but an expression is not convex to the relaxation: the
  // upper bound stays 1 (sound), and the witness search still finds the reachable states.
  const task::Task t = integrator_with(Region(ExpressionSet(plant::parse_state_predicate("x1^2 - 0.25", 1, "target"))), {}, 3);
  const OptimalResult r = bracket(t, 200, 14);
  auto reachable = [](const Vector&, double) { return true; };
  auto safe = [](const Vector& x0, double m) { return x0[0] <= 3.5 - m; };
  expect_statuses(r, reachable, safe, 1e-6);
  EXPECT_DOUBLE_EQ(r.p_star_hi, 1.0);
  EXPECT_NE(r.method.find("expression"), std::string::npos);
}

TEST(OptimalSets, BallOverChosenCoordinatesInThePlane) {
  // x_{k+1} = x_k + u_k in the plane, x0 in [0, 5]^2, T = 2, target |x1 - 7| <= 1.5 with any x2
  // (a ball over x1 only): reachable iff x01 + 2 >= 5.5, probability 1.5/5 = 0.3; unsafe a disc of
  // radius 0.5 over (x1, x2) far from every path's need.
  task::TaskDefinition d;
  d.name = "planar-strip";
  d.plant = std::make_unique<plant::LinearPlant>(Matrix::Zero(2, 2), Matrix::Identity(2, 2), 1.0,
                                                 plant::LinearPlant::Time::continuous);
  d.actions = task::ActionSpace::box(v({-1, -1}), v({1, 1}));
  d.initial = Box(v({0, 0}), v({5, 5}));
  d.target = Region(CoordinateBall({0}, v({7}), 1.5, 2));
  d.unsafe = {Region(CoordinateBall({0, 1}, v({-5, -5}), 0.5, 2))};
  d.deadline = 2;
  const task::Task t(std::move(d));
  const OptimalResult r = bracket(t, 300, 15);
  auto reachable = [](const Vector& x0, double m) { return x0[0] >= 3.5 + m; };
  expect_statuses(r, reachable, reachable, 1e-4);
  EXPECT_DOUBLE_EQ(r.p_star_lo, r.p_star_hi);
}

TEST(OptimalSets, PlanarHalfSpaceAndBallUnion) {
  // x_{k+1} = x_k + u_k in the plane, u in [-1, 1]^2, x0 in [0, 5]^2, T = 2: x_2 ranges over
  // the box x0 + [-2, 2]^2. Target: x1 + x2 <= -1 (reachable iff x01 + x02 <= 3: probability
  // 4.5/25) or the ball of radius 1.5 at (7, 7) (reachable iff that box comes within 1.5 of its
  // centre: a quarter disc of radius 1.5 at the corner (5, 5), probability 2.25 pi / 100).
  task::TaskDefinition d;
  d.name = "planar";
  d.plant = std::make_unique<plant::LinearPlant>(Matrix::Zero(2, 2), Matrix::Identity(2, 2), 1.0,
                                                 plant::LinearPlant::Time::continuous);
  d.actions = task::ActionSpace::box(v({-1, -1}), v({1, 1}));
  d.initial = Box(v({0, 0}), v({5, 5}));
  d.target = Region::union_of({Region(HalfSpace(v({1, 1}), -1)), Region(Ball(v({7, 7}), 1.5))});
  d.deadline = 2;
  const task::Task t(std::move(d));
  const OptimalResult r = bracket(t, 300, 12);
  auto reachable = [](const Vector& x0, double m) {
    const double gap = std::hypot(std::max(0.0, 7 - (x0[0] + 2)), std::max(0.0, 7 - (x0[1] + 2)));
    return x0[0] + x0[1] <= 3 - m || gap <= 1.5 - m;
  };
  expect_statuses(r, reachable, reachable, 1e-3);
  int in_ball_reach = 0;
  for (const PointResult& p : r.per_point) in_ball_reach += p.initial_state.minCoeff() > 3.5;
  EXPECT_GT(in_ball_reach, 10);  // the ball member is exercised
  EXPECT_NEAR(r.p_star_lo, 0.18 + 2.25 * std::numbers::pi / 100, 0.07);
}

}  // namespace
}  // namespace dsrl::eval
