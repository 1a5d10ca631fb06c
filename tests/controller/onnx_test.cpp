#include "dsrl/controller/onnx.h"

#include <gtest/gtest.h>
#include <onnx/onnx_pb.h>

#include "dsrl/core/error.h"
#include "support.h"

namespace dsrl::controller {
namespace {

using env::ObservationKind;
using testing::make_env;
using testing::TempDir;

struct Exported {
  env::Env env;
  nn::Mlp<float> actor;
  ExportedPolicy policy;
};

Exported exported(const char* task, ObservationKind observation, std::vector<int> hidden = {64, 64}) {
  env::Env env = make_env(task, observation);
  nn::Mlp<float> actor = testing::random_actor(env.observation_dim(), env.action_dim(), std::move(hidden), 21);
  ExportedPolicy policy = export_sac_policy(actor, env);
  return {std::move(env), std::move(actor), std::move(policy)};
}

/// The largest action difference between a network and dsrl's policy on 10,000 observations.
double worst_difference(const Network& net, const Exported& e) {
  testing::ReferencePolicy reference(e.actor, e.env);
  Rng rng(77);
  double worst = 0.0;
  for (int k = 0; k < 10000; ++k) {
    const testing::ObservationPair o = testing::random_observation(e.env, rng);
    worst = std::max(worst, (net.evaluate(o.raw) - reference(o.dsrl)).cwiseAbs().maxCoeff());
  }
  return worst;
}

std::string first_line_only(const std::string& message) {
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  return message;
}

/// The message of the ParseError read_onnx(path) throws ("" if it throws none).
std::string read_error(const std::string& path) {
  try {
    read_onnx(path);
  } catch (const ParseError& e) {
    return first_line_only(e.what());
  }
  return "";
}

class OnnxRoundTrip : public ::testing::TestWithParam<std::pair<const char*, ObservationKind>> {};

TEST_P(OnnxRoundTrip, GivesThePolicysActions) {
  const Exported e = exported(GetParam().first, GetParam().second);
  TempDir dir;
  for (int batch : {1, 8, 0}) {
    const std::string path = dir.file(fmt::format("policy_{}.onnx", batch));
    write_onnx(e.policy, path, OnnxOptions{batch});
    const ImportedController imported = read_onnx(path);
    EXPECT_EQ(imported.input_name, "obs");
    EXPECT_EQ(imported.output_name, "action");
    EXPECT_EQ(imported.network.num_layers(), e.policy.network.num_layers());
    EXPECT_LT(worst_difference(imported.network, e), 1e-6) << "batch " << batch;
    ASSERT_TRUE(imported.has_dsrl_metadata());
    const PolicyMetadata m = parse_metadata_properties(imported.metadata);
    EXPECT_EQ(m.inputs, e.policy.metadata.inputs);
    EXPECT_EQ(m.spec, e.policy.metadata.spec);
    EXPECT_NO_THROW(check_fits(imported.network, e.env, path));
  }
}

INSTANTIATE_TEST_SUITE_P(Tasks, OnnxRoundTrip,
                         ::testing::Values(std::pair{"dcmotor", ObservationKind::plain},
                                           std::pair{"dcmotor", ObservationKind::rmdp},
                                           std::pair{"attitude", ObservationKind::plain},
                                           std::pair{"attitude", ObservationKind::rmdp_compact}));

TEST(OnnxExport, UsesOnlyTheAllowedOperatorsAndOpset13) {
  const Exported e = exported("attitude", ObservationKind::time);
  onnx::ModelProto model;
  ASSERT_TRUE(model.ParseFromString(to_onnx(e.policy.network, metadata_properties(e.policy.metadata))));
  ASSERT_EQ(model.opset_import_size(), 1);
  EXPECT_LE(model.opset_import(0).version(), 13);
  std::vector<std::string> ops;
  for (const onnx::NodeProto& node : model.graph().node()) ops.push_back(node.op_type());
  EXPECT_EQ(ops, (std::vector<std::string>{"Gemm", "Relu", "Gemm", "Relu", "Gemm", "Tanh", "Mul", "Add"}));
  const onnx::TensorShapeProto& shape = model.graph().input(0).type().tensor_type().shape();
  ASSERT_EQ(shape.dim_size(), 2);
  EXPECT_EQ(shape.dim(0).dim_value(), 1);
  EXPECT_EQ(shape.dim(1).dim_value(), 7);
}

TEST(OnnxExport, PythonOnnxCheckerAcceptsEveryExportedFile) {
  TempDir dir;
  const std::optional<std::string> python = testing::python_with_onnx(dir);
  if (!python) GTEST_SKIP() << "python3 with onnx (Debian's python3-onnx) is not installed";
  std::vector<std::string> files;
  for (const auto& [task, observation] : {std::pair{"dcmotor", ObservationKind::plain},
                                         std::pair{"dcmotor", ObservationKind::rmdp},
                                         std::pair{"attitude", ObservationKind::rmdp_compact},
                                         std::pair{"pendulum", ObservationKind::plain}}) {  // angle features
    const Exported e = exported(task, observation);
    for (int batch : {1, 16, 0}) {
      files.push_back(dir.file(fmt::format("{}_{}_{}.onnx", task, env::to_string(observation), batch)));
      write_onnx(e.policy, files.back(), OnnxOptions{batch});
    }
  }
  // A network without an output map ends in its last activation.
  const Network bare({Layer{Matrix::Ones(2, 3), Vector::Zero(2), Activation::sigmoid}});
  files.push_back(dir.file("bare.onnx"));
  write_onnx(bare, {}, files.back());
  for (const std::string& file : files) {
    const std::string log = dir.file("checker.log");
    const int status = testing::run(
        *python + " -c \"import onnx, sys; onnx.checker.check_model(onnx.load(sys.argv[1]), full_check=True)\" '" +
            file + "'",
        log);
    EXPECT_EQ(status, 0) << file << ": " << testing::read_text(log);
  }
}

Matrix read_matrix(const std::string& path, int cols) {
  std::istringstream in(testing::read_text(path));
  std::vector<double> values;
  for (double v; in >> v;) values.push_back(v);
  const Eigen::Index rows = static_cast<Eigen::Index>(values.size()) / cols;
  return Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(values.data(), rows, cols);
}

TEST(OnnxImport, AinncsStyleControllerMatchesNumpy) {
  TempDir dir;
  const std::optional<std::string> python = testing::python_with_onnx(dir);
  if (!python) GTEST_SKIP() << "python3 with onnx (Debian's python3-onnx) is not installed";
  // An ARCH-COMP AINNCS-style controller made outside dsrl (tests/support/make_ainncs_onnx.py).
  const std::string base = dir.file("ainncs");
  ASSERT_EQ(testing::run(*python + " '" + dsrl::testing::support_script("make_ainncs_onnx.py") + "' '" + base +
                             ".onnx' --hidden 32 --seed 2022 --samples 200 --inputs '" + base + ".inputs' --outputs '" +
                             base + ".outputs'",
                         dir.file("make.log")),
            0)
      << testing::read_text(dir.file("make.log"));
  const ImportedController c = read_onnx(base + ".onnx");
  ASSERT_EQ(c.network.input_size(), 6);
  ASSERT_EQ(c.network.output_size(), 3);
  EXPECT_EQ(c.network.layer(0).activation, Activation::sigmoid);
  EXPECT_EQ(c.network.layer(2).activation, Activation::identity);
  EXPECT_FALSE(c.has_dsrl_metadata());
  const Matrix x = read_matrix(base + ".inputs", 6), y = read_matrix(base + ".outputs", 3);
  ASSERT_EQ(x.rows(), 200);
  for (Eigen::Index k = 0; k < x.rows(); ++k) {
    const Vector out = c.network.evaluate(Vector(x.row(k).transpose()));
    EXPECT_LT((out - y.row(k).transpose()).cwiseAbs().maxCoeff(), 1e-12) << "row " << k;
  }
  // It fits the attitude task's plant on plain observations (6 states, 3 torques).
  EXPECT_NO_THROW(check_fits(c.network, make_env("attitude", ObservationKind::plain), base));
}

/// A small exported model as protobuf, for the tests to damage.
onnx::ModelProto small_model() {
  const Network net({Layer{Matrix::Ones(4, 3), Vector::Zero(4), Activation::relu},
                     Layer{Matrix::Ones(2, 4), Vector::Zero(2), Activation::identity}},
                    make_vector({2, 2}), make_vector({0, 1}));
  onnx::ModelProto model;
  EXPECT_TRUE(model.ParseFromString(to_onnx(net, {})));
  return model;
}

std::string save(const onnx::ModelProto& model, const std::string& path) {
  std::string bytes;
  EXPECT_TRUE(model.SerializeToString(&bytes));
  testing::write_text(path, bytes);
  return path;
}

TEST(OnnxImport, ReadsOperatorsTorchAndOthersUse) {
  // MatMul + Add instead of Gemm, a double Constant node on the left of Add, Flatten, Identity.
  onnx::ModelProto model = small_model();
  onnx::GraphProto& g = *model.mutable_graph();
  TempDir dir;
  const Vector x = make_vector({0.5, -1, 2});
  const Vector before = read_onnx(save(model, dir.file("a.onnx"))).network.evaluate(x);
  // Replace Gemm(obs, W0 (4x3), b0) by Flatten -> MatMul(W0^T (3x4)) -> Add(Constant b0).
  onnx::GraphProto rebuilt;
  rebuilt.set_name("rebuilt");
  *rebuilt.mutable_input() = g.input();
  *rebuilt.mutable_output() = g.output();
  *rebuilt.mutable_initializer() = g.initializer();
  onnx::TensorProto* wt = rebuilt.add_initializer();
  wt->set_name("w0t");
  wt->set_data_type(onnx::TensorProto::FLOAT);
  wt->add_dims(3);
  wt->add_dims(4);
  for (int i = 0; i < 12; ++i) wt->add_float_data(1.0f);
  auto add = [&](const char* op, std::vector<std::string> in, const char* out) {
    onnx::NodeProto* n = rebuilt.add_node();
    n->set_op_type(op);
    n->set_name(std::string(op) + "_" + out);
    for (const std::string& i : in) n->add_input(i);
    n->add_output(out);
    return n;
  };
  add("Flatten", {"obs"}, "flat");
  add("MatMul", {"flat", "w0t"}, "mm");
  onnx::NodeProto* constant = add("Constant", {}, "b0c");
  onnx::AttributeProto* value = constant->add_attribute();
  value->set_name("value");
  value->set_type(onnx::AttributeProto::TENSOR);
  value->mutable_t()->set_data_type(onnx::TensorProto::DOUBLE);
  value->mutable_t()->add_dims(4);
  for (int i = 0; i < 4; ++i) value->mutable_t()->add_double_data(0.0);
  add("Add", {"b0c", "mm"}, "z0");  // the constant first: Add is commutative
  add("Relu", {"z0"}, "h0");
  add("Identity", {"h0"}, "h0i");
  for (int k = 2; k < g.node_size(); ++k) *rebuilt.add_node() = g.node(k);  // Gemm 1, Mul, Add
  rebuilt.mutable_node(6)->set_input(0, "h0i");
  *model.mutable_graph() = rebuilt;
  const Vector after = read_onnx(save(model, dir.file("b.onnx"))).network.evaluate(x);
  EXPECT_LT((after - before).cwiseAbs().maxCoeff(), 1e-12);
  // relu(W0 x) = (1.5, 1.5, 1.5, 1.5); W1 h = (6, 6); 2 * 6 + (0, 1) = (12, 13).
  EXPECT_LT((before - make_vector({12, 13})).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(OnnxImport, BadFilesGiveOneLineErrorsNamingTheNode) {
  TempDir dir;
  {
    onnx::ModelProto model = small_model();
    model.mutable_graph()->mutable_node(1)->set_op_type("Softplus");
    const std::string path = save(model, dir.file("softplus.onnx"));
    EXPECT_EQ(read_error(path),
              path + ": node 'layer0_relu' (Softplus): unsupported operator 'Softplus' (supported: Gemm, "
                     "MatMul, Add, Mul, Relu, Tanh, Sigmoid, Identity, Flatten, Constant; Gather, Cos, "
                     "Sin and Concat as angle features of the input)");
  }
  {
    onnx::ModelProto model = small_model();
    model.mutable_graph()->mutable_input(0)->mutable_type()->mutable_tensor_type()->mutable_shape()->mutable_dim(1)->set_dim_value(5);
    const std::string path = save(model, dir.file("wide.onnx"));
    EXPECT_EQ(read_error(path),
              path + ": node 'layer0_gemm' (Gemm): shape mismatch: takes 3 inputs but the signal has width 5");
  }
  {
    onnx::ModelProto model = small_model();
    std::string bytes;
    ASSERT_TRUE(model.SerializeToString(&bytes));
    const std::string path = dir.file("truncated.onnx");
    testing::write_text(path, bytes.substr(0, bytes.size() / 2));
    EXPECT_EQ(read_error(path), path + ": not an ONNX model (truncated, or not a protobuf file)");
  }
  {
    const std::string path = dir.file("notes.onnx");
    testing::write_text(path, "These are my notes, not a network.\n");
    const std::string message = read_error(path);
    EXPECT_EQ(message.rfind(path + ": not an ONNX model", 0), 0u) << message;
  }
  {
    const std::string path = dir.file("empty.onnx");
    testing::write_text(path, "");
    EXPECT_EQ(read_error(path), path + ": not an ONNX model (truncated, or not a protobuf file)");
  }
  EXPECT_EQ(read_error(dir.file("missing.onnx")), "ONNX file '" + dir.file("missing.onnx") + "' does not exist");
  {
    onnx::ModelProto model = small_model();
    onnx::AttributeProto* a = model.mutable_graph()->mutable_node(0)->add_attribute();
    a->set_name("transA");
    a->set_type(onnx::AttributeProto::INT);
    a->set_i(1);
    const std::string path = save(model, dir.file("transa.onnx"));
    EXPECT_EQ(read_error(path), path + ": node 'layer0_gemm' (Gemm): transA = 1 is not supported");
  }
  {
    // A branch: the second Gemm reads the input instead of the first layer's output.
    onnx::ModelProto model = small_model();
    model.mutable_graph()->mutable_node(2)->set_input(0, "obs");
    const std::string path = save(model, dir.file("branch.onnx"));
    EXPECT_NE(read_error(path).find("node 'layer1_gemm' (Gemm)"), std::string::npos) << read_error(path);
  }
  // A valid controller of the wrong size for the task: check_fits names the file.
  const std::string path = save(small_model(), dir.file("small.onnx"));
  try {
    check_fits(read_onnx(path).network, make_env("dcmotor", ObservationKind::plain), path);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(first_line_only(e.what()),
              path + ": controller gives 2 outputs, but task 'dcmotor' takes 1 actions");
  }
}

}  // namespace
}  // namespace dsrl::controller
