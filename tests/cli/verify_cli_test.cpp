// dsrl falsify, certify and unreachable through the binary: the JSON they print, the files they
// write, their one-line errors, and the consistency of a trained run's sampled rate with its
// certified bracket.

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli/cli_harness.h"

namespace dsrl::testing {
namespace {

// x_{k+1} = x_k + u_k (|u| <= 1) from [0, 4] to |x| <= 0.5 by T = 3: as a discrete linear plant
// with an unsafe ball at 1.6 (write_task), or as an ODE without one.
std::string integrator_toml(const std::string& name, const std::string& plant) {
  return "name = \"" + name + "\"\ndt = 1.0\ndeadline = 3\n[plant]\n" + plant + R"([actions]
low = [-1.0]
high = [1.0]
[initial]
low = [0.0]
high = [4.0]
[target]
center = [0.0]
radius = 0.5
)";
}

// The closed loop of tests/verify/known_cases.h: x' = x + sat(-x/2) on [0, 4], T = 3, target
// |x| <= 0.5, unsafe [1.5, 1.7]; deadline-safe set [0, 2.5) u (2.7, 3], fraction 0.7.
std::string write_task(const std::string& dir) {
  const std::string path = dir + "/saturated.toml";
  std::ofstream(path) << integrator_toml("saturated", "type = \"linear\"\ntime = \"discrete\"\nA = [[1.0]]\nB = [[1.0]]\n")
                      << "[[unsafe]]\ncenter = [1.6]\nradius = 0.1\n";
  return path;
}

// sat(-x/2) = relu(-x/2 + 1) - relu(-x/2 - 1) - 1 as an ONNX model made with python3-onnx's
// helper API (Gemm with transB = 1); `inputs` > 1 adds inputs with zero weights, `outputs` > 1
// repeats the output.
bool write_controller(const std::string& path, int inputs, int outputs = 1) {
  const std::string script = path + ".py";
  std::ofstream(script) << "import numpy as np\n"
                           "from onnx import helper, numpy_helper, TensorProto, save\n"
                           "n = " << inputs << "; m = " << outputs << "\n"
                           "W0 = np.zeros((2, n), np.float32); W0[:, 0] = -0.5\n"
                           "B0 = np.array([1, -1], np.float32)\n"
                           "W1 = np.tile(np.array([[1, -1]], np.float32), (m, 1)); B1 = -np.ones(m, np.float32)\n"
                           "inits = [numpy_helper.from_array(W0, 'W0'), numpy_helper.from_array(B0, 'B0'),\n"
                           "         numpy_helper.from_array(W1, 'W1'), numpy_helper.from_array(B1, 'B1')]\n"
                           "nodes = [helper.make_node('Gemm', ['obs', 'W0', 'B0'], ['z0'], transB=1),\n"
                           "         helper.make_node('Relu', ['z0'], ['h0']),\n"
                           "         helper.make_node('Gemm', ['h0', 'W1', 'B1'], ['action'], transB=1)]\n"
                           "graph = helper.make_graph(nodes, 'sat', [helper.make_tensor_value_info('obs', TensorProto.FLOAT, [1, n])],\n"
                           "                          [helper.make_tensor_value_info('action', TensorProto.FLOAT, [1, m])], inits)\n"
                           "save(helper.make_model(graph, opset_imports=[helper.make_opsetid('', 13)]), '"
                        << path << "')\n";
  // The first Python that has onnx and numpy (Debian's python3-onnx is /usr/bin/python3's).
  for (const char* python : {"python3", "/usr/bin/python3"}) {
    const std::string command = std::string(python) + " '" + script + "' > '" + path + ".log' 2>&1";
    if (std::system(command.c_str()) == 0) return true;
  }
  return false;
}

bool one_line(const std::string& text) {
  return !text.empty() && text.find('\n') == text.size() - 1;
}

class VerifyCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = make_temp_dir();
    task_ = write_task(dir_);
    controller_ = dir_ + "/sat.onnx";
    if (!write_controller(controller_, 1)) GTEST_SKIP() << "python3 with onnx (python3-onnx) is missing";
  }
  std::string dir_, task_, controller_;
};

TEST_F(VerifyCli, FalsifyFindsTheFailingRegionAndWritesItsFiles) {
  const CommandResult r = run_dsrl("falsify --controller " + controller_ + " --task " + task_ +
                                   " --method random --budget 300 --seed 1 --out " + dir_ +
                                   "/falsify --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j.at("simulations"), 300);
  EXPECT_LT(j.at("min_robustness").get<double>(), 0.0);
  ASSERT_GT(j.at("counterexamples").size(), 10u);
  for (const auto& c : j.at("counterexamples")) {
    const double x = c.at("x0")[0];
    EXPECT_TRUE((x >= 2.5 && x <= 2.7) || x > 3.0) << x;
    EXPECT_NE(c.at("outcome"), "deadline-safe");
    EXPECT_LE(c.at("robustness").get<double>(), 1e-9);
  }
  for (const char* file : {"counterexamples.csv", "worst.csv", "falsify.json"})
    EXPECT_TRUE(std::filesystem::exists(dir_ + "/falsify/" + file)) << file;
  const CommandResult global = run_dsrl("falsify --controller " + controller_ + " --task " + task_ +
                                        " --method global --budget 100 --first --json");
  ASSERT_EQ(global.exit_code, 0) << global.err;
  const auto g = nlohmann::json::parse(global.out);
  EXPECT_EQ(g.at("simulations"), g.at("first_counterexample"));
}

TEST_F(VerifyCli, CertifyBracketsTheKnownFraction) {
  const CommandResult r = run_dsrl("certify --controller " + controller_ + " --task " + task_ +
                                   " --tolerance 0.01 --max-seconds 30 --cells " + dir_ +
                                   "/cells.csv --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const double safe = j.at("certified_safe_fraction"), fail = j.at("certified_fail_fraction");
  EXPECT_LE(safe, 0.7);
  EXPECT_GE(1.0 - fail, 0.7);
  EXPECT_LE(j.at("undecided_fraction").get<double>(), 0.01);
  EXPECT_GT(j.at("cells").get<int>(), 1);
  EXPECT_TRUE(j.at("seconds").is_number());
  EXPECT_TRUE(std::filesystem::exists(dir_ + "/cells.csv"));
}

TEST_F(VerifyCli, BadInputsGiveOneLineErrors) {
  // A nonlinear plant.
  const std::string six = dir_ + "/six.onnx";
  ASSERT_TRUE(write_controller(six, 6, 3));
  const CommandResult nonlinear = run_dsrl("certify --controller " + six + " --task attitude");
  EXPECT_NE(nonlinear.exit_code, 0);
  EXPECT_TRUE(one_line(nonlinear.err)) << nonlinear.err;
  EXPECT_NE(nonlinear.err.find("nonlinear"), std::string::npos) << nonlinear.err;
  // A controller of the wrong shape.
  const std::string five = dir_ + "/five.onnx";
  ASSERT_TRUE(write_controller(five, 5));
  const CommandResult shape = run_dsrl("falsify --controller " + five + " --task " + task_);
  EXPECT_NE(shape.exit_code, 0);
  EXPECT_TRUE(one_line(shape.err)) << shape.err;
  EXPECT_NE(shape.err.find("5 inputs"), std::string::npos) << shape.err;
  // A zero budget, a missing task, neither source, a bad method or bound, no threads, a bad slice.
  for (const std::string& args : std::vector<std::string>{
           "falsify --controller " + controller_ + " --task " + task_ + " --budget 0",
        "certify --controller " + controller_ + " --task " + task_ + " --max-cells 0",
        "falsify --controller " + controller_, "certify --task " + task_,
        "falsify --controller " + controller_ + " --task " + task_ + " --method annealing",
        "certify --controller " + controller_ + " --task " + task_ + " --bounds crown",
        "certify --controller " + controller_ + " --task " + task_ + " --threads 0",
        "certify --controller " + controller_ + " --task " + task_ + " --png " + dir_ + "/s.png --slice 1",
           "unreachable --task pendulum --points 3", "unreachable --task " + task_ + " --points 0"}) {
    const CommandResult bad = run_dsrl(args);
    EXPECT_NE(bad.exit_code, 0) << args;
    EXPECT_TRUE(one_line(bad.err)) << args << ": " << bad.err;
  }
}

TEST(VerifyCliTask, UnreachableBoundsTheBestRate) {
  const std::string dir = make_temp_dir();
  const CommandResult r = run_dsrl("unreachable --task " + write_task(dir) + " --points 100 --seed 3 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  // From x0 > 3.5 no action sequence in [-1, 1] reaches |x| <= 0.5 in 3 steps: P* <= 3.5 / 4.
  EXPECT_NEAR(j.at("p_star_hi").get<double>(), 0.875, 0.1);
  EXPECT_EQ(j.at("points"), 100);
}

TEST(VerifyCliTask, OptimalTakesTheTubesUpperBound) {
  // The same integrator as an ODE: optimal alone has no upper bound for it (1); with the tube,
  // x0 > 3.5 is certified unreachable, so P* <= 3.5 / 4 up to sampling.
  const std::string dir = make_temp_dir();
  const std::string path = dir + "/integrator-ode.toml";
  std::ofstream(path) << integrator_toml("integrator-ode", "type = \"ode\"\nrhs = [\"u1\"]\nsubsteps = 2\n");
  const CommandResult plain = run_dsrl("optimal --task " + path + " --points 100 --seed 3 --json");
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  EXPECT_EQ(nlohmann::json::parse(plain.out).at("p_star_hi"), 1.0);
  const CommandResult r =
      run_dsrl("optimal --task " + path + " --points 100 --seed 3 --certify-unreachable --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_NEAR(j.at("p_star_hi").get<double>(), 0.875, 0.1);
  EXPECT_EQ(j.at("certified_by_tube"), j.at("certified_unreachable"));
  EXPECT_LE(j.at("p_star_lo").get<double>(), j.at("p_star_hi").get<double>());
  const CommandResult bad = run_dsrl("optimal --task " + path + " --certify-unreachable --max-pieces 0");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_TRUE(one_line(bad.err)) << bad.err;
}

// A small SAC run of the DC motor at T = 15 on time observations, in `out`.
bool train_motor_run(const std::string& out) {
  const CommandResult train = run_dsrl(
      "train --task dcmotor --deadline 15 --reward ds --obs time --hidden 8,8 --steps 600 "
      "--learning-starts 100 --eval-every 600 --eval-points 5 --batch 32 --out " + out + " --json");
  EXPECT_EQ(train.exit_code, 0) << train.err;
  return train.exit_code == 0;
}

TEST(VerifyCliRun, SampledRateAgreesWithTheCertifiedBracket) {
  const std::string dir = make_temp_dir();
  ASSERT_TRUE(train_motor_run(dir + "/run"));
  const CommandResult c = run_dsrl("certify --run " + dir + "/run --max-seconds 8 --json");
  ASSERT_EQ(c.exit_code, 0) << c.err;
  const auto cj = nlohmann::json::parse(c.out);
  const double lo = cj.at("certified_safe_fraction"), hi = 1.0 - cj.at("certified_fail_fraction").get<double>();
  const CommandResult e = run_dsrl("eval --run " + dir + "/run --points 1000 --seed 4 --json");
  ASSERT_EQ(e.exit_code, 0) << e.err;
  const auto ej = nlohmann::json::parse(e.out);
  const double ci_lo = ej.at("ci95")[0], ci_hi = ej.at("ci95")[1];
  EXPECT_LE(ci_lo, hi) << "sampled [" << ci_lo << ", " << ci_hi << "], certified [" << lo << ", " << hi << "]";
  EXPECT_GE(ci_hi, lo) << "sampled [" << ci_lo << ", " << ci_hi << "], certified [" << lo << ", " << hi << "]";
  const CommandResult f = run_dsrl("falsify --run " + dir + "/run --budget 200 --json");
  ASSERT_EQ(f.exit_code, 0) << f.err;
  EXPECT_EQ(nlohmann::json::parse(f.out).at("simulations"), 200);
}

// The issue's reproduction: OTHER is the run's task with only [initial] narrowed. simulate and
// certify with --task OTHER act with the run's controller: the action the run and its ONNX export
// apply at the same state, and the certificate of the export (which takes the state unscaled, so it
// is the same function on any task) on OTHER.
TEST(VerifyCliRun, AnotherTaskIsCertifiedWithTheRunsOwnController) {
  const std::string dir = make_temp_dir();
  ASSERT_TRUE(train_motor_run(dir + "/run"));
  std::string task = read_file(dir + "/run/task.toml");
  const std::size_t at = task.find("[initial]\nlow = ");
  ASSERT_NE(at, std::string::npos) << task;
  const std::size_t end = task.find('\n', task.find("\nhigh = ", at) + 1);
  task.replace(at, end - at, "[initial]\nlow = [1.0, -0.2, -2.0]\nhigh = [2.0, 0.2, 2.0]");
  const std::string other = dir + "/other.toml";
  std::ofstream(other) << task;
  const CommandResult exported =
      run_dsrl("export --run " + dir + "/run --format onnx --out " + dir + "/run.onnx --json");
  ASSERT_EQ(exported.exit_code, 0) << exported.err;

  auto first_action = [&](const std::string& controller) {
    const CommandResult r = run_dsrl("simulate " + controller + " --x0 1.5,0.1,-1 --steps 1 --json");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return nlohmann::json::parse(r.out).at("actions").at(0).at(0).get<double>();
  };
  const double own = first_action("--run " + dir + "/run");
  const double moved = first_action("--run " + dir + "/run --task " + other);
  const double onnx = first_action("--controller " + dir + "/run.onnx --task " + other);
  EXPECT_EQ(moved, own);
  EXPECT_NEAR(onnx, own, 1e-4 * (1.0 + std::abs(own)));

  const std::string budget = " --max-cells 400 --max-seconds 120 --json";
  const CommandResult by_run = run_dsrl("certify --run " + dir + "/run --task " + other + budget);
  const CommandResult by_onnx =
      run_dsrl("certify --controller " + dir + "/run.onnx --task " + other + budget);
  ASSERT_EQ(by_run.exit_code, 0) << by_run.err;
  ASSERT_EQ(by_onnx.exit_code, 0) << by_onnx.err;
  const auto a = nlohmann::json::parse(by_run.out), b = nlohmann::json::parse(by_onnx.out);
  // The export's weights are the run's rounded to float, which may move a cell on a knife edge;
  // the controller of another input scaling certifies other fractions (by 0.005 on this run).
  for (const char* key : {"certified_safe_fraction", "certified_fail_fraction"})
    EXPECT_NEAR(a.at(key).get<double>(), b.at(key).get<double>(), 1e-3) << key;
}

}  // namespace
}  // namespace dsrl::testing
