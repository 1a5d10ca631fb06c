// certify on closed loops with known deadline-safe sets, its soundness against simulation on
// random networks and observations, and its one-line errors.

#include "dsrl/verify/certification/certify.h"

#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <sstream>

#include "dsrl/core/error.h"
#include "dsrl/env/rollout.h"
#include "dsrl/eval/evaluate.h"
#include "dsrl/task/registry.h"
#include "support/scratch.h"
#include "verify/known_cases.h"

namespace dsrl::verify {
namespace {

using testing::saturated_controller;
using testing::saturated_task;

// A test name part: letters, digits and underscores only.
std::string name_part(std::string text) {
  for (char& ch : text)
    if (ch == '-') ch = '_';
  return text;
}

env::Env make_env(const task::Task& task, env::ObservationKind kind,
                  reward::RewardKind reward = reward::RewardKind::ds) {
  env::EnvConfig config;
  config.observation = kind;
  config.reward = reward;
  return env::Env(task, config);
}

int extra_inputs(const env::Env& env) { return env.observation_dim() - env.task().state_dim(); }

struct KnownCase {
  int dim;
  env::ObservationKind observation;
  double truth;
  BoundMethod bounds;
};

class KnownAnswer : public ::testing::TestWithParam<KnownCase> {};

TEST_P(KnownAnswer, BracketsTheTrueFractionAndNarrowsToOnePercent) {
  const KnownCase c = GetParam();
  const env::Env env = make_env(saturated_task(c.dim), c.observation);
  const Subject subject =
      network_subject(saturated_controller(c.dim, extra_inputs(env)), env, "saturated feedback");
  CertifyConfig config;
  config.tolerance = 0.01;
  config.max_seconds = 20.0;
  config.bounds = c.bounds;
  const CertifyResult r = certify(subject, config);
  EXPECT_LE(r.certified_safe_fraction, c.truth);
  EXPECT_GE(1.0 - r.certified_fail_fraction, c.truth);
  EXPECT_LE(r.undecided_fraction, 0.01) << "stopped by " << r.stopped_by;
  EXPECT_EQ(r.stopped_by, "tolerance");
  EXPECT_NEAR(r.certified_safe_fraction + r.certified_fail_fraction + r.undecided_fraction, 1.0,
              1e-12);
  // Every decided cell agrees with the closed form, at its corners and centre.
  for (const Cell& cell : r.leaves) {
    if (cell.status == CellStatus::undecided) continue;
    const bool safe = cell.status == CellStatus::safe;
    const Vector lo = cell.box.low(), hi = cell.box.high();
    EXPECT_EQ(testing::saturated_safe(0.5 * (lo + hi)), safe) << lo.transpose() << " " << hi.transpose();
    EXPECT_EQ(testing::saturated_safe(lo), safe) << lo.transpose();
    EXPECT_EQ(testing::saturated_safe(hi), safe) << hi.transpose();
  }
}

INSTANTIATE_TEST_SUITE_P(
    Cases, KnownAnswer,
    ::testing::Values(
        KnownCase{1, env::ObservationKind::plain, testing::kKnownFraction1d, BoundMethod::zonotope},
        KnownCase{1, env::ObservationKind::time, testing::kKnownFraction1d, BoundMethod::linear},
        KnownCase{1, env::ObservationKind::rmdp, testing::kKnownFraction1d, BoundMethod::linear},
        KnownCase{1, env::ObservationKind::rmdp_compact, testing::kKnownFraction1d,
                  BoundMethod::zonotope},
        KnownCase{2, env::ObservationKind::plain, testing::kKnownFraction2d, BoundMethod::zonotope},
        KnownCase{2, env::ObservationKind::plain, testing::kKnownFraction2d, BoundMethod::linear}),
    [](const ::testing::TestParamInfo<KnownCase>& info) {
      return name_part(std::to_string(info.param.dim) + "d_" + env::to_string(info.param.observation) +
                       "_" + to_string(info.param.bounds));
    });

// A random controller on every observation: whatever certify decides must be what the episodes
// do. The weights on the time, reward and reached inputs are not zero, so the bounds on those
// entries are what is tested.
struct RandomCase {
  env::ObservationKind observation;
  reward::RewardKind reward;
  controller::Activation activation;
  BoundMethod bounds;
};

class SoundAgainstSimulation : public ::testing::TestWithParam<RandomCase> {};

TEST_P(SoundAgainstSimulation, DecidedCellsAgreeWithEveryEpisode) {
  const RandomCase c = GetParam();
  const env::Env env = make_env(saturated_task(1), c.observation, c.reward);
  const int in = env.observation_dim();
  Rng rng(17);
  auto random_matrix = [&](int rows, int cols, double scale) {
    Matrix m(rows, cols);
    for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = scale * rng.normal();
    return m;
  };
  // The saturated feedback's layers widened by random units that read every input (with tanh or
  // sigmoid hidden units the function is another one; only agreement with simulation matters).
  controller::Network base = saturated_controller(1, in - 1);
  std::vector<controller::Layer> layers = base.layers();
  Matrix w1(layers[0].weight.rows() + 6, in);
  w1 << layers[0].weight, random_matrix(6, in, 0.8);
  Vector b1(w1.rows());
  b1 << layers[0].bias, random_matrix(6, 1, 0.3);
  Matrix w2(1, w1.rows());
  w2 << layers[1].weight, random_matrix(1, 6, 0.15);
  layers[0] = {w1, b1, c.activation};
  layers[1] = {w2, layers[1].bias, controller::Activation::identity};
  const controller::Network network(layers);
  const Subject subject = network_subject(network, env, "random");
  CertifyConfig config;
  config.tolerance = 0.02;
  config.max_cells = 4000;
  config.bounds = c.bounds;
  const CertifyResult r = certify(subject, config);
  EXPECT_GT(r.certified_safe_fraction + r.certified_fail_fraction, 0.3) << r.stopped_by;

  const std::vector<Vector> states = eval::evaluation_states(env.task(), 2000, 5);
  eval::EvaluationConfig ec;
  ec.points = 2000;
  ec.keep_episodes = true;
  const eval::EvaluationResult e = eval::evaluate_states(env, subject.policy, states, ec);
  int checked = 0;
  for (std::size_t i = 0; i < states.size(); ++i) {
    const std::optional<CellStatus> s = r.status_at(states[i]);
    ASSERT_TRUE(s.has_value());
    if (*s == CellStatus::undecided) continue;
    ++checked;
    EXPECT_EQ(*s == CellStatus::safe, e.episodes[i].deadline_safe) << "x0 = " << states[i][0];
  }
  EXPECT_GT(checked, 500);
}

INSTANTIATE_TEST_SUITE_P(
    Observations, SoundAgainstSimulation,
    ::testing::Values(
        RandomCase{env::ObservationKind::plain, reward::RewardKind::ds, controller::Activation::relu,
                   BoundMethod::linear},
        RandomCase{env::ObservationKind::time, reward::RewardKind::ds, controller::Activation::tanh,
                   BoundMethod::interval},
        RandomCase{env::ObservationKind::rmdp_compact, reward::RewardKind::ds,
                   controller::Activation::relu, BoundMethod::zonotope},
        RandomCase{env::ObservationKind::rmdp_compact, reward::RewardKind::ds_pac,
                   controller::Activation::sigmoid, BoundMethod::linear},
        RandomCase{env::ObservationKind::rmdp, reward::RewardKind::ds, controller::Activation::relu,
                   BoundMethod::linear},
        RandomCase{env::ObservationKind::rmdp, reward::RewardKind::ds, controller::Activation::relu,
                   BoundMethod::zonotope},
        RandomCase{env::ObservationKind::rmdp, reward::RewardKind::pbrs,
                   controller::Activation::tanh, BoundMethod::zonotope}),
    [](const ::testing::TestParamInfo<RandomCase>& info) {
      return name_part(env::to_string(info.param.observation) + "_" +
                       reward::to_string(info.param.reward) + "_" +
                       controller::to_string(info.param.activation) + "_" +
                       to_string(info.param.bounds));
    });

TEST(Certify, RejectsWhatItCannotBoundInOneLine) {
  auto one_line = [](const std::function<void()>& f, const std::string& needle) {
    try {
      f();
      ADD_FAILURE() << "no error";
    } catch (const InvalidArgument& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
      EXPECT_NE(what.find(needle), std::string::npos) << what;
    }
  };
  // A nonlinear plant.
  const env::Env attitude = make_env(task::builtin_task("attitude"), env::ObservationKind::plain);
  controller::Network six({{Matrix::Zero(3, 6), Vector::Zero(3), controller::Activation::identity}});
  one_line([&] { certify(network_subject(six, attitude), {}); }, "nonlinear");
  // A controller of the wrong shape.
  const env::Env line = make_env(saturated_task(1), env::ObservationKind::time);
  one_line([&] { network_subject(saturated_controller(1), line); }, "inputs");
  // Rewards it cannot bound on rmdp observations.
  const env::Env stl = make_env(saturated_task(1), env::ObservationKind::rmdp, reward::RewardKind::stl);
  one_line([&] { certify(network_subject(saturated_controller(1, extra_inputs(stl)), stl), {}); },
           "stl");
  // Budgets.
  const env::Env plain = make_env(saturated_task(1), env::ObservationKind::plain);
  const Subject s = network_subject(saturated_controller(1), plain);
  CertifyConfig zero;
  zero.max_cells = 0;
  one_line([&] { certify(s, zero); }, "max cells");
  CertifyConfig outside;
  outside.box = Box(make_vector({-1.0}), make_vector({1.0}));
  one_line([&] { certify(s, outside); }, "inside");
}

TEST(Certify, SameResultOnAnyNumberOfThreads) {
  const env::Env env = make_env(saturated_task(2), env::ObservationKind::plain);
  const Subject subject = network_subject(saturated_controller(2), env);
  CertifyConfig config;
  config.tolerance = 0.0;
  config.max_cells = 3000;
  const CertifyResult one = certify(subject, config);
  config.threads = 2;
  const CertifyResult two = certify(subject, config);
  EXPECT_EQ(one.stopped_by, "max-cells");
  EXPECT_EQ(one.cells, two.cells);
  EXPECT_EQ(one.leaves.size(), two.leaves.size());
  EXPECT_EQ(one.certified_safe_fraction, two.certified_safe_fraction);
  EXPECT_EQ(one.certified_fail_fraction, two.certified_fail_fraction);
}

TEST(Certify, WritesCellsAndASlice) {
  const env::Env env = make_env(saturated_task(2), env::ObservationKind::plain);
  const Subject subject = network_subject(saturated_controller(2), env);
  CertifyConfig config;
  config.tolerance = 0.05;
  const CertifyResult r = certify(subject, config);
  std::ostringstream csv;
  write_cells_csv(csv, r);
  std::istringstream rows(csv.str());
  std::string line;
  std::getline(rows, line);
  EXPECT_EQ(line, "low_1,low_2,high_1,high_2,status,step,depth");
  std::size_t count = 0;
  while (std::getline(rows, line)) ++count;
  EXPECT_EQ(count, r.leaves.size());
  const std::string dir = testing::make_temp_dir();
  plot_cells_slice(r, 0, 1, make_vector({2.0, 0.0}), dir + "/slice.png");
  std::ifstream png(dir + "/slice.png", std::ios::binary);
  char magic[4] = {};
  png.read(magic, 4);
  EXPECT_EQ(std::string(magic + 1, 3), "PNG");
  EXPECT_THROW(plot_cells_slice(r, 0, 0, make_vector({2.0, 0.0}), dir + "/bad.png"),
               InvalidArgument);
}

}  // namespace
}  // namespace dsrl::verify
