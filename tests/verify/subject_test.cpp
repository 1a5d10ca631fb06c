// Subjects: the network policy acts as the network on unscaled states; ONNX controllers with and
// without dsrl metadata; one-line errors.

#include "dsrl/verify/subject.h"

#include <gtest/gtest.h>

#include "dsrl/core/error.h"

#include "dsrl/controller/onnx.h"
#include "dsrl/controller/sac_export.h"
#include "dsrl/env/rollout.h"
#include "dsrl/task/registry.h"
#include "support/scratch.h"
#include "verify/known_cases.h"

namespace dsrl::verify {
namespace {

controller::Network dcmotor_network(int inputs) {
  Rng rng(1);
  Matrix w1(8, inputs), w2(1, 8);
  for (Eigen::Index i = 0; i < w1.size(); ++i) w1.data()[i] = static_cast<float>(rng.normal());
  for (Eigen::Index i = 0; i < w2.size(); ++i) w2.data()[i] = static_cast<float>(rng.normal());
  return controller::Network({{w1, Vector::Zero(8), controller::Activation::relu},
                              {w2, Vector::Zero(1), controller::Activation::tanh}},
                             make_vector({10.0}), make_vector({0.0}));
}

TEST(NetworkPolicy, ActsAsTheNetworkOnTheUnscaledState) {
  env::EnvConfig config;
  config.observation = env::ObservationKind::time;
  env::Env env(task::builtin_task("dcmotor"), config);
  const controller::Network net = dcmotor_network(4);
  const Subject subject = network_subject(net, env);
  const std::unique_ptr<env::Policy> policy = subject.policy();
  Rng rng(2);
  env.reset(rng);
  Matrix obs(4, 1), act(1, 1);
  obs.col(0) = env.observation();
  policy->act(obs, act);
  Vector input(4);
  controller::controller_input(env, input);
  EXPECT_NEAR(act(0, 0), net.evaluate(input)[0], 1e-4);
}

TEST(LoadSubject, OnnxControllersWithAndWithoutMetadata) {
  const std::string dir = testing::make_temp_dir();
  // Without metadata: 3 inputs on dcmotor is plain, 4 is time.
  controller::write_onnx(dcmotor_network(3), {}, dir + "/plain.onnx");
  controller::write_onnx(dcmotor_network(4), {}, dir + "/time.onnx");
  const Subject plain = load_subject({{}, dir + "/plain.onnx", "dcmotor", 20});
  EXPECT_EQ(plain.env.config().observation, env::ObservationKind::plain);
  EXPECT_EQ(plain.env.deadline(), 20);
  ASSERT_TRUE(plain.network.has_value());
  const Subject time = load_subject({{}, dir + "/time.onnx", "dcmotor", {}});
  EXPECT_EQ(time.env.config().observation, env::ObservationKind::time);
  EXPECT_EQ(time.env.deadline(), 15);
  // With metadata: the observation, reward and deadline come from it.
  env::EnvConfig config;
  config.observation = env::ObservationKind::rmdp_compact;
  config.reward = reward::RewardKind::ds_pac;
  config.deadline = 20;
  const env::Env env(task::builtin_task("dcmotor"), config);
  controller::write_onnx(dcmotor_network(6), controller::metadata_properties(controller::policy_metadata(env)),
                         dir + "/compact.onnx");
  const Subject compact = load_subject({{}, dir + "/compact.onnx", "dcmotor", {}});
  EXPECT_EQ(compact.env.config().observation, env::ObservationKind::rmdp_compact);
  EXPECT_EQ(compact.env.config().reward, reward::RewardKind::ds_pac);
  EXPECT_EQ(compact.env.deadline(), 20);
  // As run::open_controller: rmdp-compact acts at another deadline, rmdp (one reward input per
  // step of its T) does not.
  EXPECT_EQ(load_subject({{}, dir + "/compact.onnx", "dcmotor", 15}).env.deadline(), 15);
  env::EnvConfig rmdp_config = config;
  rmdp_config.observation = env::ObservationKind::rmdp;
  const env::Env rmdp_env(task::builtin_task("dcmotor"), rmdp_config);
  controller::write_onnx(dcmotor_network(controller::controller_input_dim(rmdp_env)),
                         controller::metadata_properties(controller::policy_metadata(rmdp_env)),
                         dir + "/rmdp.onnx");
  EXPECT_THROW(load_subject({{}, dir + "/rmdp.onnx", "dcmotor", 15}), InvalidArgument);
  // The policy plays episodes.
  env::Env e = compact.env;
  auto policy = compact.policy();
  const env::EpisodeSummary s = env::rollout(e, *policy, make_vector({1.0, 0.0, 0.0}));
  EXPECT_GT(s.steps, 0);
}

TEST(LoadSubject, OneLineErrors) {
  const std::string dir = testing::make_temp_dir();
  controller::write_onnx(dcmotor_network(5), {}, dir + "/five.onnx");
  auto message = [](const SubjectSource& source) {
    try {
      load_subject(source);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string wrong = message({{}, dir + "/five.onnx", "dcmotor", {}});
  EXPECT_NE(wrong.find("5 inputs"), std::string::npos) << wrong;
  EXPECT_NE(message({{}, dir + "/five.onnx", {}, {}}).find("--task"), std::string::npos);
  EXPECT_NE(message({}).find("either"), std::string::npos);
  EXPECT_NE(message({"/nonexistent", dir + "/five.onnx", "dcmotor", {}}).find("either"), std::string::npos);
  EXPECT_FALSE(message({{}, "/nonexistent.onnx", "dcmotor", {}}).empty());
  for (const std::string& m : {wrong, message({{}, "/nonexistent.onnx", "dcmotor", {}})})
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
}

}  // namespace
}  // namespace dsrl::verify
