#include "dsrl/controller/sac_export.h"

#include <gtest/gtest.h>

#include "dsrl/core/error.h"
#include "support.h"

namespace dsrl::controller {
namespace {

using env::ObservationKind;
using testing::make_env;

struct Case {
  const char* task;
  ObservationKind observation;
};

class ExportedPolicyTest : public ::testing::TestWithParam<Case> {};

// The exported network on the unscaled observation is the policy dsrl runs on the scaled one.
TEST_P(ExportedPolicyTest, IsTheDeterministicPolicyOnUnscaledStates) {
  const env::Env env = make_env(GetParam().task, GetParam().observation);
  const nn::Mlp<float> actor = testing::random_actor(env.observation_dim(), env.action_dim(), {64, 64}, 11);
  const ExportedPolicy policy = export_sac_policy(actor, env);
  testing::ReferencePolicy reference(actor, env);
  ASSERT_EQ(policy.network.input_size(), env.observation_dim());
  ASSERT_EQ(policy.network.output_size(), env.action_dim());
  Rng rng(5);
  double worst = 0.0;
  for (int k = 0; k < 10000; ++k) {
    const testing::ObservationPair o = testing::random_observation(env, rng);
    worst = std::max(worst, (policy.network.evaluate(o.raw) - reference(o.dsrl)).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-9);
}

INSTANTIATE_TEST_SUITE_P(Tasks, ExportedPolicyTest,
                         ::testing::Values(Case{"dcmotor", ObservationKind::plain},
                                           Case{"dcmotor", ObservationKind::time},
                                           Case{"dcmotor", ObservationKind::rmdp},
                                           Case{"dcmotor", ObservationKind::rmdp_compact},
                                           Case{"attitude", ObservationKind::plain},
                                           Case{"attitude", ObservationKind::rmdp_compact}));

TEST(PolicyMetadata, DescribesTheInputs) {
  const env::Env env = make_env("dcmotor", ObservationKind::rmdp_compact);
  const PolicyMetadata m = policy_metadata(env);
  std::vector<std::string> names;
  for (const InputSlot& s : m.inputs) names.push_back(input_name(s));
  EXPECT_EQ(names, (std::vector<std::string>{"x1", "x2", "x3", "time_left", "balance", "reached"}));
  EXPECT_EQ(m.task, "dcmotor");
  EXPECT_EQ(m.observation, "rmdp-compact");
  EXPECT_EQ(m.deadline, 15);
  EXPECT_EQ(m.dt, 0.1);
  EXPECT_EQ(m.action_low, make_vector({-10}));
  EXPECT_EQ(m.action_high, make_vector({10}));
  EXPECT_EQ(m.reward, "ds");
  EXPECT_FALSE(m.state_feedback());
  EXPECT_EQ(m.state_dim(), 3);

  const PolicyMetadata rmdp = policy_metadata(make_env("dcmotor", ObservationKind::rmdp));
  EXPECT_EQ(input_name(rmdp.inputs[4]), "r1");
  EXPECT_EQ(input_name(rmdp.inputs[3 + 15]), "r15");
  EXPECT_EQ(input_name(rmdp.inputs.back()), "reached");
  EXPECT_TRUE(policy_metadata(make_env("attitude", ObservationKind::plain)).state_feedback());
}

TEST(PolicyMetadata, PropertiesRoundTrip) {
  const PolicyMetadata m = policy_metadata(make_env("attitude", ObservationKind::rmdp));
  const PolicyMetadata back = parse_metadata_properties(metadata_properties(m));
  EXPECT_EQ(back.task, m.task);
  EXPECT_EQ(back.observation, m.observation);
  EXPECT_EQ(back.inputs, m.inputs);
  EXPECT_EQ(back.dt, m.dt);
  EXPECT_EQ(back.deadline, m.deadline);
  EXPECT_EQ(back.action_low, m.action_low);
  EXPECT_EQ(back.action_high, m.action_high);
  EXPECT_EQ(back.spec, m.spec);
  EXPECT_EQ(back.reward, m.reward);
  EXPECT_EQ(back.reach_reward, m.reach_reward);
  EXPECT_EQ(back.fail_reward, m.fail_reward);
  auto props = metadata_properties(m);
  props.erase(props.begin() + 3);  // dsrl.dt
  EXPECT_THROW(parse_metadata_properties(props), InvalidArgument);
  EXPECT_THROW(parse_input_name("y3"), InvalidArgument);
  EXPECT_THROW(parse_input_name("x0"), InvalidArgument);
}

TEST(ExportSacPolicy, RefusesDiscreteActionsAndWrongSizes) {
  // Angle features are exported as Network's angle inputs (angle_export_test.cpp).
  const env::Env pendulum = make_env("pendulum", ObservationKind::plain);
  const nn::Mlp<float> actor = testing::random_actor(pendulum.observation_dim(), 1, {8}, 1);
  EXPECT_EQ(export_sac_policy(actor, pendulum).network.angle_inputs(), std::vector<int>{0});
  EXPECT_THROW(policy_metadata(make_env("dcmotor-discrete", ObservationKind::plain)), InvalidArgument);
  const env::Env dcmotor = make_env("dcmotor", ObservationKind::time);
  EXPECT_THROW(export_sac_policy(testing::random_actor(3, 1, {8}, 1), dcmotor), InvalidArgument);
}

TEST(ControllerInput, IsTheObservationWithTheStateUnscaled) {
  env::Env env = make_env("dcmotor", ObservationKind::rmdp_compact);
  env.reset(make_vector({1, 0.5, -2}));
  env.step(make_vector({3}));
  Vector in(env.observation_dim());
  controller_input(env, in);
  EXPECT_EQ(in.head(3), env.state());
  EXPECT_EQ(in.tail(3), env.observation().tail(3));
  EXPECT_NO_THROW(check_fits(export_sac_policy(testing::random_actor(6, 1, {8}, 2), env).network, env, "f"));
  const env::Env plain = make_env("dcmotor", ObservationKind::plain);
  try {
    check_fits(export_sac_policy(testing::random_actor(6, 1, {8}, 2), env).network, plain, "ctrl.onnx");
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(),
                 "ctrl.onnx: controller takes 6 inputs, but task 'dcmotor' with 'plain' observations gives 3");
  }
}

}  // namespace
}  // namespace dsrl::controller
