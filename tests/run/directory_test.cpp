// A run directory stands alone: its task is the copy saved at training time, notes say when the
// original file has changed, the run evaluates the same after it is moved and the task file is
// deleted, and files edited or written by hand give one-line errors.

#include "dsrl/run/directory.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "dsrl/core/archive.h"
#include "dsrl/core/error.h"
#include "dsrl/run/loaded_run.h"
#include "dsrl/run/train.h"
#include "support/scratch.h"

namespace dsrl::run {
namespace {

namespace fs = std::filesystem;

// A 1-D integrator to be brought into [0.8, 1.2] from [-1, 0] within 10 steps.
std::string integrator_toml(double b) {
  return fmt::format(R"(name = "integrator"
dt = 0.1
deadline = 10
[plant]
type = "linear"
time = "discrete"
A = [[1.0]]
B = [[{}]]
[actions]
low = [-1.0]
high = [1.0]
[initial]
low = [-1.0]
high = [0.0]
[target]
low = [0.8]
high = [1.2]
)",
                     b);
}

RunConfig integrator_config(const std::string& task_file) {
  RunConfig c;
  c.task = task_file;
  c.obs = "plain";
  c.reward = "ds";
  c.hidden = {16, 16};
  c.batch = 32;
  c.steps = 600;
  c.eval_every = 300;
  c.eval_points = 5;
  return c;
}

TrainOptions quiet() {
  TrainOptions o;
  o.progress_line = 0;
  return o;
}

TEST(RunDirectory, TheRunUsesItsOwnCopyOfTheTask) {
  const std::string work = testing::make_temp_dir();
  const std::string task_file = work + "/integrator.toml";
  std::ofstream(task_file) << integrator_toml(0.5);
  const std::string run = work + "/run";
  train(integrator_config(task_file), RunDirectory(run), quiet());
  eval::EvaluationConfig ec;
  ec.points = 200;
  const RunEvaluation before = evaluate_run(run, ec);
  EXPECT_TRUE(before.run.notes.empty());

  // Edit the task file: the run still evaluates on what it was trained on, and says so.
  std::ofstream(task_file, std::ios::trunc) << integrator_toml(0.05);
  const RunEvaluation edited = evaluate_run(run, ec);
  EXPECT_EQ(edited.result.ds_rate, before.result.ds_rate);
  ASSERT_EQ(edited.run.notes.size(), 1u);
  EXPECT_NE(edited.run.notes[0].find("has changed since training"), std::string::npos);
  // --task overrides it, and says so too.
  const RunEvaluation overridden = evaluate_run(run, ec, false, task_file);
  EXPECT_NE(overridden.run.notes[0].find("instead of the run's task"), std::string::npos);

  // Move the run elsewhere and delete the task file: the same rate.
  const std::string moved = testing::make_temp_dir() + "/moved";
  fs::copy(run, moved, fs::copy_options::recursive);
  fs::remove(task_file);
  fs::remove_all(run);
  const RunEvaluation after = evaluate_run(moved, ec);
  EXPECT_EQ(after.result.ds_rate, before.result.ds_rate);
  EXPECT_EQ(after.result.mean_return, before.result.mean_return);
}

TEST(RunDirectory, APolicyOutlivesTheModelThatMadeIt) {
  const std::string work = testing::make_temp_dir();
  const std::string task_file = work + "/integrator.toml";
  std::ofstream(task_file) << integrator_toml(0.5);
  const RunDirectory dir(work + "/run");
  train(integrator_config(task_file), dir, quiet());
  Matrix observations, expected(1, 3), actions(1, 3);  // the integrator has one input
  std::unique_ptr<env::Policy> kept;
  {
    const agent::PolicyModel model = dir.read_policy();
    observations.resize(model.observation_dim, 3);
    observations.setConstant(0.25);
    model.factory()->act(observations, expected);
    kept = model.factory();
  }
  // The model and its factory are gone; the policy still holds the parameters it reads.
  kept->act(observations, actions);
  EXPECT_EQ(actions, expected);
}

TEST(RunDirectory, EditedOrHandWrittenFilesGiveOneLineErrors) {
  const std::string run = testing::make_temp_dir() + "/run";
  RunConfig c;
  c.task = "dcmotor";
  c.hidden = {8, 8};
  c.batch = 16;
  c.steps = 200;
  c.eval_every = 200;
  c.eval_points = 2;
  train(c, RunDirectory(run), quiet());
  const RunDirectory dir(run);
  eval::EvaluationConfig ec;
  ec.points = 3;
  // config.toml edited after training: the policy no longer belongs to it.
  const std::string config = read_text_file(dir.config_path());
  const std::size_t lr = config.find("\nlr = ");
  ASSERT_NE(lr, std::string::npos);
  std::ofstream(dir.config_path(), std::ios::trunc)
      << config.substr(0, lr) << "\nlr = 0.5" << config.substr(config.find('\n', lr + 1));
  EXPECT_THROW(
      {
        try {
          evaluate_run(run, ec);
        } catch (const Error& e) {
          EXPECT_NE(std::string(e.what()).find("another configuration"), std::string::npos);
          throw;
        }
      },
      Error);
  std::ofstream(dir.config_path(), std::ios::trunc) << config << "batchsize = 3\n";
  EXPECT_THROW(evaluate_run(run, ec), InvalidArgument);
  std::ofstream(dir.config_path(), std::ios::trunc) << config;
  // A policy file of another format, or none at all.
  std::ofstream(dir.policy_path(), std::ios::trunc) << "DSRLCKPT-not-a-policy";
  EXPECT_THROW(evaluate_run(run, ec), ParseError);
  fs::remove(dir.policy_path());
  EXPECT_THROW(evaluate_run(run, ec), Error);
  EXPECT_THROW(evaluate_run(testing::make_temp_dir(), ec), Error);
}

TEST(RunDirectory, AnotherDeadlineOnlyWhereTheObservationAllowsIt) {
  const std::string work = testing::make_temp_dir();
  const std::string task_file = work + "/integrator.toml";
  std::ofstream(task_file) << integrator_toml(0.5);
  RunConfig c = integrator_config(task_file);
  train(c, RunDirectory(work + "/plain"), quiet());
  eval::EvaluationConfig ec;
  ec.points = 50;
  EXPECT_EQ(evaluate_run(work + "/plain", ec, false, {}, 20).result.deadline, 20);
  // Time as the fraction left reads the same at any deadline: allowed, and said.
  c.obs = "time";
  train(c, RunDirectory(work + "/time"), quiet());
  const LoadedRun at20 = open_run(work + "/time", {}, 20);
  EXPECT_EQ(at20.config.deadline, 20);
  ASSERT_FALSE(at20.notes.empty());
  EXPECT_NE(at20.notes.back().find("uses T = 20"), std::string::npos) << at20.notes.back();
  EXPECT_EQ(evaluate_run(work + "/time", ec, false, {}, 20).result.deadline, 20);
  // rmdp's input has one entry per step of T: refused, naming the observation.
  c.obs = "rmdp";
  train(c, RunDirectory(work + "/rmdp"), quiet());
  try {
    evaluate_run(work + "/rmdp", ec, false, {}, 20);
    ADD_FAILURE();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("observes 'rmdp'"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(evaluate_run(work + "/rmdp", ec));  // at its own deadline
  EXPECT_THROW(evaluate_run(work + "/plain", ec, false, {}, 0), InvalidArgument);
}

}  // namespace
}  // namespace dsrl::run
