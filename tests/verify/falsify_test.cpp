// falsify: the robustness sign against env's outcome, the known failing region, determinism,
// outputs and errors.

#include "dsrl/verify/falsification/falsify.h"

#include <gtest/gtest.h>

#include <set>

#include "dsrl/core/error.h"

#include <sstream>

#include "dsrl/env/policy.h"
#include "dsrl/env/rollout.h"
#include "dsrl/task/registry.h"
#include "verify/known_cases.h"

namespace dsrl::verify {
namespace {

using testing::saturated_controller;
using testing::saturated_task;

env::Env plain_env(const task::Task& task) {
  env::EnvConfig config;
  config.observation = env::ObservationKind::plain;
  return env::Env(task, config);
}

TEST(EpisodeRobustness, SignIsTheDeadlineSafeOutcome) {
  // Random action sequences on tasks with ball and box sets and a state limit: rho > 0 means
  // deadline-safe, rho < 0 not (0, the boundary, is not judged).
  for (const std::string name : {"dcmotor", "attitude", "attitude-reach", "saturated-2d"}) {
    const task::Task task = name == "saturated-2d" ? saturated_task(2) : task::builtin_task(name);
    env::Env env = plain_env(task);
    EpisodeRobustness rho(task, env.deadline());
    Rng rng(41);
    env::RandomPolicy policy(task.actions(), rng);
    std::vector<env::Trajectory> trajectories;
    const std::vector<env::EpisodeSummary> episodes = env::play_episodes(env, policy, rng, 3000, &trajectories);
    int positive = 0, negative = 0;
    for (std::size_t i = 0; i < episodes.size(); ++i) {
      const double r = rho(trajectories[i]);
      if (r > 1e-9) {
        ++positive;
        EXPECT_TRUE(episodes[i].deadline_safe) << name << " episode " << i << " rho " << r;
      } else if (r < -1e-9) {
        ++negative;
        EXPECT_FALSE(episodes[i].deadline_safe) << name << " episode " << i << " rho " << r;
      }
    }
    EXPECT_GT(negative, 100) << name;
    if (name != "attitude" && name != "attitude-reach") {
      EXPECT_GT(positive, 20) << name;
    }
  }
}

Subject known_subject() {
  return network_subject(saturated_controller(1), plain_env(saturated_task(1)), "saturated");
}

TEST(Falsify, FindsTheKnownFailingRegion) {
  const Subject subject = known_subject();
  for (FalsifyMethod method : {FalsifyMethod::random, FalsifyMethod::global, FalsifyMethod::crs2,
                               FalsifyMethod::direct_l, FalsifyMethod::isres, FalsifyMethod::mlsl,
                               FalsifyMethod::local}) {
    FalsifyConfig config;
    config.method = method;
    config.budget = 400;
    config.seed = 3;
    const FalsifyResult r = falsify(subject, config);
    const std::string name = to_string(method);
    EXPECT_EQ(r.simulations, 400) << name;
    ASSERT_FALSE(r.counterexamples.empty()) << name;
    ASSERT_TRUE(r.first_counterexample.has_value()) << name;
    EXPECT_LT(r.min_robustness, 0.0) << name;
    EXPECT_FALSE(testing::saturated_safe(r.worst_x0)) << name << " " << r.worst_x0[0];
    bool collision = false, miss = false;
    for (const Counterexample& c : r.counterexamples) {
      EXPECT_FALSE(testing::saturated_safe(c.x0)) << name << " " << c.x0[0];
      EXPECT_LE(c.robustness, 1e-9) << name;
      collision = collision || (c.x0[0] >= 2.5 && c.x0[0] <= 2.7 && c.outcome == eval::Outcome::collision);
      miss = miss || (c.x0[0] > 3.0 && c.outcome != eval::Outcome::deadline_safe);
    }
    EXPECT_TRUE(miss) << name;
    if (method == FalsifyMethod::random) {
      EXPECT_TRUE(collision);
    }
    // The worst trajectory is the worst state's episode.
    ASSERT_FALSE(r.worst_trajectory.states.empty());
    EXPECT_EQ(r.worst_trajectory.states.front(), r.worst_x0);
  }
}

TEST(Falsify, GlobalSearchPlaysTheCornersFirst) {
  // 2-D: every corner has |y0| = 4 > 3, so the first four simulations are four counterexamples,
  // one per corner. 1-D: of the corners 0 and 4 only 4 fails, so it is found by the second.
  const Subject two = network_subject(saturated_controller(2), plain_env(saturated_task(2)), "2d");
  FalsifyConfig config;
  config.method = FalsifyMethod::global;
  config.budget = 30;
  config.seed = 4;
  const FalsifyResult r = falsify(two, config);
  ASSERT_GE(r.counterexamples.size(), 4u);
  std::set<std::pair<double, double>> corners;
  for (std::size_t i = 0; i < 4; ++i) {
    const Counterexample& c = r.counterexamples[i];
    EXPECT_EQ(c.simulation, static_cast<int>(i) + 1);
    EXPECT_TRUE(c.x0[0] == 0.0 || c.x0[0] == 4.0) << c.x0.transpose();
    EXPECT_EQ(std::abs(c.x0[1]), 4.0) << c.x0.transpose();
    corners.insert({c.x0[0], c.x0[1]});
  }
  EXPECT_EQ(corners.size(), 4u);
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    FalsifyConfig first;
    first.method = FalsifyMethod::global;
    first.budget = 100;
    first.seed = seed;
    first.stop_at_first = true;
    const FalsifyResult one = falsify(known_subject(), first);
    ASSERT_TRUE(one.first_counterexample.has_value());
    EXPECT_LE(*one.first_counterexample, 2) << "seed " << seed;
    EXPECT_EQ(one.counterexamples.front().x0[0], 4.0);
  }
}

TEST(Falsify, SameSeedSameResultAndStopsAtTheFirst) {
  const Subject subject = known_subject();
  FalsifyConfig config;
  config.budget = 200;
  config.seed = 8;
  const FalsifyResult a = falsify(subject, config), b = falsify(subject, config);
  EXPECT_EQ(a.simulations, b.simulations);
  EXPECT_EQ(a.min_robustness, b.min_robustness);
  EXPECT_EQ(a.counterexamples.size(), b.counterexamples.size());
  config.stop_at_first = true;
  config.method = FalsifyMethod::local;
  const FalsifyResult first = falsify(subject, config);
  ASSERT_TRUE(first.first_counterexample.has_value());
  EXPECT_EQ(first.simulations, *first.first_counterexample);
}

TEST(Falsify, WritesCsvAndJson) {
  const Subject subject = known_subject();
  FalsifyConfig config;
  config.method = FalsifyMethod::random;
  config.budget = 50;
  const FalsifyResult r = falsify(subject, config);
  std::ostringstream csv;
  write_counterexamples_csv(csv, r, 1);
  EXPECT_EQ(csv.str().substr(0, csv.str().find('\n')),
            "simulation,x0_1,robustness,outcome,reach_step,collision_step,failure_step");
  std::ostringstream trajectory;
  write_trajectory_csv(trajectory, r.worst_trajectory);
  EXPECT_EQ(trajectory.str().substr(0, trajectory.str().find('\n')),
            "step,x_1,u_1,in_target,in_unsafe,outside_limits");
  const nlohmann::json j = to_json(r);
  EXPECT_EQ(j.at("simulations"), 50);
  EXPECT_EQ(j.at("counterexamples").size(), r.counterexamples.size());
  EXPECT_TRUE(j.at("counterexamples")[0].at("x0").is_array());
  EXPECT_TRUE(j.at("counterexamples")[0].at("outcome").is_string());
  EXPECT_TRUE(j.at("min_robustness").is_number());
}

TEST(Falsify, RejectsABadBudgetOrBox) {
  const Subject subject = known_subject();
  FalsifyConfig zero;
  zero.budget = 0;
  EXPECT_THROW(falsify(subject, zero), InvalidArgument);
  FalsifyConfig outside;
  outside.search_box = Box(make_vector({-1.0}), make_vector({1.0}));
  EXPECT_THROW(falsify(subject, outside), InvalidArgument);
  EXPECT_THROW(parse_falsify_method("annealing"), InvalidArgument);
}

}  // namespace
}  // namespace dsrl::verify
