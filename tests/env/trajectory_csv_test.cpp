// Trajectory CSV files: what is written reads back exactly (task included, whatever its sets), and
// files that are not such files give one line naming the file and the line.

#include "dsrl/env/trajectory_csv.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "dsrl/core/error.h"
#include "dsrl/task/toml.h"
#include "support/planar_task.h"
#include "support/scratch.h"

namespace dsrl::env {
namespace {

// A 2-D task whose sets take every form: a union target (ball or half-space), an unbounded
// unsafe box, limits.
task::Task planar_task() {
  return task::task_from_toml(testing::planar_task_head(4) + R"([[target]]
center = [3, 0]
radius = 0.5
[[target]]
a = [1, 1]
b = -2
[[unsafe]]
low = [1.5, -inf]
high = [inf, -1]
[limits]
low = [-10, -10]
high = [10, 10]
)");
}

Trajectory example() {
  Trajectory t;
  t.states = {make_vector({0.1, 0.2}), make_vector({1.1, -0.8}), make_vector({2.1, -1.8}),
              make_vector({std::numeric_limits<double>::quiet_NaN(), 1.0 / 3.0})};
  t.actions = {make_vector({1, -1}), make_vector({1, -1}), make_vector({0.25, 1e-17})};
  t.rewards = {0.5, -0.125};
  t.marks = {StateMarks{}, StateMarks{}, StateMarks{false, true, false}, StateMarks{false, false, true}};
  return t;
}

std::string write_file(const std::string& name, const std::string& text) {
  const std::string path = testing::make_temp_dir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

TEST(TrajectoryCsv, ReadsBackWhatWasWrittenWithTheTask) {
  const task::Task task = planar_task();
  const std::vector<Trajectory> trajectories = {example(), example()};
  const std::vector<int> labels = {7, 12};
  std::ostringstream text;
  write_trajectories_csv(text, task, trajectories, labels, "two examples");
  EXPECT_EQ(text.str().rfind("# two examples\n# task (TOML):\n#   name = \"planar\"\n", 0), 0u) << text.str();
  EXPECT_NE(text.str().find("\ntrajectory,step,x1,x2,u1,u2,reward,in_target,in_unsafe,outside_limits\n"
                            "7,0,0.1,0.2,1,-1,,0,0,0\n7,1,1.1,-0.8,1,-1,0.5,0,0,0\n"),
            std::string::npos)
      << text.str();
  EXPECT_NE(text.str().find("\n7,3,nan,0.3333333333333333,,,,0,0,1\n12,0,"), std::string::npos) << text.str();
  const std::string path = write_file("t.csv", text.str());
  const TrajectoryFile file = read_trajectories_csv(path);
  EXPECT_EQ(task::task_to_toml(file.task), task::task_to_toml(task));
  EXPECT_EQ(file.labels, labels);
  ASSERT_EQ(file.trajectories.size(), 2u);
  const Trajectory& back = file.trajectories[1];
  const Trajectory original = example();
  ASSERT_EQ(back.states.size(), original.states.size());
  for (std::size_t k = 0; k + 1 < back.states.size(); ++k) EXPECT_EQ(back.states[k], original.states[k]) << k;
  EXPECT_TRUE(std::isnan(back.states[3][0]));
  EXPECT_EQ(back.states[3][1], 1.0 / 3.0);
  EXPECT_EQ(back.actions, original.actions);
  EXPECT_EQ(back.rewards, original.rewards);
  for (std::size_t k = 0; k < back.marks.size(); ++k) {
    EXPECT_EQ(back.marks[k].in_target, original.marks[k].in_target) << k;
    EXPECT_EQ(back.marks[k].in_unsafe, original.marks[k].in_unsafe) << k;
    EXPECT_EQ(back.marks[k].outside_limits, original.marks[k].outside_limits) << k;
  }
}

TEST(TrajectoryCsv, AShieldsInterventionsGetAColumnAndReadBack) {
  const task::Task task = planar_task();
  Trajectory shielded = example();
  shielded.intervened = {false, true, true};
  // A trajectory without a shield beside one with: its flags are written as 0.
  const std::vector<Trajectory> trajectories = {shielded, example()};
  const std::vector<int> labels = {0, 1};
  std::ostringstream text;
  write_trajectories_csv(text, task, trajectories, labels);
  EXPECT_NE(text.str().find("outside_limits,intervened\n0,0,0.1,0.2,1,-1,,0,0,0,0\n0,1,1.1,-0.8,1,-1,0.5,0,0,0,1\n"),
            std::string::npos)
      << text.str();
  EXPECT_NE(text.str().find("\n0,3,nan,0.3333333333333333,,,,0,0,1,\n1,0,"), std::string::npos) << text.str();
  const TrajectoryFile file = read_trajectories_csv(write_file("s.csv", text.str()));
  ASSERT_EQ(file.trajectories.size(), 2u);
  EXPECT_EQ(file.trajectories[0].intervened, shielded.intervened);
  EXPECT_EQ(file.trajectories[1].intervened, (std::vector<bool>{false, false, false}));
  Trajectory wrong = example();
  wrong.intervened = {true};
  std::ostringstream out;
  const std::vector<int> one = {0};
  EXPECT_THROW(write_trajectories_csv(out, task, std::span<const Trajectory>(&wrong, 1), one), InvalidArgument);
}

TEST(TrajectoryCsv, RefusesTrajectoriesThatDoNotFitTheTask) {
  const task::Task task = planar_task();
  std::ostringstream out;
  Trajectory wrong = example();
  wrong.states[1] = make_vector({1.0});
  const std::vector<int> one = {0};
  EXPECT_THROW(write_trajectories_csv(out, task, std::span<const Trajectory>(&wrong, 1), one), InvalidArgument);
  Trajectory extra_reward = example();
  extra_reward.rewards = {1, 2, 3, 4};
  EXPECT_THROW(write_trajectories_csv(out, task, std::span<const Trajectory>(&extra_reward, 1), one),
               InvalidArgument);
  EXPECT_THROW(write_trajectories_csv(out, task, {}, {}), InvalidArgument);
}

struct BadFile {
  std::string text;
  std::string message;  // after "path"
};

TEST(TrajectoryCsv, BadFilesGiveOneLineNamingTheFileAndLine) {
  const task::Task task = planar_task();
  std::ostringstream good;
  const Trajectory t = example();
  const std::vector<int> one = {0};
  write_trajectories_csv(good, task, std::span<const Trajectory>(&t, 1), one);
  const std::string text = good.str();
  const std::size_t header = text.find("trajectory,step");
  const int header_line = static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(header), '\n')) + 1;
  const std::string head = text.substr(0, header);
  const std::string columns = "trajectory,step,x1,x2,u1,u2,reward,in_target,in_unsafe,outside_limits\n";
  const std::vector<BadFile> cases = {
      {"index,x0_1\n0,1\n", ": not a dsrl trajectories file (no '# task (TOML):' block; dsrl "
                            "eval/rollout/simulate --trajectories write one)"},
      {head + "step,x1\n", fmt::format(":{}: expected the header '{}'", header_line,
                                       columns.substr(0, columns.size() - 1))},
      {head + columns + "0,0,1,2,1,1,,0,0,0\n0,2,1,2,,,,0,0,0\n",
       fmt::format(":{}: step 2 of trajectory 0 is out of order", header_line + 2)},
      {head + columns + "0,0,1,x,1,1,,0,0,0\n", fmt::format(":{}: field 4 is not a number: 'x'", header_line + 1)},
      {head + columns + "0,0,1,2,1,1,,0,2,0\n", fmt::format(":{}: field 9 must be 0 or 1 (got '2')", header_line + 1)},
      {head + columns + "0,0,1,2,1,1,,0,0\n", fmt::format(":{}: 9 fields, expected 10", header_line + 1)},
      {head + columns + "0,0,1,2,1,1,,0,0,0\n", fmt::format(":{}: trajectory 0 ends with an input", header_line + 1)},
      {head + columns, ": no trajectories"},
  };
  for (const BadFile& bad : cases) {
    const std::string path = write_file("bad.csv", bad.text);
    try {
      read_trajectories_csv(path);
      ADD_FAILURE() << "no error for " << bad.text;
    } catch (const ParseError& e) {
      EXPECT_EQ(std::string(e.what()), path + bad.message);
    }
  }
  try {
    read_trajectories_csv("/nonexistent/t.csv");
    ADD_FAILURE();
  } catch (const ParseError& e) {
    EXPECT_EQ(std::string(e.what()), "trajectories file '/nonexistent/t.csv' does not exist");
  }
}

}  // namespace
}  // namespace dsrl::env
