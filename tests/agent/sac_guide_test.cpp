// A SAC learner taught by demonstrations: the demonstration buffer holds exactly the environment's
// transitions, bad demonstrations are refused, corrections are asked for, and a guided run is
// deterministic and resumes exactly.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "dsrl/agent/sac_learner.h"
#include "dsrl/core/error.h"
#include "dsrl/env/rollout.h"

namespace dsrl::agent {
namespace {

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
  bool continuation(const Vector& state, int steps_left, bool /*reached*/, Rng& /*rng*/,
                    std::vector<Vector>& inputs) override {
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
  TowardsZero().continuation(d.s0, 6, false, unused, d.inputs);
  return d;
}

SacConfig small_config() {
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

TEST(SacGuide, DemonstrationBufferHoldsTheEnvironmentsTransitions) {
  const env::Env env = line();
  SacLearner learner(env, small_config(), 1, 100, guide());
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
  EXPECT_THROW(SacLearner(line(), small_config(), 1, 100, g), InvalidArgument);
  g = guide();
  g.demonstrations[0].inputs.resize(5);
  EXPECT_THROW(SacLearner(line(), small_config(), 1, 100, g), InvalidArgument);
  g = guide();
  g.config.curriculum_window = 0;
  EXPECT_THROW(SacLearner(line(), small_config(), 1, 100, g), InvalidArgument);
}

TEST(SacGuide, AsksForCorrectionsAfterFailedEpisodesAndLearnsFromThem) {
  auto teacher = std::make_shared<TowardsZero>();
  SacLearner learner(line(), small_config(), 2, 600, guide(teacher));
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

TEST(SacGuide, SameStateWithOneOrTwoThreadsAndResumesExactly) {
  SacConfig c = small_config();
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

TEST(SacGuide, ADisabledGuideKeepsTheLearnersColumns) {
  SacLearner a(line(), small_config(), 3, 200, SacGuide{});
  EXPECT_EQ(a.demonstrations(), nullptr);
  EXPECT_EQ(a.metric_names().size(), 6u);
  SacLearner b(line(), small_config(), 3, 200, guide());
  EXPECT_EQ(b.metric_names().size(), 11u);
}

}  // namespace
}  // namespace dsrl::agent
