// The one network policy: the controller input rebuilt from the observation, in float or double,
// or the observation as it is.

#include "dsrl/controller/network_policy.h"

#include <gtest/gtest.h>

#include "dsrl/controller/sac_export.h"
#include "dsrl/core/error.h"
#include "dsrl/task/registry.h"

namespace dsrl::controller {
namespace {

Network random_network(int inputs, std::uint64_t seed) {
  Rng rng(seed);
  Matrix w1(8, inputs), w2(1, 8);
  for (Eigen::Index i = 0; i < w1.size(); ++i) w1.data()[i] = rng.normal();
  for (Eigen::Index i = 0; i < w2.size(); ++i) w2.data()[i] = rng.normal();
  return Network({{w1, Vector::Zero(8), Activation::tanh}, {w2, Vector::Zero(1), Activation::tanh}},
                 make_vector({10.0}), make_vector({0.0}));
}

// dcmotor scales its state by the observation box, so the policy must unscale it.
TEST(NetworkPolicy, DoubleIsTheNetworkOnTheControllerInputFloatIsClose) {
  env::EnvConfig config;
  config.observation = env::ObservationKind::time;
  env::Env env(task::builtin_task("dcmotor"), config);
  ASSERT_TRUE(env.task().features().scale);
  auto network = std::make_shared<const Network>(random_network(controller_input_dim(env), 3));
  const auto in_double = network_policy(network, env, "test", Precision::float64)();
  const auto in_float = network_policy(network, env, "test", Precision::float32)();
  Rng rng(4);
  for (int k = 0; k < 5; ++k) {
    env.reset(rng);
    Matrix obs(env.observation_dim(), 1), a64(1, 1), a32(1, 1);
    obs.col(0) = env.observation();
    in_double->act(obs, a64);
    in_float->act(obs, a32);
    Vector input(controller_input_dim(env));
    controller_input(env, input);
    const double expected = network->evaluate(input)[0];
    EXPECT_NEAR(a64(0, 0), expected, 1e-12);
    EXPECT_NEAR(a32(0, 0), expected, 1e-4);
  }
}

TEST(NetworkPolicy, ObservationInputsTakeTheObservationAsItIs) {
  auto network = std::make_shared<const Network>(random_network(3, 5));
  InputMap identity;
  identity.observation_dim = 3;
  const auto policy = network_policy(network, identity, Precision::float64)();
  Matrix obs(3, 2), actions(1, 2);
  obs << 0.1, -2.0, 0.5, 0.0, 3.0, 1.0;
  policy->act(obs, actions);
  for (int j = 0; j < 2; ++j) EXPECT_DOUBLE_EQ(actions(0, j), network->evaluate(obs.col(j))[0]);
  Matrix wrong(4, 1), out(1, 1);
  EXPECT_THROW(policy->act(wrong, out), InvalidArgument);
}

TEST(NetworkPolicy, AnglesAreTakenFromTheirCosAndSin) {
  // Pendulum observes its angle as (cos, sin): the network gets the angle back.
  env::EnvConfig config;
  config.observation = env::ObservationKind::plain;
  env::Env env(task::builtin_task("pendulum"), config);
  ASSERT_FALSE(env.task().features().angles.empty());
  const InputMap map = controller_input_map(env);
  EXPECT_EQ(map.observation_dim, env.observation_dim());
  EXPECT_EQ(controller_input_dim(env), env.observation_dim() - 1);
  auto network = std::make_shared<const Network>(random_network(controller_input_dim(env), 6));
  const auto policy = network_policy(network, env, "test")();
  Rng rng(7);
  for (int k = 0; k < 5; ++k) {
    env.reset(rng);
    Matrix obs(env.observation_dim(), 1), action(1, 1);
    obs.col(0) = env.observation();
    policy->act(obs, action);
    Vector input(controller_input_dim(env));
    controller_input(env, input);
    EXPECT_NEAR(action(0, 0), network->evaluate(input)[0], 1e-9);
  }
}

TEST(Precision, ByName) {
  EXPECT_EQ(parse_precision("float32", "x"), Precision::float32);
  EXPECT_EQ(parse_precision("float64", "x"), Precision::float64);
  EXPECT_THROW(parse_precision("half", "load_onnx"), InvalidArgument);
}

TEST(ObservationWithoutMetadata, StateOrStateAndTime) {
  const task::Task dcmotor = task::builtin_task("dcmotor");
  EXPECT_EQ(observation_without_metadata(dcmotor.state_dim(), dcmotor), "plain");
  EXPECT_EQ(observation_without_metadata(dcmotor.state_dim() + 1, dcmotor), "time");
}

}  // namespace
}  // namespace dsrl::controller
