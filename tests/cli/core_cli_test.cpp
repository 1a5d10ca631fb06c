// The issue-2 commands end to end: dsrl tasks, task show, simulate, rollout, props; and that every
// bad input ends with one line on stderr and a non-zero exit, never a crash.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "cli_harness.h"

namespace dsrl::testing {
namespace {

nlohmann::json parse(const CommandResult& r) { return nlohmann::json::parse(r.out); }

TEST(CliCore, TasksJsonListsEveryBuiltin) {
  const CommandResult r = run_dsrl("tasks --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto tasks = parse(r)["tasks"];
  ASSERT_EQ(tasks.size(), 6u);
  EXPECT_EQ(tasks[0]["name"], "dcmotor");
  EXPECT_EQ(tasks[0]["state_dim"], 3);
  EXPECT_EQ(tasks[0]["action_dim"], 1);
  EXPECT_TRUE(tasks[0]["actions"].is_null());
  EXPECT_EQ(tasks[0]["deadlines"], nlohmann::json({15, 20, 30}));
  EXPECT_TRUE(tasks[1]["action_dim"].is_null());
  EXPECT_EQ(tasks[1]["actions"].size(), 6u);
  EXPECT_DOUBLE_EQ(tasks[1]["dt"].get<double>(), 0.05);
}

TEST(CliCore, TaskShowPrintsTomlThatLoadsBackUnchanged) {
  const std::string dir = make_temp_dir();
  for (const char* name : {"dcmotor", "attitude", "pendulum", "chain", "dcmotor-discrete"}) {
    const CommandResult first = run_dsrl(std::string("task show ") + name);
    ASSERT_EQ(first.exit_code, 0) << first.err;
    const std::string path = dir + "/" + name + ".toml";
    std::ofstream(path) << first.out;
    const CommandResult again = run_dsrl("task show " + path);
    ASSERT_EQ(again.exit_code, 0) << again.err;
    EXPECT_EQ(first.out, again.out) << name;
  }
}

TEST(CliCore, SimulateDcMotorMatchesTheIndependentReference) {
  // Same reference as the plant test (torch matrix_exp, computed outside dsrl).
  const CommandResult r = run_dsrl("simulate --task dcmotor --x0 0.3,-0.5,2 --actions '1;-3;10' --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto states = parse(r)["states"];
  ASSERT_EQ(states.size(), 4u);
  EXPECT_DOUBLE_EQ(states[0][0].get<double>(), 0.3);
  EXPECT_NEAR(states[3][0].get<double>(), 0.2863514714013297, 1e-9);
  EXPECT_NEAR(states[3][2].get<double>(), 2.586683492756804, 1e-9);
}

TEST(CliCore, RolloutIsReproducibleAndReportsTheRate) {
  const std::string args = "rollout --task dcmotor --reward ds --policy random --episodes 20 --seed 3 --json";
  const CommandResult a = run_dsrl(args), b = run_dsrl(args);
  ASSERT_EQ(a.exit_code, 0) << a.err;
  EXPECT_EQ(a.out, b.out);
  const auto out = parse(a);
  ASSERT_EQ(out["episodes"].size(), 20u);
  int safe = 0;
  for (const auto& e : out["episodes"]) {
    safe += e["deadline_safe"].get<bool>();
    if (e["deadline_safe"].get<bool>()) {
      EXPECT_NEAR(e["return"].get<double>(), 10.0, 1e-9);
    }
    EXPECT_TRUE(e.contains("reach_step") && e.contains("collision_step") && e.contains("steps"));
  }
  EXPECT_DOUBLE_EQ(out["ds_rate"].get<double>(), safe / 20.0);
  for (const char* reward : {"ds-pac", "pbrs", "episodic", "distance", "stl"}) {
    const CommandResult other = run_dsrl(std::string("rollout --task attitude --episodes 3 --reward ") + reward);
    EXPECT_EQ(other.exit_code, 0) << reward << ": " << other.err;
  }
  EXPECT_EQ(run_dsrl("rollout --task pendulum --reward native --obs plain --policy zero --episodes 2").exit_code, 0);
  EXPECT_EQ(run_dsrl("rollout --task dcmotor-discrete --reward ds-pac --episodes 2 --json").exit_code, 0);
}

TEST(CliCore, PropsShowsPbrsPreferringAsapAndDsEqual) {
  const CommandResult r = run_dsrl("props --chain 3 --deadline 5 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto out = parse(r);
  EXPECT_EQ(out["policies_enumerated"], 32);
  EXPECT_EQ(out["deadline_safe_count"], 16);
  EXPECT_EQ(out["asap_count"], 4);
  EXPECT_EQ(out["asap_subset_of_deadline_safe"], true);
  EXPECT_EQ(out["ds_returns_distinct_over_deadline_safe"], 1);
  EXPECT_GT(out["returns"]["pbrs"]["asap"].get<double>(), out["returns"]["pbrs"]["slowest_deadline_safe"].get<double>());
  EXPECT_EQ(out["returns"]["ds"]["asap"], out["returns"]["ds"]["slowest_deadline_safe"]);
}

struct BadCommand {
  std::string arguments;
  std::string fragment;  // must appear in the one-line message
};

TEST(CliCore, BadInputsFailWithOneLineNamingTheProblem) {
  const std::string dir = make_temp_dir();
  std::ofstream(dir + "/syntax.toml") << "name = \"x\"\ndeadline = [\n";
  std::ofstream(dir + "/radius.toml") << "name = \"x\"\ndt = 0.1\ndeadline = 5\n[plant]\ntype = \"linear\"\n"
                                         "A = [[0]]\nB = [[1]]\n[actions]\nlow = [-1]\nhigh = [1]\n"
                                         "[initial]\nlow = [0]\nhigh = [1]\n[target]\ncenter = [0]\nradius = -2\n";
  std::filesystem::create_directory(dir + "/folder.toml");
  // A unicycle with a right-hand side left out.
  std::ofstream(dir + "/two-rhs.toml") << "name = \"u\"\ndt = 0.1\ndeadline = 5\n[plant]\ntype = \"ode\"\n"
                                          "rhs = [\"cos(x3)\", \"sin(x3)\"]\n[actions]\nlow = [-1]\nhigh = [1]\n"
                                          "[initial]\nlow = [0, 0, 0]\nhigh = [0, 0, 0]\n[target]\n"
                                          "center = [1, 0, 0]\nradius = 0.2\n";
  const std::vector<BadCommand> cases = {
      {"rollout --task nosuchtask", "unknown task 'nosuchtask'"},
      {"rollout --task " + dir + "/missing.toml", "task file '" + dir + "/missing.toml' does not exist"},
      {"task show " + dir + "/folder.toml", "task file '" + dir + "/folder.toml' is a directory"},
      {"task show " + dir, "task file '" + dir + "' is a directory"},
      {"task show " + dir + "/two-rhs.toml", "two-rhs.toml: plant.rhs has 2 entries but the state has 3"},
      {"stl eval --formula 'F[0,1](x1 > 0)' --trace " + dir + "/missing.csv",
       "trace file '" + dir + "/missing.csv' does not exist"},
      {"stl eval --formula 'F[0,1](x1 > 0)' --trace " + dir, "trace file '" + dir + "' is a directory"},
      {"eval --controller " + dir + "/missing.onnx --task dcmotor", "ONNX file '" + dir + "/missing.onnx' does not exist"},
      {"plot --trajectories " + dir + "/missing.csv", "trajectories file '" + dir + "/missing.csv' does not exist"},
      {"train --config " + dir + "/missing.toml --out " + dir + "/run", "config file '" + dir + "/missing.toml' does not exist"},
      {"eval --run " + dir + "/norun", "run directory '" + dir + "/norun' does not exist"},
      {"eval --run " + dir + "/radius.toml", "run directory '" + dir + "/radius.toml' is not a directory"},
      {"sweep collect " + dir + "/nosweep", "sweep directory '" + dir + "/nosweep' does not exist"},
      {"sweep plan " + dir + "/nogrid.toml --out " + dir + "/sweep", "grid file '" + dir + "/nogrid.toml' does not exist"},
      {"plot " + dir + "/norun", "directory '" + dir + "/norun' does not exist"},
      {"rollout --task " + dir + "/syntax.toml", "syntax.toml:2"},
      {"task show " + dir + "/radius.toml", "target: radius must be > 0"},
      {"rollout --task dcmotor --reward fast", "unknown reward 'fast'"},
      {"rollout --task dcmotor --obs full", "unknown observation 'full'"},
      {"rollout --task dcmotor --episodes 0", "--episodes"},
      {"rollout --task dcmotor --episodes many", "--episodes"},
      {"rollout --task dcmotor --policy smart", "--policy"},
      {"rollout --task chain --reward native", "native"},
      {"rollout --task dcmotor --deadline -3", "deadline"},
      {"simulate --task dcmotor --x0 1,2 --actions 0", "--x0 has 2 entries"},
      {"simulate --task dcmotor --x0 1,x,3 --actions 0", "'x' is not a number"},
      {"simulate --task dcmotor --x0 1,2,3 --actions '1;;2'", "--actions step 2"},
      {"simulate --task dcmotor --x0 1,2,3 --actions 1,2", "2 components"},
      {"simulate --task dcmotor --x0 nan,0,0 --actions 1", "not finite"},
      {"props --chain 3 --deadline 40", "deadline must be in 1..24"},
      {"frobnicate", "unknown command 'frobnicate'"},
      {"rollout", "--task is required"},
  };
  for (const BadCommand& bad : cases) {
    const CommandResult r = run_dsrl(bad.arguments);
    EXPECT_NE(r.exit_code, 0) << bad.arguments;
    EXPECT_LT(r.exit_code, 128) << bad.arguments << " crashed";
    EXPECT_NE(r.err.find(bad.fragment), std::string::npos) << bad.arguments << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << bad.arguments << ": " << r.err;
    EXPECT_TRUE(r.out.empty()) << bad.arguments;
  }
}

TEST(CliCore, HelpAndVersionExitZero) {
  EXPECT_EQ(run_dsrl("--help").exit_code, 0);
  EXPECT_EQ(run_dsrl("rollout --help").exit_code, 0);
  EXPECT_EQ(run_dsrl("--version").exit_code, 0);
}

}  // namespace
}  // namespace dsrl::testing
