// Policies of tasks that observe angles as (cos, sin): the exported network takes the angle and
// computes cos and sin itself. ONNX (Gather, Cos, Sin, Concat before the first Gemm) read back by
// dsrl's reader, the compiled C code, and the network in dsrl's closed loop all give the actions
// the run's own policy takes in closed loop; POLAR and Verisig refuse in one line.

#include <gtest/gtest.h>
#include <onnx/onnx_pb.h>

#include <cstdlib>
#include <functional>
#include <nlohmann/json.hpp>

#include "dsrl/controller/formats.h"
#include "dsrl/controller/network_policy.h"
#include "dsrl/controller/onnx.h"
#include "dsrl/core/error.h"
#include "support.h"

namespace dsrl::controller {
namespace {

using env::ObservationKind;
using testing::make_env;
using testing::TempDir;

// A 3-state linear plant whose middle state is an angle, the others scaled by the observation
// box: the angle's (cos, sin) sit between two scaled entries in dsrl's observation.
task::Task wheel() {
  task::TaskDefinition d;
  d.name = "wheel";
  Matrix a = Matrix::Zero(3, 3);
  a(1, 2) = 1.0;  // the angle turns at the rate x3
  a(0, 0) = -0.5;
  Matrix b = Matrix::Zero(3, 1);
  b(2, 0) = 1.0;
  b(0, 0) = 0.5;
  d.plant = std::make_unique<plant::LinearPlant>(a, b, 0.1, plant::LinearPlant::Time::continuous);
  d.actions = task::ActionSpace::box(make_vector({-1}), make_vector({3}));
  d.initial = Box(make_vector({-4, -3, -1}), make_vector({4, 3, 1}));
  d.target = Region(Ball(make_vector({0, 0, 0}), 0.5));
  d.deadline = 25;
  d.features.angles = {1};
  return task::Task(std::move(d));
}

struct Closed {
  std::vector<Vector> inputs;   ///< controller_input at every step of every episode
  std::vector<Vector> actions;  ///< the policy's action there, on dsrl's own observation
};

/// Episodes of env under dsrl's policy for the actor (in double on dsrl's observation).
Closed closed_loop(env::Env env, const nn::Mlp<float>& actor, int episodes) {
  testing::ReferencePolicy policy(actor, env);
  Closed out;
  Rng rng(11);
  Vector input(controller_input_dim(env));
  for (int e = 0; e < episodes; ++e) {
    env.reset(rng);
    for (bool done = false; !done;) {
      controller_input(env, input);
      const Vector action = policy(env.observation());
      out.inputs.push_back(input);
      out.actions.push_back(action);
      done = env.step(action).done();
    }
  }
  return out;
}

double worst(const Closed& loop, const std::function<Vector(const Vector&)>& act) {
  double w = 0.0;
  for (std::size_t k = 0; k < loop.inputs.size(); ++k) {
    w = std::max(w, (act(loop.inputs[k]) - loop.actions[k]).cwiseAbs().maxCoeff());
  }
  return w;
}

struct AngleCase {
  const char* name;
  task::Task (*task)();
  ObservationKind observation;
};

task::Task pendulum() { return task::builtin_task("pendulum"); }

class AngleExport : public ::testing::TestWithParam<AngleCase> {};

TEST_P(AngleExport, OnnxAndCGiveTheClosedLoopsActions) {
  const env::Env env = make_env(GetParam().task(), GetParam().observation);
  const nn::Mlp<float> actor = testing::random_actor(env.observation_dim(), env.action_dim(), {32, 32}, 8);
  const ExportedPolicy policy = export_sac_policy(actor, env);
  EXPECT_EQ(policy.network.input_size(), env.observation_dim() - 1);  // the angle, not (cos, sin)
  EXPECT_EQ(policy.network.angle_inputs(), env.task().features().angles);
  const Closed loop = closed_loop(env, actor, 4);
  ASSERT_GT(loop.inputs.size(), 50u);
  for (const Vector& input : loop.inputs) ASSERT_EQ(input.size(), policy.network.input_size());
  EXPECT_LT(worst(loop, [&](const Vector& x) { return policy.network.evaluate(x); }), 1e-9);

  TempDir dir;
  // ONNX: the angle features before the first layer, then the usual chain.
  const std::string path = dir.file("policy.onnx");
  write_onnx(policy, path);
  onnx::ModelProto model;
  ASSERT_TRUE(model.ParseFromString(testing::read_text(path)));
  std::vector<std::string> ops;
  for (const onnx::NodeProto& node : model.graph().node()) ops.push_back(node.op_type());
  EXPECT_EQ(std::vector<std::string>(ops.begin(), ops.begin() + 5),
            (std::vector<std::string>{"Gather", "Cos", "Sin", "Concat", "Gemm"}));
  EXPECT_EQ(model.graph().input(0).type().tensor_type().shape().dim(1).dim_value(), policy.network.input_size());
  const ImportedController imported = read_onnx(path);
  EXPECT_EQ(imported.network.angle_inputs(), policy.network.angle_inputs());
  EXPECT_NO_THROW(check_fits(imported.network, env, path));
  // float32 weights in the file: the same values dsrl's float actor holds.
  EXPECT_LT(worst(loop, [&](const Vector& x) { return imported.network.evaluate(x); }), 1e-6);
  for (int batch : {0, 8}) {
    write_onnx(policy, dir.file("batch.onnx"), OnnxOptions{batch});
    EXPECT_EQ(read_onnx(dir.file("batch.onnx")).network.angle_inputs(), policy.network.angle_inputs());
  }

  // C: cosf and sinf of the angle inputs before the first layer, in float.
  const CExport code = to_c(policy, env.task(), "policy");
  EXPECT_NE(code.source.find("cosf(obs[policy_angle[i]])"), std::string::npos);
  EXPECT_NE(code.header.find("tanhf, expf, cosf and sinf"), std::string::npos);
  write_c(code, dir.path().string());
  testing::write_text(dir.file("main.c"), testing::kActHarness);
  const std::string program = testing::compile(dir, {dir.file("main.c"), dir.file("policy.c")}, "act");
  std::string text;
  for (const Vector& x : loop.inputs) {
    for (Eigen::Index i = 0; i < x.size(); ++i) text += fmt::format("{:.9g} ", static_cast<float>(x[i]));
    text += "\n";
  }
  testing::write_text(dir.file("obs.txt"), text);
  ASSERT_EQ(testing::run("'" + program + "' < '" + dir.file("obs.txt") + "'", dir.file("act.txt")), 0);
  const std::vector<double> c_actions = testing::read_numbers(dir.file("act.txt"));
  ASSERT_EQ(c_actions.size(), loop.actions.size() * static_cast<std::size_t>(env.action_dim()));
  double c_worst = 0.0;
  for (std::size_t k = 0; k < loop.actions.size(); ++k) {
    for (int i = 0; i < env.action_dim(); ++i) {
      c_worst = std::max(c_worst, std::abs(c_actions[k * env.action_dim() + i] - loop.actions[k][i]));
    }
  }
  // float inputs, float arithmetic and cosf/sinf against dsrl's double.
  RecordProperty("worst_c_action_difference", fmt::format("{:.3g}", c_worst));
  EXPECT_LT(c_worst, 1e-5 * (env.action_high() - env.action_low()).maxCoeff());
}

TEST_P(AngleExport, ClosedLoopWithTheNetworkActsAsThePolicy) {
  // dsrl's closed loop with the exported network as the controller: it recovers the angle from
  // the observation's (cos, sin), and the network's cos and sin of it give the policy's action.
  env::Env env = make_env(GetParam().task(), GetParam().observation);
  const nn::Mlp<float> actor = testing::random_actor(env.observation_dim(), env.action_dim(), {16}, 4);
  const auto network = std::make_shared<const Network>(export_sac_policy(actor, env).network);
  const std::unique_ptr<env::Policy> controller = network_policy(network, env, "test")();
  testing::ReferencePolicy reference(actor, env);
  Rng rng(2);
  Matrix action(env.action_dim(), 1);
  double w = 0.0;
  for (int e = 0; e < 3; ++e) {
    env.reset(rng);
    for (bool done = false; !done;) {
      controller->act(env.observation(), action);
      w = std::max(w, (Vector(action.col(0)) - reference(env.observation())).cwiseAbs().maxCoeff());
      done = env.step(action.col(0)).done();
    }
  }
  EXPECT_LT(w, 1e-9);
}

INSTANTIATE_TEST_SUITE_P(Tasks, AngleExport,
                         ::testing::Values(AngleCase{"pendulum_plain", pendulum, ObservationKind::plain},
                                           AngleCase{"pendulum_rmdp_compact", pendulum, ObservationKind::rmdp_compact},
                                           AngleCase{"wheel_plain", wheel, ObservationKind::plain},
                                           AngleCase{"wheel_time", wheel, ObservationKind::time}),
                         [](const ::testing::TestParamInfo<AngleCase>& info) { return std::string(info.param.name); });

// A second, independent reader: Microsoft's ONNX Runtime for Node (npm's onnxruntime-node, see
// docs/EXPORT.md). It runs when DSRL_ONNXRUNTIME_NODE_PATH names the node_modules folder it is
// installed in, and is skipped otherwise.
constexpr const char* kOrtScript = R"JS(
const ort = require('onnxruntime-node');
const fs = require('fs');
(async () => {
  const rows = JSON.parse(fs.readFileSync(process.argv[3]));
  const session = await ort.InferenceSession.create(process.argv[2]);
  const obs = new ort.Tensor('float32', Float32Array.from(rows.flat()), [rows.length, rows[0].length]);
  const out = await session.run({obs});
  fs.writeFileSync(process.argv[4], JSON.stringify(Array.from(out.action.data)));
})().catch((e) => { console.error(e.message); process.exit(1); });
)JS";

TEST_P(AngleExport, OnnxRuntimeGivesTheClosedLoopsActions) {
  const char* modules = std::getenv("DSRL_ONNXRUNTIME_NODE_PATH");
  if (modules == nullptr) GTEST_SKIP() << "DSRL_ONNXRUNTIME_NODE_PATH (onnxruntime-node's node_modules) is not set";
  const env::Env env = make_env(GetParam().task(), GetParam().observation);
  const nn::Mlp<float> actor = testing::random_actor(env.observation_dim(), env.action_dim(), {32, 32}, 8);
  const ExportedPolicy policy = export_sac_policy(actor, env);
  const Closed loop = closed_loop(env, actor, 2);
  TempDir dir;
  write_onnx(policy, dir.file("policy.onnx"), OnnxOptions{0});
  nlohmann::json rows = nlohmann::json::array();
  for (const Vector& x : loop.inputs) rows.push_back(std::vector<double>(x.data(), x.data() + x.size()));
  testing::write_text(dir.file("rows.json"), rows.dump());
  testing::write_text(dir.file("run.js"), kOrtScript);
  const std::string command = "NODE_PATH='" + std::string(modules) + "' node '" + dir.file("run.js") + "' '" +
                              dir.file("policy.onnx") + "' '" + dir.file("rows.json") + "' '" + dir.file("out.json") + "'";
  ASSERT_EQ(testing::run(command, dir.file("node.log")), 0) << testing::read_text(dir.file("node.log"));
  const nlohmann::json actions = nlohmann::json::parse(testing::read_text(dir.file("out.json")));
  ASSERT_EQ(actions.size(), loop.actions.size() * static_cast<std::size_t>(env.action_dim()));
  double w = 0.0;
  for (std::size_t k = 0; k < loop.actions.size(); ++k) {
    for (int i = 0; i < env.action_dim(); ++i) {
      w = std::max(w, std::abs(actions[k * env.action_dim() + i].get<double>() - loop.actions[k][i]));
    }
  }
  // float32 inputs and arithmetic in the runtime.
  RecordProperty("worst_action_difference", fmt::format("{:.3g}", w));
  EXPECT_LT(w, 1e-5 * (env.action_high() - env.action_low()).maxCoeff());
}

TEST(AngleExportRefusals, AffineInputFormatsRefuseInOneLine) {
  const env::Env env = make_env(task::builtin_task("pendulum"), ObservationKind::plain);
  const ExportedPolicy policy =
      export_sac_policy(testing::random_actor(env.observation_dim(), env.action_dim(), {8}, 1), env);
  for (auto write : {&to_polar, &to_verisig_yaml}) {
    try {
      write(policy.network);
      ADD_FAILURE() << "no error";
    } catch (const InvalidArgument& e) {
      const std::string message = e.what();
      EXPECT_EQ(message.find('\n'), std::string::npos) << message;
      EXPECT_NE(message.find("takes the cos and sin of inputs [0]"), std::string::npos) << message;
      EXPECT_NE(message.find("export to onnx or c instead"), std::string::npos) << message;
    }
  }
  EXPECT_EQ(export_limitation(env.task()),
            "task 'pendulum' observes x1 as (cos, sin): its policy exports to onnx and c, not to "
            "polar or verisig (they take only affine input layers)");
  EXPECT_FALSE(export_limitation(task::builtin_task("dcmotor")).has_value());
}

TEST(AngleExportRefusals, ReaderNamesTheNodeOfABrokenAnglePrelude) {
  const env::Env env = make_env(task::builtin_task("pendulum"), ObservationKind::plain);
  const ExportedPolicy policy =
      export_sac_policy(testing::random_actor(env.observation_dim(), env.action_dim(), {8}, 1), env);
  onnx::ModelProto exported;
  ASSERT_TRUE(exported.ParseFromString(to_onnx(policy.network, metadata_properties(policy.metadata))));
  struct Edit {
    std::function<void(onnx::ModelProto&)> apply;
    std::string message;
  };
  const Edit edits[] = {
      {[](onnx::ModelProto& m) { m.mutable_graph()->mutable_node(0)->mutable_attribute(0)->set_i(0); },
       "node 'angles_gather' (Gather): axis 0 is not the input's last"},
      {[](onnx::ModelProto& m) { m.mutable_graph()->mutable_initializer(0)->set_int64_data(0, 2); },
       "node 'angles_gather' (Gather): its indices [2] are not increasing columns 0..1"},
      {[](onnx::ModelProto& m) { m.mutable_graph()->mutable_node(3)->set_input(2, "angles_cos"); },
       "node 'angles_gather' (Gather): no Cos, Sin and Concat(input, cos, sin) follow it"},
  };
  for (const Edit& e : edits) {
    SCOPED_TRACE(e.message);
    onnx::ModelProto model = exported;
    e.apply(model);
    std::string bytes;
    ASSERT_TRUE(model.SerializeToString(&bytes));
    try {
      parse_onnx(bytes, "x.onnx");
      ADD_FAILURE() << "no error";
    } catch (const ParseError& error) {
      const std::string message = error.what();
      EXPECT_EQ(message.find('\n'), std::string::npos) << message;
      EXPECT_EQ(message.rfind("x.onnx: " + e.message, 0), 0u) << message;
    }
  }
}

TEST(AngleExportRefusals, NetworkChecksItsAngleInputs) {
  const Layer first{Matrix::Ones(2, 5), Vector::Zero(2), Activation::relu};  // 3 inputs, 1 angle
  EXPECT_EQ(Network({first}, {}, {}, {2}).input_size(), 3);
  EXPECT_THROW(Network({first}, {}, {}, {3}), InvalidArgument);     // not an input
  EXPECT_THROW(Network({first}, {}, {}, {0, 0}), InvalidArgument);  // not increasing (and 2 angles: 1 input)
  const Layer narrow{Matrix::Ones(2, 2), Vector::Zero(2), Activation::relu};
  EXPECT_THROW(Network({narrow}, {}, {}, {0}), InvalidArgument);  // no room for an input
  // The features: [x, cos x_a, sin x_a] with weights picking each.
  Layer pick{Matrix::Zero(3, 4), Vector::Zero(3), Activation::identity};
  pick.weight(0, 0) = 1.0;
  pick.weight(1, 2) = 1.0;
  pick.weight(2, 3) = 1.0;
  const Network net({pick}, {}, {}, {1});
  const Vector y = net.evaluate(make_vector({0.25, 2.0}));
  EXPECT_DOUBLE_EQ(y[0], 0.25);
  EXPECT_DOUBLE_EQ(y[1], std::cos(2.0));
  EXPECT_DOUBLE_EQ(y[2], std::sin(2.0));
}

}  // namespace
}  // namespace dsrl::controller
