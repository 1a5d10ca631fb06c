// dsrl train --agent dgpq on discrete-action tasks.

#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "cli_harness.h"

namespace dsrl::testing {
namespace {

TEST(CliTrainDgpq, LearnsTheChainAndWritesProgress) {
  const std::string dir = make_temp_dir();
  const CommandResult r = run_dsrl("train --task chain:4 --agent dgpq --reward ds-pac --obs rmdp-compact "
                                   "--episodes 30 --eval-points 5 --seed 1 --out " + dir + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto out = nlohmann::json::parse(r.out);
  EXPECT_EQ(out["episodes"], 30);
  // Every chain episode from state 0 can reach within T = 6, so the greedy policy should too.
  EXPECT_EQ(out["final_ds_rate"].get<double>(), 1.0);
  EXPECT_TRUE(std::filesystem::exists(dir + "/progress.csv"));
}

TEST(CliTrainDgpq, RunsOnTheDiscreteDcMotor) {
  const std::string dir = make_temp_dir();
  const CommandResult r = run_dsrl("train --task dcmotor-discrete --agent dgpq --reward ds-pac --episodes 4 "
                                   "--eval-points 5 --out " + dir + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_GT(nlohmann::json::parse(r.out)["steps"].get<int>(), 0);
}

TEST(CliTrainDgpq, ContinuousTaskIsRejectedInOneLine) {
  const CommandResult r = run_dsrl("train --task dcmotor --agent dgpq --out " + make_temp_dir());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("discrete action set"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1);
}

}  // namespace
}  // namespace dsrl::testing
