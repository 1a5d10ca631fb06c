// dsrl compare: Table I's comparison on a user's task file, end to end at the tiny budget.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>

#include "cli/cli_harness.h"

namespace dsrl::testing {
namespace {

const std::string kExamples = std::string(DSRL_SOURCE_DIR) + "/docs/examples/";

TEST(CompareCli, EveryExampleTaskFileLoadsAndSimulates) {
  // The task files docs/ points users to must stay valid as the format evolves.
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kExamples)) {
    if (entry.path().extension() != ".toml") continue;
    ++files;
    const std::string path = entry.path().string();
    const CommandResult show = run_dsrl("task show " + path);
    EXPECT_EQ(show.exit_code, 0) << path << ": " << show.err;
    const CommandResult rollout = run_dsrl("rollout --task " + path + " --episodes 2 --seed 1 --json");
    EXPECT_EQ(rollout.exit_code, 0) << path << ": " << rollout.err;
  }
  EXPECT_GE(files, 4);
}

TEST(CompareCli, UserTaskFileRewardsByDeadlines) {
  const std::string dir = make_temp_dir() + "/cmp";
  const std::string task = kExamples + "double-integrator.toml";
  const CommandResult r =
      run_dsrl("compare --task " + task + " --deadlines 15,25 " +
               "--rewards ds,distance --budget tiny --seeds 1 --steps 200 --no-plot --out " + dir +
               " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j.at("rows").size(), 4u);  // 2 deadlines x 2 rewards x 1 seed
  std::set<std::pair<int, std::string>> cells;
  for (const auto& row : j.at("rows")) {
    EXPECT_EQ(row.at("task"), task);
    EXPECT_EQ(row.at("obs"), row.at("reward") == "ds" ? "rmdp-compact" : "plain");  // train's default for ds
    const double ds = row.at("ds_rate");
    EXPECT_GE(ds, 0.0);
    EXPECT_LE(ds, 1.0);
    cells.insert({row.at("deadline").get<int>(), row.at("reward").get<std::string>()});
  }
  const std::set<std::pair<int, std::string>> expected = {
      {15, "ds"}, {15, "distance"}, {25, "ds"}, {25, "distance"}};
  EXPECT_EQ(cells, expected);
  ASSERT_EQ(j.at("optimal").size(), 2u);  // one P* bracket per deadline
  // It says what it uses: the tiny budget evaluates runs on 100 states and caps P* at 50 (linear).
  // compare trains as dsrl train does, guided where witnesses are found.
  EXPECT_EQ(j.at("setup"), "ds on rmdp-compact, distance on plain; train's default observation is "
                           "rmdp-compact; guided by witnesses where found (auto); each run "
                           "evaluated on 100 states (seed 20240); P* bracketed on the first 50 of "
                           "them (the tiny budget's cap for this plant)");
  for (const auto& star : j.at("optimal")) EXPECT_EQ(star.at("points"), 50);
  for (const char* file : {"compare.md", "compare.csv", "compare.json"})
    EXPECT_TRUE(std::filesystem::exists(dir + "/" + file)) << file;
  const std::string md = read_file(dir + "/compare.md");
  EXPECT_NE(md.find("double-integrator"), std::string::npos) << md;
  EXPECT_EQ(md.find("paper"), std::string::npos) << "no paper column for a user's task\n" << md;
}

TEST(CompareCli, BadInputsPrintOneLine) {
  const std::string dir = make_temp_dir() + "/bad";
  for (const std::string& args :
       {"compare --task dcmotor --deadlines 0 --out " + dir,
        "compare --task dcmotor --rewards ds,nonsense --out " + dir,
        "compare --task " + kExamples + "no-such-task.toml --out " + dir,
        "compare --task dcmotor --guide oracle --out " + dir}) {
    const CommandResult r = run_dsrl(args);
    EXPECT_NE(r.exit_code, 0) << args;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << "\n" << r.err;
  }
}

TEST(CompareCli, AnOutputDirectoryOfOtherFilesIsRefusedUnlessOverwritten) {
  const std::string dir = make_temp_dir() + "/out";
  const CommandResult train = run_dsrl(
      "train --task dcmotor --hidden 8,8 --steps 200 --eval-every 200 --eval-points 2 --out " + dir);
  ASSERT_EQ(train.exit_code, 0) << train.err;
  const std::string plan = "compare --task dcmotor --rewards ds --seeds 1 --plan-only --out " + dir;
  const CommandResult refused = run_dsrl(plan);
  EXPECT_NE(refused.exit_code, 0);
  EXPECT_EQ(std::count(refused.err.begin(), refused.err.end(), '\n'), 1) << refused.err;
  EXPECT_NE(refused.err.find("--overwrite"), std::string::npos) << refused.err;
  EXPECT_TRUE(std::filesystem::exists(dir + "/policy.dsrl"));
  const std::string grid = make_temp_dir() + "/grid.toml";
  std::ofstream(grid) << "task = \"dcmotor\"\nsteps = 200\nseed = [0, 1]\n";
  const CommandResult grid_plan = run_dsrl("sweep plan " + grid + " --out " + dir);
  EXPECT_NE(grid_plan.exit_code, 0);
  EXPECT_NE(grid_plan.err.find("no sweep"), std::string::npos) << grid_plan.err;

  const CommandResult replaced = run_dsrl(plan + " --overwrite");
  ASSERT_EQ(replaced.exit_code, 0) << replaced.err;
  EXPECT_FALSE(std::filesystem::exists(dir + "/policy.dsrl"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/manifest.jsonl"));
  // An earlier comparison is reused, not refused.
  const CommandResult again = run_dsrl(plan);
  EXPECT_EQ(again.exit_code, 0) << again.err;
}

}  // namespace
}  // namespace dsrl::testing
