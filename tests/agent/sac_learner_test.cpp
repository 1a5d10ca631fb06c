// SAC as a learner: counters, determinism across thread counts, exact save/load in the middle of
// an episode, the policy file, the action map onto the box, and a short learning check; a learner
// taught by demonstrations (its buffer holds exactly the environment's transitions, bad
// demonstrations are refused, corrections are asked for, determinism and exact resume).

#include "dsrl/agent/sac_learner.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "dsrl/core/error.h"
#include "dsrl/env/rollout.h"
#include "dsrl/task/registry.h"

namespace dsrl::agent {
namespace {

env::Env pendulum() {
  env::EnvConfig config;
  config.reward = reward::RewardKind::native;
  config.observation = env::ObservationKind::plain;
  return env::Env(task::builtin_task("pendulum"), config);
}

SacConfig small_config() {
  SacConfig c;
  c.hidden = {32, 32};
  c.batch_size = 64;
  return c;
}

std::string state_of(const Learner& learner) {
  ArchiveWriter out;
  learner.save(out);
  return out.bytes();
}

class StopAfter : public Callback {
 public:
  explicit StopAfter(std::int64_t steps) : steps_(steps) {}
  bool on_step(Learner& learner) override { return learner.counters().steps < steps_; }

 private:
  std::int64_t steps_;
};

TEST(SacLearner, CountsStepsEpisodesAndUpdates) {
  SacLearner learner(pendulum(), small_config(), 5, 400);
  learner.learn(400);
  EXPECT_EQ(learner.unit(), ProgressUnit::step);
  EXPECT_EQ(learner.counters().steps, 400);
  EXPECT_EQ(learner.counters().episodes, 2);  // Pendulum's episodes are 200 steps long
  EXPECT_EQ(learner.agent().num_updates(), 300);  // one per step after the 100 random ones
  const auto metrics = learner.take_metrics();
  EXPECT_EQ(metrics.back(), (Metric{"updates", 300.0}));
  EXPECT_TRUE(std::isnan(learner.take_metrics()[1].second));  // taken: nothing since
}

TEST(SacLearner, SameStateWithOneOrTwoThreads) {
  SacConfig c = small_config();
  SacLearner one(pendulum(), c, 5, 300);
  c.threads = 2;
  SacLearner two(pendulum(), c, 5, 300);
  one.learn(300);
  two.learn(300);
  EXPECT_EQ(state_of(one), state_of(two));
}

TEST(SacLearner, SaveAndLoadMidEpisodeContinuesExactly) {
  SacLearner full(pendulum(), small_config(), 7, 500), part(pendulum(), small_config(), 7, 500);
  full.learn(500);
  StopAfter stop(250);  // inside the second episode
  part.learn(500, &stop);
  ASSERT_EQ(part.counters().steps, 250);
  const std::string saved = state_of(part);
  SacLearner resumed(pendulum(), small_config(), 1234, 500);
  ArchiveReader in(saved, "test");
  resumed.load(in);
  EXPECT_TRUE(in.done());
  resumed.learn(500);
  EXPECT_EQ(state_of(full), state_of(resumed));
}

TEST(SacLearner, LoadRefusesAnotherNetwork) {
  SacLearner a(pendulum(), small_config(), 1, 200);
  a.learn(150);
  const std::string saved = state_of(a);
  SacConfig wider = small_config();
  wider.hidden = {64, 32};
  SacLearner b(pendulum(), wider, 1, 200);
  ArchiveReader in(saved, "ckpt");
  EXPECT_THROW(b.load(in), ParseError);
}

TEST(SacLearner, PolicyFileMapsTheMeanOntoTheActionBox) {
  SacLearner learner(pendulum(), small_config(), 3, 300);
  learner.learn(300);
  ArchiveWriter out;
  write_policy(learner, out);
  ArchiveReader in(out.bytes(), "policy");
  const PolicyModel model = read_policy(in);
  ASSERT_NE(model.sac, nullptr);
  EXPECT_EQ(model.observation_dim, 3);
  // By hand: tanh of the actor's first output, mapped from [-1, 1] onto [-2, 2].
  Eigen::MatrixXd obs(3, 2);
  obs << 1, -0.5, 0, 0.5, 0.3, -2;
  Eigen::MatrixXd actions(1, 2);
  model.factory()->act(obs, actions);
  nn::MlpBatch<float> batch(model.sac->actor, 2);
  batch.input() = obs.cast<float>();
  nn::forward(model.sac->actor, batch);
  for (int j = 0; j < 2; ++j) {
    const float expected = -2.0f + 0.5f * (std::tanh(batch.output()(0, j)) + 1.0f) * 4.0f;
    EXPECT_NEAR(actions(0, j), expected, 1e-6);
    EXPECT_LE(std::abs(actions(0, j)), 2.0);
  }
  Eigen::MatrixXd learner_actions(1, 2);
  learner.policy()()->act(obs, learner_actions);
  EXPECT_EQ(actions, learner_actions);
}

TEST(SacLearner, RejectsDiscreteActions) {
  env::EnvConfig config;
  config.observation = env::ObservationKind::time;
  const env::Env chain(task::builtin_task("chain"), config);
  EXPECT_THROW(SacLearner(chain, small_config(), 0, 100), InvalidArgument);
}

// Short learning check: Pendulum at RLtools' network and batch sizes with a larger learning rate,
// 5000 steps (measured about -147 on seeds 0-4; at 4000 steps one seed in five is still at -470),
// against about -1200 for the random policy.
TEST(SacLearner, LearnsPendulumQuickly) {
  SacConfig c;
  c.hidden = {64, 64};
  c.batch_size = 100;
  c.learning_rate = 1e-3;
  env::Env env = pendulum();
  // The five evaluation states dsrl train draws by default (eval-seed 1000003).
  std::vector<Vector> starts(5, Vector(2));
  Rng eval_rng(1'000'003);
  for (Vector& s0 : starts) env.task().initial().sample(eval_rng, s0);
  double total = 0;
  for (std::uint64_t seed : {0, 1, 2}) {
    SacLearner learner(env, c, seed, 5000);
    learner.learn(5000);
    const auto policy = learner.policy()();
    double mean = 0;
    for (const Vector& s0 : starts) mean += env::rollout(env, *policy, s0).episode_return / 5.0;
    EXPECT_GT(mean, -400) << "seed " << seed;
    total += mean;
  }
  EXPECT_GT(total / 3, -250);
}

// ---- taught by demonstrations ----------------------------------------------------------------

Vector v(std::initializer_list<double> values) { return make_vector(values); }

// x_{k+1} = x_k + u_k, |u| <= 1, x0 in [1, 4], target [-0.5, 0.5], T = 6: from x0 the target is
// reached by step ceil(x0 - 0.5) <= 4 at full speed towards 0.
env::Env line() {
  task::TaskDefinition d;
  d.name = "line";
  d.plant = std::make_unique<plant::LinearPlant>(Matrix::Zero(1, 1), Matrix::Ones(1, 1), 1.0,
                                                 plant::LinearPlant::Time::continuous);
  d.actions = task::ActionSpace::box(v({-1}), v({1}));
  d.initial = Box(v({1}), v({4}));
  d.target = Region(Ball(v({0}), 0.5));
  d.deadline = 6;
  return env::Env(task::Task(std::move(d)), env::EnvConfig{});
}

// Towards 0 at full speed, then hold: deadline-safe from every state that can still reach.
class TowardsZero final : public Demonstrator {
 public:
  bool continuation(const Vector& state, int steps_left, bool /*reached*/,
                    std::span<const Vector> warm_start, Rng& /*rng*/,
                    std::vector<Vector>& inputs) override {
    // The policy's own inputs from `state`, never more than the steps left.
    EXPECT_LE(static_cast<int>(warm_start.size()), steps_left);
    ++calls;
    inputs.clear();
    double x = state[0];
    for (int k = 0; k < steps_left; ++k) {
      inputs.push_back(v({std::clamp(-x, -1.0, 1.0)}));
      x += inputs.back()[0];
    }
    return true;
  }
  int calls = 0;
};

Demonstration towards_zero(double x0) {
  Demonstration d{v({x0}), {}};
  Rng unused(0);
  TowardsZero().continuation(d.s0, 6, false, {}, unused, d.inputs);
  return d;
}

SacConfig guided_config() {
  SacConfig c;
  c.hidden = {16, 16};
  c.batch_size = 16;
  c.learning_starts = 20;
  c.demo_share = 0.25;
  c.bc_weight = 1.0;
  c.gamma = 1.0;
  return c;
}

SacGuide guide(std::shared_ptr<Demonstrator> demonstrator = std::make_shared<TowardsZero>()) {
  SacGuide g;
  g.enabled = true;
  g.demonstrations = {towards_zero(1.2), towards_zero(3.7)};
  g.demonstrator = std::move(demonstrator);
  g.config.curriculum_step = 1;
  g.config.curriculum_window = 3;
  g.config.capacity = 400;
  return g;
}

TEST(SacGuide, DemonstrationBufferHoldsTheEnvironmentsTransitions) {
  const env::Env env = line();
  SacLearner learner(env, guided_config(), 1, 100, guide());
  const ReplayBuffer& demos = *learner.demonstrations();
  ASSERT_EQ(demos.size(), 12);  // two demonstrations of T = 6 transitions
  int column = 0;
  for (double x0 : {1.2, 3.7}) {
    const Demonstration d = towards_zero(x0);
    env::Env replay = env;
    replay.reset(d.s0);
    for (const Vector& u : d.inputs) {
      Eigen::VectorXf obs(replay.observation_dim()), next(replay.observation_dim());
      replay.observation(obs);
      const env::StepResult r = replay.step(u);
      replay.observation(next);
      EXPECT_EQ(Eigen::VectorXf(demos.obs().col(column)), obs);
      EXPECT_EQ(Eigen::VectorXf(demos.next_obs().col(column)), next);
      EXPECT_FLOAT_EQ(demos.actions()(0, column), static_cast<float>(u[0]));  // box is [-1, 1]
      EXPECT_EQ(demos.rewards()(column), static_cast<float>(r.reward));
      EXPECT_EQ(demos.terminated()(column), r.terminated ? 1.0f : 0.0f);
      ++column;
    }
    EXPECT_TRUE(replay.summary().deadline_safe);
  }
}

TEST(SacGuide, RefusesDemonstrationsThatAreNotDeadlineSafe) {
  SacGuide g = guide();
  g.demonstrations[0].inputs.assign(6, v({1}));  // away from the target
  EXPECT_THROW(SacLearner(line(), guided_config(), 1, 100, g), InvalidArgument);
  g = guide();
  g.demonstrations[0].inputs.resize(5);
  EXPECT_THROW(SacLearner(line(), guided_config(), 1, 100, g), InvalidArgument);
  g = guide();
  g.config.curriculum_window = 0;
  EXPECT_THROW(SacLearner(line(), guided_config(), 1, 100, g), InvalidArgument);
}

TEST(SacGuide, AsksForCorrectionsAfterFailedEpisodesAndLearnsFromThem) {
  auto teacher = std::make_shared<TowardsZero>();
  SacLearner learner(line(), guided_config(), 2, 600, guide(teacher));
  learner.learn(600);
  const auto metrics = learner.take_metrics();
  const auto corrections = std::find_if(metrics.begin(), metrics.end(),
                                        [](const Metric& m) { return m.first == "corrections"; });
  ASSERT_NE(corrections, metrics.end());
  // Random actions for the first steps fail most episodes. A continuation from a state that can
  // no longer reach in time is not deadline-safe and is not added.
  EXPECT_GT(teacher->calls, 0);
  EXPECT_GT(corrections->second, 0);
  EXPECT_LE(corrections->second, teacher->calls);
  EXPECT_GT(learner.demonstrations()->size(), 12);
}

// Finds nothing; remembers what it was asked.
class NeverFinds final : public Demonstrator {
 public:
  bool continuation(const Vector& /*state*/, int steps_left, bool /*reached*/,
                    std::span<const Vector> warm_start, Rng& /*rng*/,
                    std::vector<Vector>& /*inputs*/) override {
    steps.push_back(steps_left);
    warm.push_back(static_cast<int>(warm_start.size()));
    return false;
  }
  std::vector<int> steps, warm;
};

TEST(SacGuide, AFailedCorrectionSearchAsksAgainHalfwayBackWithThePolicysInputs) {
  auto teacher = std::make_shared<NeverFinds>();
  SacGuide g = guide(teacher);
  g.config.curriculum_share = 0;  // every episode starts at step 0 of the initial box
  g.config.correction_probes = 2;
  SacLearner learner(line(), guided_config(), 4, 300, g);
  learner.learn(300);
  ASSERT_FALSE(teacher->steps.empty());
  // The line's episodes never end early (no unsafe set, no limits): every warm start is the
  // policy's inputs from the asked state to the deadline, T - t of them.
  for (std::size_t i = 0; i < teacher->steps.size(); ++i)
    EXPECT_EQ(teacher->warm[i], teacher->steps[i]);
  // Steps left after a failure at t > 0: the second probe asks at t / 2 (rounded down), so with
  // T - t left first, T - floor(t / 2) next; a first probe at t = 0 (6 left) is not repeated.
  int pairs = 0;
  for (std::size_t i = 0; i < teacher->steps.size(); ++i) {
    const int t = 6 - teacher->steps[i];
    if (t == 0) continue;
    ASSERT_LT(i + 1, teacher->steps.size());
    EXPECT_EQ(teacher->steps[i + 1], 6 - t / 2);
    ++pairs;
    ++i;
  }
  EXPECT_GT(pairs, 0);
  const auto metrics = learner.take_metrics();
  const auto searches = std::find_if(metrics.begin(), metrics.end(), [](const Metric& m) {
    return m.first == "correction_searches";
  });
  ASSERT_NE(searches, metrics.end());
  EXPECT_EQ(searches->second, static_cast<double>(teacher->steps.size()));
  g.config.correction_probes = 0;
  EXPECT_THROW(SacLearner(line(), guided_config(), 4, 300, g), InvalidArgument);
}

TEST(SacGuide, SameStateWithOneOrTwoThreadsAndResumesExactly) {
  SacConfig c = guided_config();
  SacLearner full(line(), c, 7, 500, guide());
  full.learn(500);
  c.threads = 2;
  SacLearner two(line(), c, 7, 500, guide());
  two.learn(500);
  EXPECT_EQ(state_of(full), state_of(two));
  c.threads = 1;
  SacLearner part(line(), c, 7, 500, guide());
  StopAfter stop(253);
  part.learn(500, &stop);
  ASSERT_EQ(part.counters().steps, 253);
  const std::string saved = state_of(part);
  SacGuide shell = guide();
  shell.demonstrations.clear();  // a resumed learner reads them from its checkpoint
  SacLearner resumed(line(), c, 99, 500, shell);
  ArchiveReader in(saved, "test");
  resumed.load(in);
  EXPECT_TRUE(in.done());
  resumed.learn(500);
  EXPECT_EQ(state_of(full), state_of(resumed));
}

// Hand-counted: a witness is tight when T - reach < T / 5.
TEST(SacGuide, TargetEntropyFallsByTheShareOfWitnessesThatBarelyMakeTheDeadline) {
  const std::vector<int> t14 = {14, 12, 11, 3};  // 14 and 12 are tight (0, 2 steps to spare)
  EXPECT_DOUBLE_EQ(guided_target_entropy(1, t14, 14), -1.5);
  const std::vector<int> t30 = {30, 25, 24};  // 24 has 6 = T / 5 steps to spare: not tight
  EXPECT_DOUBLE_EQ(guided_target_entropy(2, t30, 30), -2.0 - 2.0 / 3.0);
  const std::vector<int> early = {1, 2, 3};
  EXPECT_DOUBLE_EQ(guided_target_entropy(3, early, 30), -3.0);  // SB3's where all have time
  EXPECT_THROW(guided_target_entropy(1, {}, 10), InvalidArgument);
  const std::vector<int> late = {11};
  EXPECT_THROW(guided_target_entropy(1, late, 10), InvalidArgument);
  const std::vector<int> zero = {0};
  EXPECT_THROW(guided_target_entropy(1, zero, 10), InvalidArgument);
  EXPECT_THROW(guided_target_entropy(0, early, 30), InvalidArgument);
}

TEST(SacGuide, DerivesItsTargetEntropyFromItsDemonstrationsUnlessGivenAndAfterLoad) {
  // Waits four steps at 1.2, then reaches at step 5 of T = 6 (tight); towards_zero(3.7) reaches
  // at step 4 (two to spare).
  SacGuide g = guide();
  g.demonstrations[0].inputs = {v({0}), v({0}), v({0}), v({0}), v({-1}), v({0})};
  SacConfig c = guided_config();
  SacLearner derived(line(), c, 5, 300, g);
  EXPECT_DOUBLE_EQ(derived.agent().target_entropy(), -1.5);
  StopAfter stop(120);
  derived.learn(300, &stop);
  SacGuide shell = g;
  shell.demonstrations.clear();
  SacLearner resumed(line(), c, 5, 300, shell);
  EXPECT_DOUBLE_EQ(resumed.agent().target_entropy(), -1.0);  // no demonstrations yet
  ArchiveReader in(state_of(derived), "test");
  resumed.load(in);
  EXPECT_DOUBLE_EQ(resumed.agent().target_entropy(), -1.5);
  c.target_entropy = -0.25;
  SacLearner given(line(), c, 5, 300, g);
  EXPECT_DOUBLE_EQ(given.agent().target_entropy(), -0.25);
  EXPECT_DOUBLE_EQ(SacLearner(line(), guided_config(), 5, 300, SacGuide{}).agent().target_entropy(),
                   -1.0);
}

TEST(SacGuide, ADisabledGuideKeepsTheLearnersColumns) {
  SacLearner a(line(), guided_config(), 3, 200, SacGuide{});
  EXPECT_EQ(a.demonstrations(), nullptr);
  EXPECT_EQ(a.metric_names().size(), 6u);
  SacLearner b(line(), guided_config(), 3, 200, guide());
  EXPECT_EQ(b.metric_names().size(), 13u);
}

}  // namespace
}  // namespace dsrl::agent
