// dsrl optimal (and dsrl eval once a run exists) through the binary.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>
#include <sstream>

#include "cli/cli_harness.h"

namespace dsrl::testing {
namespace {

// x_{k+1} = x_k + u_k with |u| <= 1 (exact ZOH of x' = u, dt = 1), x0 in [0, 10], target
// [-0.5, 0.5]: reachable by step T iff x0 <= T + 0.5, so P* = (T + 0.5) / 10 for T <= 9.
std::string write_integrator(const std::string& dir) {
  const std::string path = dir + "/integrator.toml";
  std::ofstream(path) << R"(name = "integrator"
dt = 1.0
deadline = 3
[plant]
type = "linear"
time = "continuous"
A = [[0.0]]
B = [[1.0]]
[actions]
low = [-1.0]
high = [1.0]
[initial]
low = [0.0]
high = [10.0]
[target]
center = [0.0]
radius = 0.5
)";
  return path;
}

TEST(OptimalCli, BracketsTheIntegratorsKnownRate) {
  const std::string dir = make_temp_dir();
  const std::string task = write_integrator(dir);
  const CommandResult r =
      run_dsrl("optimal --task " + task + " --deadline 3 --points 400 --seed 2 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const double lo = j.at("p_star_lo"), hi = j.at("p_star_hi");
  EXPECT_EQ(j.at("points"), 400);
  EXPECT_DOUBLE_EQ(lo, hi);  // exact on an obstacle-free linear task
  EXPECT_NEAR(lo, 0.35, 0.075);  // 3 standard errors of 400 draws
  EXPECT_TRUE(j.at("method").is_string());
  const auto ci = j.at("ci95");
  EXPECT_LE(ci[0].get<double>(), lo);
  EXPECT_GE(ci[1].get<double>(), hi);
}

TEST(OptimalCli, SameSeedSameAnswerAnyThreads) {
  const std::string dir = make_temp_dir();
  const std::string task = write_integrator(dir);
  const CommandResult a = run_dsrl("optimal --task " + task + " --points 50 --seed 4 --json");
  const CommandResult b =
      run_dsrl("optimal --task " + task + " --points 50 --seed 4 --threads 2 --json");
  ASSERT_EQ(a.exit_code, 0) << a.err;
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_EQ(nlohmann::json::parse(a.out).at("p_star_lo"),
            nlohmann::json::parse(b.out).at("p_star_lo"));
}

// The witnesses file is a trajectories file that dsrl plot draws; on the integrator at T = 3 a
// witness exists exactly from x0 <= 3.5, and reaches by step ceil(x0 - 0.5) at the latest 3.
TEST(OptimalCli, WritesTheWitnessesAsTrajectoriesThatPlotDraws) {
  const std::string dir = make_temp_dir();
  const std::string task = write_integrator(dir);
  const std::string file = dir + "/witnesses.csv";
  const CommandResult r = run_dsrl("optimal --task " + task + " --deadline 3 --points 40 --seed 2 "
                                   "--witnesses " + file + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const int witnesses = nlohmann::json::parse(r.out).at("witnesses");
  ASSERT_GT(witnesses, 0);
  std::ifstream in(file);
  std::string line;
  int starts = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line.rfind("trajectory", 0) == 0) continue;
    std::stringstream row(line);
    std::string label, step, x;
    std::getline(row, label, ',');
    std::getline(row, step, ',');
    std::getline(row, x, ',');
    if (step == "0") {
      ++starts;
      EXPECT_LE(std::stod(x), 3.5) << line;
    }
  }
  EXPECT_EQ(starts, witnesses);
  const CommandResult plot = run_dsrl("plot --trajectories " + file + " --out " + dir);
  EXPECT_EQ(plot.exit_code, 0) << plot.err;
}

TEST(OptimalCli, RejectsDiscreteTasksAndBadOptions) {
  const CommandResult discrete = run_dsrl("optimal --task dcmotor-discrete --points 5");
  EXPECT_NE(discrete.exit_code, 0);
  EXPECT_NE(discrete.err.find("discrete"), std::string::npos) << discrete.err;
  EXPECT_NE(run_dsrl("optimal --task dcmotor --points 0").exit_code, 0);
  EXPECT_NE(run_dsrl("optimal --points 5").exit_code, 0);
  EXPECT_NE(run_dsrl("optimal --task no-such-task").exit_code, 0);
}

}  // namespace
}  // namespace dsrl::testing

namespace dsrl::testing {
namespace {

TEST(EvalCli, EvaluatesATrainedRunAndWritesEvalJson) {
  const std::string dir = make_temp_dir();
  const CommandResult train = run_dsrl(
      "train --task dcmotor --deadline 15 --reward ds --obs rmdp --hidden 8,8 --steps 300 "
      "--learning-starts 100 --eval-every 300 --eval-points 5 --batch 32 --out " + dir +
      "/run --json");
  ASSERT_EQ(train.exit_code, 0) << train.err;
  const CommandResult a = run_dsrl("eval --run " + dir + "/run --points 300 --seed 3 --json");
  ASSERT_EQ(a.exit_code, 0) << a.err;
  const auto j = nlohmann::json::parse(a.out);
  const double ds = j.at("ds_rate"), reach = j.at("reach_rate");
  EXPECT_EQ(j.at("points"), 300);
  EXPECT_EQ(j.at("deadline"), 15);
  EXPECT_EQ(j.at("reward"), "ds");
  EXPECT_LE(ds, reach);
  EXPECT_NEAR(ds + j.at("collision_rate").get<double>() + j.at("miss_rate").get<double>() +
                  j.at("failure_rate").get<double>(),
              1.0, 1e-12);
  EXPECT_LE(j.at("ci95")[0].get<double>(), ds);
  EXPECT_GE(j.at("ci95")[1].get<double>(), ds);
  std::ifstream stored(dir + "/run/eval.json");
  ASSERT_TRUE(stored.good());
  EXPECT_EQ(nlohmann::json::parse(stored).at("ds_rate"), j.at("ds_rate"));
  // The rate does not depend on the thread count.
  const CommandResult b =
      run_dsrl("eval --run " + dir + "/run --points 300 --seed 3 --threads 2 --json");
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_EQ(nlohmann::json::parse(b.out).at("ds_rate"), j.at("ds_rate"));
  // Per-state outcomes: one row per state, and the deadline-safe rows give the same rate.
  const CommandResult c = run_dsrl("eval --run " + dir + "/run --points 300 --seed 3 --episodes " +
                                   dir + "/episodes.csv");
  ASSERT_EQ(c.exit_code, 0) << c.err;
  std::istringstream rows(read_file(dir + "/episodes.csv"));
  std::string line;
  std::getline(rows, line);
  EXPECT_EQ(line, "index,x0_1,x0_2,x0_3,outcome,reach_step,collision_step,failure_step,return");
  int count = 0, safe = 0;
  while (std::getline(rows, line)) {
    ++count;
    if (line.find(",deadline-safe,") != std::string::npos) ++safe;
  }
  EXPECT_EQ(count, 300);
  EXPECT_DOUBLE_EQ(safe / 300.0, ds);
  EXPECT_NE(run_dsrl("eval --run " + dir + "/run --episodes /nonexistent/dir/e.csv").exit_code, 0);
}

TEST(EvalCli, RejectsAMissingRun) {
  const CommandResult r = run_dsrl("eval --run /nonexistent/run");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("run directory '/nonexistent/run' does not exist"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace dsrl::testing
