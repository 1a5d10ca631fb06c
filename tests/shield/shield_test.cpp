#include "dsrl/shield/shield.h"

#include <gtest/gtest.h>

#include <cmath>

#include "dsrl/core/error.h"
#include "dsrl/shield/shielded_episodes.h"
#include "dsrl/shield/disturbance.h"
#include "eval/integrator_task.h"
#include "nn/alloc_counter.h"
#include "shield/shield_internal.h"

namespace dsrl::shield {
namespace {

// x_{k+1} = x_k + u_k exactly, |u| <= 1, target [-0.5, 0.5]: from x0 the target is reachable by
// step T iff x0 <= T + 0.5.
task::Task integrator(int deadline) { return eval::testing::integrator_task(deadline, false); }

// The same with an unsafe box [-3.5, -2.5], an unsafe ball of radius 1.5 around -10 and the state
// limit [-20, 20].
task::Task walled_integrator() {
  task::TaskDefinition d = integrator(12).definition();
  d.unsafe = {Region(Box(make_vector({-3.5}), make_vector({-2.5}))), Region(Ball(make_vector({-10}), 1.5))};
  d.state_limit = Box(make_vector({-20}), make_vector({20}));
  return task::Task(std::move(d));
}

class ConstantPolicy final : public env::Policy {
 public:
  explicit ConstantPolicy(double u) : u_(u) {}
  void act(const Eigen::Ref<const Matrix>&, Eigen::Ref<Matrix> actions) override { actions.setConstant(u_); }

 private:
  double u_;
};

env::Env plain_env(task::Task task) {
  env::EnvConfig config;
  config.observation = env::ObservationKind::plain;
  return env::Env(std::move(task), config);
}

TEST(Shield, ASafeControllerPassesUnchanged) {
  // -1 every step from 8 reaches 0 at step 8 of 12: every step's own rollout is deadline-safe.
  const env::Env env = plain_env(integrator(12));
  ConstantPolicy toward(-1.0);
  Rng rng(1);
  const ShieldedEpisode e = run_shielded(env, toward, make_vector({8}), ShieldConfig{}, rng);
  EXPECT_EQ(e.source, PlanSource::search);
  EXPECT_TRUE(e.episode.deadline_safe);
  EXPECT_EQ(e.interventions(), 0);
  ASSERT_EQ(e.checks.size(), 12u);
  for (Check c : e.checks) EXPECT_EQ(c, Check::controller);
  for (const Vector& u : e.trajectory.actions) EXPECT_EQ(u[0], -1.0);
}

// The checks run every control step; only a witness search (the last resort) may allocate.
TEST(Shield, ItsChecksAllocateNothing) {
  for (reward::RewardKind kind : {reward::RewardKind::ds, reward::RewardKind::stl}) {
    env::EnvConfig config;
    config.observation = env::ObservationKind::plain;
    config.reward = kind;
    env::Env episode(integrator(12), config);
    ConstantPolicy toward(-1.0);
    Shield shield(episode, toward, ShieldConfig{});
    Rng rng(4);
    for (int run = 0; run < 2; ++run) {  // the first run sizes every buffer
      episode.reset(make_vector({8}));
      ASSERT_EQ(shield.reset(episode, rng), PlanSource::search);
      dsrl::testing::AllocationGuard guard;
      while (!episode.episode_done()) {
        const StepDecision& d = shield.step(episode, rng);
        EXPECT_EQ(d.check, Check::controller);
        episode.step(d.action);
      }
      if (run == 1) EXPECT_EQ(guard.stats().count, 0u) << reward::to_string(kind);
    }
    EXPECT_TRUE(episode.summary().deadline_safe);
  }
}

TEST(Shield, KeepsTheDeadlineAgainstAControllerThatRunsAway) {
  const env::Env env = plain_env(integrator(12));
  ConstantPolicy away(1.0);
  for (bool search : {true, false}) {
    ShieldConfig config;
    config.search = search;
    Rng rng(2);
    const std::vector<Vector> plan(12, make_vector({-1}));
    const ShieldedEpisode e = run_shielded(env, away, make_vector({8}), config, rng, plan);
    EXPECT_EQ(e.source, PlanSource::given);
    EXPECT_TRUE(e.episode.deadline_safe) << "search " << search;
    EXPECT_GE(e.interventions(), 1);
  }
}

TEST(Shield, TheChecksRunInOrder) {
  // Plan: -1 for 12 steps from 8. +1 every step: from 9 the controller's own rollout never reaches,
  // the plan shifted (11 x -1) reaches 0 at step 10: accepted as `fallback`. From 10 the shifted
  // plan (10 x -1) reaches 0 at step 12: `fallback` again. From 11 with 9 steps left nothing
  // reaches (11 > 9.5), so the search fails too: rejected, the plan's -1 takes the state back to 9.
  const env::Env env = plain_env(integrator(12));
  ConstantPolicy away(1.0);
  for (bool search : {true, false}) {
    ShieldConfig config;
    config.search = search;
    Rng rng(8);
    const std::vector<Vector> plan(12, make_vector({-1}));
    const ShieldedEpisode e = run_shielded(env, away, make_vector({8}), config, rng, plan);
    ASSERT_EQ(e.checks.size(), 12u);
    EXPECT_EQ(e.checks[0], Check::fallback);
    EXPECT_EQ(e.checks[1], Check::fallback);
    EXPECT_EQ(e.checks[2], Check::rejected);
    EXPECT_EQ(e.trajectory.states[3][0], 9.0);
    EXPECT_TRUE(e.episode.deadline_safe);
    for (std::size_t k = 0; k < e.checks.size(); ++k)
      EXPECT_EQ(e.trajectory.intervened[k], e.checks[k] == Check::rejected) << k;
  }
}

TEST(Shield, WithoutSearchTheFirstPlanIsTheControllersOwnRolloutIfSafe) {
  const env::Env env = plain_env(integrator(12));
  ShieldConfig config;
  config.search = false;
  ConstantPolicy toward(-1.0), away(1.0);
  Rng rng(3);
  EXPECT_EQ(run_shielded(env, toward, make_vector({8}), config, rng).source, PlanSource::controller);
  const ShieldedEpisode e = run_shielded(env, away, make_vector({8}), config, rng);
  EXPECT_EQ(e.source, PlanSource::none);
  for (Check c : e.checks) EXPECT_EQ(c, Check::pass);
  EXPECT_FALSE(e.episode.deadline_safe);
}

TEST(Shield, NoPlanFromAnUnreachableState) {
  // 10 > 5 + 0.5: nothing reaches the target in 5 steps; the controller passes through.
  const env::Env env = plain_env(integrator(5));
  ConstantPolicy toward(-1.0);
  Rng rng(4);
  const ShieldedEpisode e = run_shielded(env, toward, make_vector({10}), ShieldConfig{}, rng);
  EXPECT_EQ(e.source, PlanSource::none);
  EXPECT_TRUE(e.initial_plan.empty());
  EXPECT_EQ(e.checks.size(), 5u);
  for (Check c : e.checks) EXPECT_EQ(c, Check::pass);
}

TEST(Shield, OnTheLastStepTheSuccessorMustReach) {
  // T = 1 from 0.9: +1 lands at 1.9, outside the target, so the plan's -1 (to -0.1) is applied.
  const env::Env env = plain_env(integrator(1));
  ConstantPolicy away(1.0);
  Rng rng(5);
  const std::vector<Vector> plan = {make_vector({-1})};
  const ShieldedEpisode e = run_shielded(env, away, make_vector({0.9}), ShieldConfig{}, rng, plan);
  ASSERT_EQ(e.checks.size(), 1u);
  EXPECT_EQ(e.checks[0], Check::rejected);
  EXPECT_DOUBLE_EQ(e.trajectory.states.back()[0], -0.1);
  EXPECT_TRUE(e.episode.deadline_safe);
}

TEST(Shield, RefusesAPlanThatIsNotDeadlineSafeOrMisfits) {
  const env::Env env = plain_env(integrator(12));
  ConstantPolicy away(1.0);
  Rng rng(6);
  const std::vector<Vector> wrong(12, make_vector({1}));
  EXPECT_THROW(run_shielded(env, away, make_vector({8}), ShieldConfig{}, rng, wrong), InvalidArgument);
  const std::vector<Vector> short_plan(11, make_vector({-1}));
  EXPECT_THROW(run_shielded(env, away, make_vector({8}), ShieldConfig{}, rng, short_plan), InvalidArgument);
}

TEST(Shield, RefusesDiscreteActions) {
  task::TaskDefinition d;
  d.name = "discrete-integrator";
  d.plant = std::make_unique<plant::LinearPlant>(Matrix::Zero(1, 1), Matrix::Ones(1, 1), 1.0,
                                                 plant::LinearPlant::Time::continuous);
  d.actions = task::ActionSpace::discrete({make_vector({-1}), make_vector({1})});
  d.initial = Box(make_vector({0}), make_vector({10}));
  d.target = Region(Ball(make_vector({0}), 0.5));
  d.deadline = 12;
  const env::Env env = plain_env(task::Task(std::move(d)));
  ConstantPolicy away(0.0);
  EXPECT_THROW(Shield(env, away, ShieldConfig{}), InvalidArgument);
}

TEST(Shield, RefusesABadBudget) {
  const env::Env env = plain_env(integrator(12));
  ConstantPolicy away(1.0);
  ShieldConfig config;
  config.step_budget.max_iterations = -1;
  EXPECT_THROW(Shield(env, away, config), InvalidArgument);
}

TEST(ParseBudget, IterationsOrTime) {
  EXPECT_EQ(parse_budget("40").max_iterations, 40);
  EXPECT_EQ(parse_budget("40").max_starts, 1);
  EXPECT_DOUBLE_EQ(parse_budget("5ms").max_seconds, 0.005);
  EXPECT_DOUBLE_EQ(parse_budget("0.25s").max_seconds, 0.25);
  for (const char* bad : {"-1", "0", "0ms", "1.5", "abc", "", "ms", "-5ms", "nan", "inf"})
    EXPECT_THROW(parse_budget(bad), InvalidArgument) << bad;
}

TEST(ConservativeTask, ShrinksTheTargetAndGrowsTheRest) {
  const task::Task task = walled_integrator();
  const task::Task judge = conservative_task(task, 0.2);
  // target radius 0.5 - 0.2 = 0.3
  EXPECT_TRUE(judge.target().contains(make_vector({0.29})));
  EXPECT_FALSE(judge.target().contains(make_vector({0.31})));
  // unsafe box [-3.5, -2.5] grown to [-3.7, -2.3]; ball radius 1.5 -> 1.7 around -10
  EXPECT_TRUE(judge.in_unsafe(make_vector({-2.31})));
  EXPECT_FALSE(judge.in_unsafe(make_vector({-2.29})));
  EXPECT_TRUE(judge.in_unsafe(make_vector({-8.31})));
  EXPECT_FALSE(judge.in_unsafe(make_vector({-8.29})));
  // limit [-20, 20] -> [-19.8, 19.8]
  EXPECT_TRUE(judge.within_limits(make_vector({19.79})));
  EXPECT_FALSE(judge.within_limits(make_vector({19.81})));
  EXPECT_TRUE(task.within_limits(make_vector({19.81})));
}

TEST(ConservativeTask, RefusesAMarginThatEmptiesTheTarget) {
  const task::Task task = integrator(12);
  EXPECT_THROW(conservative_task(task, 0.5), InvalidArgument);
  EXPECT_THROW(conservative_task(task, -0.1), InvalidArgument);
  EXPECT_THROW(conservative_task(task, std::nan("")), InvalidArgument);
  EXPECT_NO_THROW(conservative_task(task, 0.49));
}

TEST(ConservativeTask, TheShieldJudgesWithIt) {
  // With margin 0.3 the target is [-0.2, 0.2]: T = 1 from 0.9 needs u <= -0.7, so the plan's -0.5
  // (to 0.4, inside the task's target but not the shrunk one) is refused.
  const env::Env env = plain_env(integrator(1));
  ConstantPolicy away(1.0);
  ShieldConfig config;
  config.margin = 0.3;
  Rng rng(7);
  const std::vector<Vector> half = {make_vector({-0.5})};
  EXPECT_THROW(run_shielded(env, away, make_vector({0.9}), config, rng, half), InvalidArgument);
  const std::vector<Vector> full = {make_vector({-1})};
  EXPECT_TRUE(run_shielded(env, away, make_vector({0.9}), config, rng, full).episode.deadline_safe);
}

TEST(Disturbance, IsBoundedAndSeeded) {
  const task::Task task = integrator(12);
  Disturbance d;
  d.state = 0.1;
  d.seed = 9;
  const task::Task a = disturbed_task(task, d, 0), b = disturbed_task(task, d, 0), c = disturbed_task(task, d, 1);
  Vector xa(1), xb(1), xc(1);
  a.plant().step(make_vector({0}), make_vector({0}), xa);
  b.plant().step(make_vector({0}), make_vector({0}), xb);
  c.plant().step(make_vector({0}), make_vector({0}), xc);
  EXPECT_LE(std::abs(xa[0]), 0.1);
  EXPECT_NE(xa[0], 0.0);
  EXPECT_EQ(xa[0], xb[0]);
  EXPECT_NE(xa[0], xc[0]);
}

TEST(Disturbance, PerturbsALinearPlantsMatrices) {
  // x' = u with B = 1 perturbed by at most 10 %: one step from 0 with u = 1 lands in [0.9, 1.1].
  const task::Task task = integrator(12);
  for (std::uint64_t stream = 0; stream < 20; ++stream) {
    Disturbance d;
    d.parameters = 0.1;
    const task::Task t = disturbed_task(task, d, stream);
    Vector x(1);
    t.plant().step(make_vector({0}), make_vector({1}), x);
    EXPECT_GE(x[0], 0.9);
    EXPECT_LE(x[0], 1.1);
  }
}

TEST(Disturbance, Parses) {
  EXPECT_DOUBLE_EQ(parse_disturbance("0.05", 1).state, 0.05);
  EXPECT_DOUBLE_EQ(parse_disturbance("0.05,0.1", 1).parameters, 0.1);
  for (const char* bad : {"-1", "x", "0.1,", "0.1,-2", ""}) EXPECT_THROW(parse_disturbance(bad, 1), InvalidArgument) << bad;
}

TEST(EvaluateShielded, DoesNotDependOnTheThreadCount) {
  const env::Env env = plain_env(integrator(8));
  const std::vector<Vector> states = eval::evaluation_states(env.task(), 40, 3);
  const env::PolicyFactory away = [] { return std::make_unique<ConstantPolicy>(1.0); };
  eval::EvaluationConfig one;
  one.seed = 11;
  eval::EvaluationConfig two = one;
  two.threads = 2;
  const ShieldConfig shield;
  const ShieldedEvaluation a = evaluate_shielded(env, away, states, &shield, one);
  const ShieldedEvaluation b = evaluate_shielded(env, away, states, &shield, two);
  EXPECT_EQ(a.result.deadline_safe, b.result.deadline_safe);
  EXPECT_EQ(a.interventions, b.interventions);
  EXPECT_EQ(a.guaranteed, b.guaranteed);
  // The guarantee: every state with a first plan is deadline-safe; x0 <= 8.5 has one.
  EXPECT_EQ(a.guaranteed_safe, a.guaranteed);
  EXPECT_GT(a.guaranteed, 0);
  // Alone, +1 every step never reaches the target from x0 >= 0 (x_k >= k >= 1 > 0.5).
  const ShieldedEvaluation alone = evaluate_shielded(env, away, states, nullptr, one);
  EXPECT_EQ(alone.result.deadline_safe, 0);
  EXPECT_EQ(alone.interventions, 0);
}

}  // namespace
}  // namespace dsrl::shield
