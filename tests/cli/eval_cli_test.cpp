// dsrl optimal (and dsrl eval once a run exists) through the binary.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>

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
