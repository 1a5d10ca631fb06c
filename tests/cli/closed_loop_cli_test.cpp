// Closed loops through the binary: dsrl export, --controller on eval/rollout/simulate (a run
// exported as ONNX evaluates to the run's own rate), --run on simulate and rollout, eval
// --trajectories and plot --trajectories, and one-line errors for bad input.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fmt/format.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "cli/cli_harness.h"
#include "support/python.h"

namespace dsrl::testing {
namespace {

namespace fs = std::filesystem;

// A small SAC run of the DC motor on rmdp observations that reaches from some states (about a
// quarter with this seed), so equal rates say something.
const std::string& trained_run() {
  static const std::string dir = [] {
    const std::string out = make_temp_dir() + "/run";
    const CommandResult r = run_dsrl(
        "train --task dcmotor --deadline 15 --reward ds --obs rmdp --hidden 16,16 --steps 4000 "
        "--lr 1e-3 --learning-starts 100 --eval-every 4000 --eval-points 5 --batch 32 --out " + out +
        " --json");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return out;
  }();
  return dir;
}

bool one_line(const std::string& s) { return !s.empty() && s.find('\n') == s.size() - 1; }

TEST(ClosedLoopCli, ExportedOnnxEvaluatesToTheRunsOwnRate) {
  const std::string& run = trained_run();
  const std::string dir = make_temp_dir();
  const CommandResult ex = run_dsrl("export --run " + run + " --format onnx --out " + dir + "/p.onnx --json");
  ASSERT_EQ(ex.exit_code, 0) << ex.err;
  const auto files = nlohmann::json::parse(ex.out).at("files");
  // p.onnx, POLAR's p.polar.txt (named by the system file), p.system.json, p.spec.json,
  // p.settings.json, p.problem.txt.
  ASSERT_EQ(files.size(), 6u);
  for (const auto& f : files) EXPECT_TRUE(fs::exists(f.get<std::string>())) << f;
  EXPECT_EQ(nlohmann::json::parse(read_file(dir + "/p.system.json")).at("neural_network"), "p.polar.txt");

  const CommandResult own = run_dsrl("eval --run " + run + " --points 200 --seed 3 --json");
  ASSERT_EQ(own.exit_code, 0) << own.err;
  const CommandResult theirs = run_dsrl("eval --controller " + dir + "/p.onnx --task " + run +
                                        "/task.toml --points 200 --seed 3 --json");
  ASSERT_EQ(theirs.exit_code, 0) << theirs.err;
  const auto a = nlohmann::json::parse(own.out), b = nlohmann::json::parse(theirs.out);
  EXPECT_GT(a.at("ds_rate").get<double>(), 0.0);  // the comparison is not 0 against 0
  EXPECT_EQ(b.at("ds_rate"), a.at("ds_rate"));
  EXPECT_EQ(b.at("reach_rate"), a.at("reach_rate"));
  EXPECT_EQ(b.at("collision_rate"), a.at("collision_rate"));
  EXPECT_EQ(b.at("obs"), "rmdp");
  EXPECT_EQ(b.at("clip"), true);

  for (const char* format : {"polar", "verisig", "c"}) {
    const CommandResult r = run_dsrl("export --run " + run + " --format " + format + " --out " + dir +
                                     "/motor." + (std::string(format) == "c" ? "c" : "txt") +
                                     " --no-verifier-files");
    EXPECT_EQ(r.exit_code, 0) << format << ": " << r.err;
  }
  EXPECT_TRUE(fs::exists(dir + "/motor.h"));
}

TEST(ClosedLoopCli, AngleTaskNotesAtTrainTimeAndExportsToOnnxAndC) {
  const std::string dir = make_temp_dir();
  const CommandResult train = run_dsrl("train --task pendulum --deadline 30 --reward ds --obs plain --hidden 16 "
                                       "--batch 32 --steps 300 --eval-every 300 --eval-points 2 --out " +
                                       dir + "/run");
  ASSERT_EQ(train.exit_code, 0) << train.err;
  EXPECT_NE(train.err.find("dsrl: note: task 'pendulum' observes x1 as (cos, sin): its policy exports to "
                           "onnx and c, not to polar or verisig"),
            std::string::npos)
      << train.err;
  for (const char* format : {"onnx", "c"}) {
    const CommandResult r = run_dsrl("export --run " + dir + "/run --format " + format + " --out " + dir +
                                     "/pendulum." + format + " --json");
    ASSERT_EQ(r.exit_code, 0) << format << ": " << r.err;
    EXPECT_EQ(nlohmann::json::parse(r.out).at("inputs"), nlohmann::json::parse(R"(["x1", "x2"])"));
  }
  // POLAR's network cannot be written, so neither is the system file naming it (pendulum has no
  // ODE form besides); the refusal of the format itself is one line.
  const CommandResult polar = run_dsrl("export --run " + dir + "/run --format polar --out " + dir + "/p.txt");
  EXPECT_NE(polar.exit_code, 0);
  EXPECT_TRUE(one_line(polar.err)) << polar.err;
  EXPECT_NE(polar.err.find("POLAR export: the network takes the cos and sin of inputs [0]"), std::string::npos)
      << polar.err;
  // The ONNX file in dsrl's closed loop gives the run's own rate.
  const CommandResult own = run_dsrl("eval --run " + dir + "/run --points 50 --seed 4 --json");
  const CommandResult theirs = run_dsrl("eval --controller " + dir + "/pendulum.onnx --task " + dir +
                                        "/run/task.toml --points 50 --seed 4 --json");
  ASSERT_EQ(own.exit_code, 0) << own.err;
  ASSERT_EQ(theirs.exit_code, 0) << theirs.err;
  EXPECT_EQ(nlohmann::json::parse(theirs.out).at("ds_rate"), nlohmann::json::parse(own.out).at("ds_rate"));
  EXPECT_NEAR(nlohmann::json::parse(theirs.out).at("mean_return").get<double>(),
              nlohmann::json::parse(own.out).at("mean_return").get<double>(), 1e-3);
}

TEST(ClosedLoopCli, AttitudeRunExportsInEveryFormat) {
  const std::string dir = make_temp_dir();
  const CommandResult train = run_dsrl("train --task attitude --reward ds --obs plain --hidden 16,16 --batch 32 "
                                       "--steps 300 --eval-every 300 --eval-points 2 --out " + dir + "/run --json");
  ASSERT_EQ(train.exit_code, 0) << train.err;
  for (const char* format : {"onnx", "polar", "verisig", "c"}) {
    const std::string out = dir + "/attitude_" + format + (std::string(format) == "c" ? ".c" : ".net");
    const CommandResult r = run_dsrl("export --run " + dir + "/run --format " + format + " --out " + out + " --json");
    ASSERT_EQ(r.exit_code, 0) << format << ": " << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j.at("observation"), "plain");
    // The network (and the C header), POLAR's network unless it is the export, POLAR's system,
    // specification and settings files, the text.
    const std::size_t files = std::string(format) == "c" ? 7u : std::string(format) == "polar" ? 5u : 6u;
    EXPECT_EQ(j.at("files").size(), files) << j.dump();
    for (const auto& f : j.at("files")) EXPECT_GT(fs::file_size(f.get<std::string>()), 0u) << f;
  }
  // A plain policy is a state-feedback controller: as ONNX it evaluates to the run's rate.
  const CommandResult own = run_dsrl("eval --run " + dir + "/run --points 100 --seed 2 --json");
  const CommandResult theirs = run_dsrl("eval --controller " + dir + "/attitude_onnx.net --task attitude "
                                        "--points 100 --seed 2 --json");
  ASSERT_EQ(own.exit_code, 0) << own.err;
  ASSERT_EQ(theirs.exit_code, 0) << theirs.err;
  EXPECT_EQ(nlohmann::json::parse(theirs.out).at("ds_rate"), nlohmann::json::parse(own.out).at("ds_rate"));
  // dsrl's actor runs in float, the imported network in double: returns agree to float rounding.
  EXPECT_NEAR(nlohmann::json::parse(theirs.out).at("mean_return").get<double>(),
              nlohmann::json::parse(own.out).at("mean_return").get<double>(), 1e-4);
}

TEST(ClosedLoopCli, SimulateAndRolloutARunWithAHeaderAndMarks) {
  const std::string& run = trained_run();
  const CommandResult text = run_dsrl("simulate --run " + run + " --x0 0.1,0,0 --steps 4");
  ASSERT_EQ(text.exit_code, 0) << text.err;
  std::istringstream lines(text.out);
  std::string first, header;
  std::getline(lines, first);
  std::getline(lines, header);
  EXPECT_EQ(first.rfind("task dcmotor", 0), 0u) << first;
  EXPECT_EQ(header, "step          x1          x2          x3          u1      reward  marks");

  const CommandResult json = run_dsrl("simulate --run " + run + " --x0 0.1,0,0 --steps 4 --json");
  ASSERT_EQ(json.exit_code, 0) << json.err;
  const auto j = nlohmann::json::parse(json.out);
  EXPECT_EQ(j.at("states").size(), 5u);
  EXPECT_EQ(j.at("actions").size(), 4u);
  EXPECT_EQ(j.at("in_target").size(), 5u);
  EXPECT_EQ(j.at("states")[0], (nlohmann::json{0.1, 0.0, 0.0}));

  const CommandResult roll = run_dsrl("rollout --run " + run + " --episodes 3 --seed 2 --json");
  ASSERT_EQ(roll.exit_code, 0) << roll.err;
  const auto r = nlohmann::json::parse(roll.out);
  ASSERT_EQ(r.at("episodes").size(), 3u);
  for (const auto& e : r.at("episodes")) {
    EXPECT_EQ(e.at("states").size(), e.at("steps").get<std::size_t>() + 1);
    EXPECT_EQ(e.at("in_unsafe").size(), e.at("states").size());
  }
}

TEST(ClosedLoopCli, EvalWritesTrajectoriesAndPlotDrawsThem) {
  const std::string& run = trained_run();
  const std::string dir = make_temp_dir();
  const CommandResult e =
      run_dsrl("eval --run " + run + " --points 20 --seed 3 --trajectories " + dir + "/t.csv --states 0,4");
  ASSERT_EQ(e.exit_code, 0) << e.err;
  std::istringstream rows(read_file(dir + "/t.csv"));
  std::string line;
  int trajectories[2] = {0, 0};
  bool header = false;
  while (std::getline(rows, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (!header) {
      EXPECT_EQ(line, "trajectory,step,x1,x2,x3,u1,reward,in_target,in_unsafe,outside_limits");
      header = true;
      continue;
    }
    const std::string label = line.substr(0, line.find(','));
    ASSERT_TRUE(label == "0" || label == "4") << line;
    ++trajectories[label == "4"];
  }
  EXPECT_TRUE(header);
  EXPECT_GE(trajectories[0], 2);
  EXPECT_GE(trajectories[1], 2);

  const CommandResult p = run_dsrl("plot --trajectories " + dir + "/t.csv --json");
  ASSERT_EQ(p.exit_code, 0) << p.err;
  const auto figures = nlohmann::json::parse(p.out).at("figures");
  ASSERT_EQ(figures.size(), 2u);
  for (const auto& f : figures) EXPECT_GT(fs::file_size(f.get<std::string>()), 1000u) << f;
}

// Prints the largest difference between the actions in a rollout's JSON and numpy's forward pass.
constexpr const char* kCompare = R"PY(
import json, sys
import numpy as np
import onnx
from onnx import numpy_helper
model = onnx.load(sys.argv[1])
p = {t.name: numpy_helper.to_array(t).astype(np.float64) for t in model.graph.initializer}
episode = json.load(open(sys.argv[2]))["episodes"][0]
x = np.array(episode["states"][:len(episode["actions"])], dtype=np.float64)
h = x
for l in range(3):
    h = h @ p[f"W{l}"].T + p[f"B{l}"]
    if l < 2:
        h = 1.0 / (1.0 + np.exp(-h))
print(np.abs(h - np.array(episode["actions"])).max())
)PY";

TEST(ClosedLoopCli, AinncsStyleOnnxControllerMatchesNumpyAndThePlant) {
  const std::string dir = make_temp_dir();
  // An ARCH-COMP AINNCS-style controller (tests/support/make_ainncs_onnx.py): through rollout
  // --controller its actions are numpy's forward pass of the states, and its states are the
  // plant's (the open loop of simulate through the same actions).
  const std::optional<std::string> found = testing::python_with_onnx(dir + "/probe.log");
  if (!found) GTEST_SKIP() << "python3 with onnx (Debian's python3-onnx) is not installed";
  const std::string python = *found;
  std::ofstream(dir + "/compare.py") << kCompare;
  ASSERT_EQ(std::system((python + " " + testing::support_script("make_ainncs_onnx.py") + " " + dir +
                         "/ainncs.onnx --hidden 16 --seed 11 --softplus " + dir + "/ainncs-softplus.onnx > " +
                         dir + "/make.log 2>&1").c_str()),
            0)
      << read_file(dir + "/make.log");
  const CommandResult r = run_dsrl("rollout --controller " + dir +
                                   "/ainncs.onnx --task attitude --episodes 1 --seed 5 --clip off --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ofstream(dir + "/rollout.json") << r.out;
  ASSERT_EQ(std::system((python + " " + dir + "/compare.py " + dir + "/ainncs.onnx " + dir + "/rollout.json > " + dir +
                         "/diff.txt 2>&1").c_str()),
            0)
      << read_file(dir + "/diff.txt");
  EXPECT_LT(std::stod(read_file(dir + "/diff.txt")), 1e-9) << read_file(dir + "/diff.txt");

  const auto episode = nlohmann::json::parse(r.out).at("episodes")[0];
  const auto& states = episode.at("states");
  ASSERT_GE(episode.at("actions").size(), 1u);
  std::string x0, actions;
  auto numbers = [](const nlohmann::json& v) {
    std::string s;
    for (const auto& x : v) {
      if (!s.empty()) s += ',';
      s += fmt::format("{:.17g}", x.get<double>());
    }
    return s;
  };
  x0 = numbers(states[0]);
  for (const auto& a : episode.at("actions")) {
    if (!actions.empty()) actions += ';';
    actions += numbers(a);
  }
  const CommandResult open = run_dsrl("simulate --task attitude --x0 " + x0 + " --actions '" + actions + "' --json");
  ASSERT_EQ(open.exit_code, 0) << open.err;
  EXPECT_EQ(nlohmann::json::parse(open.out).at("states"), states);

  // An unsupported operator, and 6 inputs for the DC motor's 3 states: one line each, naming it.
  const CommandResult softplus = run_dsrl("rollout --controller " + dir + "/ainncs-softplus.onnx --task attitude");
  EXPECT_NE(softplus.exit_code, 0);
  EXPECT_TRUE(one_line(softplus.err)) << softplus.err;
  EXPECT_NE(softplus.err.find("Softplus"), std::string::npos) << softplus.err;
  const CommandResult size = run_dsrl("rollout --controller " + dir + "/ainncs.onnx --task dcmotor");
  EXPECT_NE(size.exit_code, 0);
  EXPECT_TRUE(one_line(size.err)) << size.err;
}

TEST(ClosedLoopCli, BadInputIsOneLineAndNonZero) {
  const std::string& run = trained_run();
  const std::string dir = make_temp_dir();
  ASSERT_EQ(run_dsrl("export --run " + run + " --format onnx --out " + dir + "/p.onnx").exit_code, 0);
  const std::string onnx = dir + "/p.onnx";
  const std::string bytes = read_file(onnx);
  { std::ofstream(dir + "/cut.onnx", std::ios::binary) << bytes.substr(0, bytes.size() / 2); }
  for (const std::string& args :
       {"export --run " + run + " --format nnet --out " + dir + "/x",
        "export --run /nonexistent/run --format onnx --out " + dir + "/x.onnx",
        "eval --controller " + dir + "/missing.onnx --task dcmotor",
        "eval --controller " + run + "/task.toml --task dcmotor",  // not ONNX
        "eval --controller " + dir + "/cut.onnx --task dcmotor",   // truncated
        "eval --controller " + onnx,                               // no task
        "eval --controller " + onnx + " --task pendulum",          // another plant
        "eval --run " + run + " --controller " + onnx,
        "eval --controller " + onnx + " --task dcmotor --clip maybe",
        "eval --run " + run + " --trajectories " + dir + "/t.csv --points 20 --states 99",
        "simulate --run " + run + " --x0 0.1,0",
        "simulate --run " + run + " --x0 0,0,0 --actions 1",
        "rollout --run " + run + " --policy zero",
        "rollout --controller " + onnx + " --task dcmotor --obs plain",
        "plot --trajectories " + run + "/task.toml"}) {
    const CommandResult r = run_dsrl(args);
    EXPECT_NE(r.exit_code, 0) << args;
    EXPECT_TRUE(one_line(r.err)) << args << ": " << r.err;
  }
}

}  // namespace
}  // namespace dsrl::testing
