#include "dsrl/eval/witness.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "dsrl/core/error.h"
#include "dsrl/env/trajectory_csv.h"
#include "dsrl/task/toml.h"
#include "integrator_task.h"

namespace dsrl::eval {
namespace {

Vector v(std::initializer_list<double> values) { return make_vector(values); }

WitnessQuery query(Vector state, int steps_left, bool reached = false) {
  WitnessQuery q;
  q.state = std::move(state);
  q.steps_left = steps_left;
  q.reached = reached;
  return q;
}

// A damped pendulum that must be swung up, T = 60.
const std::string kPendulum =
    std::string(DSRL_SOURCE_DIR) + "/docs/examples/pendulum-swing.toml";

// On the integrator x_{k+1} = x_k + u_k, |u| <= 1, target [-0.5, 0.5]: from x the target is
// reachable within k steps iff x <= k + 0.5 (integrator_task.h).
TEST(SearchWitness, FindsWhatIsReachableAndCertifiesWhatIsNot) {
  const task::Task t = testing::integrator_task(10, false);
  Rng rng(1);
  const PointResult near = search_witness(t, query(v({2.0}), 3), rng);
  ASSERT_EQ(near.status, PointStatus::witness);
  ASSERT_EQ(near.actions.size(), 3u);
  ASSERT_TRUE(near.reach_step.has_value());
  EXPECT_EQ(replay_deadline_safe(t, 3, v({2.0}), near.actions), near.reach_step);
  EXPECT_EQ(search_witness(t, query(v({5.0}), 3), rng).status, PointStatus::unreachable);
}

TEST(SearchWitness, AReachedEpisodeOnlyNeedsToStaySafe) {
  const task::Task t = testing::integrator_task(10, true);  // wall [3.5, 6.5]
  Rng rng(2);
  // Far from the target and with no way to reach it in 2 steps, but reached before: staying put
  // is deadline-safe.
  const PointResult stay = search_witness(t, query(v({8.0}), 2, true), rng);
  ASSERT_EQ(stay.status, PointStatus::witness);
  EXPECT_FALSE(stay.reach_step.has_value());
  double x = 8.0;
  for (const Vector& u : stay.actions) {
    x += u[0];
    EXPECT_TRUE((x > 6.5 && x <= 10.0 + 1e-9) || x < 3.5) << x;
  }
  // The same state unreached: the target is 7.5 away, more than 2 steps.
  EXPECT_EQ(search_witness(t, query(v({8.0}), 2, false), rng).status, PointStatus::unreachable);
  // Inside the wall, every first step lands in it again: no safe continuation.
  const PointResult trapped = search_witness(t, query(v({5.0}), 2, true), rng);
  EXPECT_EQ(trapped.status, PointStatus::undecided);
}

TEST(SearchWitness, AWarmStartThatIsAWitnessIsTheFirstStartsResult) {
  const task::Task t = testing::integrator_task(10, false);
  Rng rng(3);
  WitnessQuery q = query(v({2.0}), 4);
  q.warm_start = {v({-1}), v({-1})};  // extended by its last input: x = 1, 0, -1 (out), -2
  // x_2 = 0 is in the target: a witness as given; leaving the target later is allowed.
  const PointResult r = search_witness(t, q, rng);
  ASSERT_EQ(r.status, PointStatus::witness);
  EXPECT_EQ(r.starts, 1);  // (iterations also count the linear relaxation's QP steps)
  EXPECT_EQ(r.reach_step, 2);
  ASSERT_EQ(r.actions.size(), 4u);
  for (const Vector& u : r.actions) EXPECT_DOUBLE_EQ(u[0], -1.0);
}

TEST(SearchWitness, ShiftedPlanDropsTheFirstInputAndRepeatsTheLast) {
  const std::vector<Vector> plan = {v({1}), v({2}), v({3})};
  const std::vector<Vector> shifted = shift_plan(plan);
  ASSERT_EQ(shifted.size(), 3u);
  EXPECT_EQ(shifted[0][0], 2);
  EXPECT_EQ(shifted[1][0], 3);
  EXPECT_EQ(shifted[2][0], 3);
  EXPECT_THROW(shift_plan(std::vector<Vector>{}), InvalidArgument);
}

TEST(SearchWitness, RejectsBadQueries) {
  const task::Task t = testing::integrator_task(10, false);
  Rng rng(4);
  EXPECT_THROW(search_witness(t, query(v({2.0}), 0), rng), InvalidArgument);
  EXPECT_THROW(search_witness(t, query(v({2.0, 1.0}), 3), rng), InvalidArgument);
  EXPECT_THROW(search_witness(t, query(v({NAN}), 3), rng), InvalidArgument);
  SearchBudget none;
  none.max_starts = 0;
  EXPECT_THROW(search_witness(t, query(v({2.0}), 3), rng, none), InvalidArgument);
  WitnessQuery bad = query(v({2.0}), 3);
  bad.warm_start = {v({1, 1})};
  EXPECT_THROW(search_witness(t, bad, rng), InvalidArgument);
}

// Along a witness of the swing-up, the state at step j with T - j steps left has a witness: the
// rest of the first one, which as a warm start is accepted without a descent.
TEST(SearchWitness, ThePendulumSwingUpContinuesAlongItsWitness) {
  const task::Task t = task::task_from_toml_file(kPendulum);
  OptimalConfig config;
  config.points = 3;
  config.seed = 11;
  const OptimalResult bracket = optimal_bracket(t, config);
  int checked = 0;
  for (const PointResult& p : bracket.per_point) {
    if (p.status != PointStatus::witness) continue;
    const env::Trajectory path = env::simulate(t, p.initial_state, p.actions);
    const int j = std::max(1, *p.reach_step - 10);
    WitnessQuery q = query(path.states[j], 60 - j);
    q.warm_start.assign(p.actions.begin() + j, p.actions.end());
    Rng rng(5);
    const PointResult warm = search_witness(t, q, rng);
    ASSERT_EQ(warm.status, PointStatus::witness);
    EXPECT_EQ(warm.iterations, 0);
    EXPECT_EQ(warm.reach_step, *p.reach_step - j);
    q.warm_start.clear();
    const PointResult cold = search_witness(t, q, rng);
    EXPECT_EQ(cold.status, PointStatus::witness);
    ++checked;
  }
  EXPECT_GE(checked, 1);
}

TEST(WitnessTrajectories, AreTheReplaysOfTheWitnesses) {
  const task::Task t = testing::integrator_task(4, true);
  OptimalConfig config;
  config.points = 30;
  config.seed = 9;
  const OptimalResult r = optimal_bracket(t, config);
  ASSERT_GT(r.witnesses, 0);
  const WitnessTrajectories w = witness_trajectories(t, r);
  ASSERT_EQ(static_cast<int>(w.labels.size()), r.witnesses);
  for (std::size_t i = 0; i < w.labels.size(); ++i) {
    const PointResult& p = r.per_point[w.labels[i]];
    ASSERT_EQ(p.status, PointStatus::witness);
    const env::Trajectory& path = w.trajectories[i];
    // A deadline-safe episode is never cut short: T steps, T inputs, T rewards.
    ASSERT_EQ(path.states.size(), 5u);
    ASSERT_EQ(path.actions.size(), 4u);
    ASSERT_EQ(path.rewards.size(), 4u);
    const env::Trajectory open_loop = env::simulate(t, p.initial_state, p.actions);
    bool reached = false;
    for (std::size_t k = 0; k < path.states.size(); ++k) {
      EXPECT_EQ(path.states[k], open_loop.states[k]);
      if (k == 0) continue;
      EXPECT_FALSE(path.marks[k].in_unsafe);
      reached = reached || path.marks[k].in_target;
    }
    EXPECT_TRUE(reached);
  }
  const std::string file =
      (std::filesystem::temp_directory_path() / "dsrl_witness_test.csv").string();
  write_witnesses_csv(file, t, r);
  const env::TrajectoryFile back = env::read_trajectories_csv(file);
  EXPECT_EQ(back.labels, w.labels);
  std::filesystem::remove(file);
  // A bracket without a witness has nothing to write.
  OptimalResult none;
  none.task = "integrator";
  none.deadline = 4;
  none.points = 1;
  none.per_point.resize(1);
  EXPECT_THROW(witness_trajectories(t, none), InvalidArgument);
}

}  // namespace
}  // namespace dsrl::eval
