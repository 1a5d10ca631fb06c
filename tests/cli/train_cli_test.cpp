// dsrl train and dsrl bench sac-update end to end: the JSON contract, the run directory, --config,
// --resume (also from the run's own config.toml), and one-line errors for bad input.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli_harness.h"

namespace dsrl::testing {
namespace {

const char* kQuick =
    "train --task pendulum --reward native --obs plain --hidden 16,16 --batch 32 --eval-every 150 "
    "--eval-points 2 --seed 3 --json";

TEST(CliTrain, JsonAndRunDirectory) {
  const std::string dir = make_temp_dir();
  const CommandResult r = run_dsrl(std::string(kQuick) + " --steps 300 --out " + dir + "/run");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* key : {"steps", "wall_s", "steps_per_s", "final_ds_rate", "final_eval_return"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["steps"], 300);
  EXPECT_TRUE(std::filesystem::exists(dir + "/run/policy.dsrl"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/run/config.toml"));
  const std::string csv = read_file(dir + "/run/progress.csv");
  EXPECT_EQ(csv.rfind("step,wall_s,steps_per_s,episodes,ds_rate,eval_return", 0), 0u);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 3);  // header, 150, 300

  // Resume from the run's own config.toml, to more steps.
  const CommandResult more = run_dsrl("train --out " + dir + "/run --resume --steps 450 --json");
  ASSERT_EQ(more.exit_code, 0) << more.err;
  EXPECT_EQ(nlohmann::json::parse(more.out)["steps"], 450);
  const std::string resumed = read_file(dir + "/run/progress.csv");
  EXPECT_EQ(std::count(resumed.begin(), resumed.end(), '\n'), 4);
  std::filesystem::remove_all(dir);
}

TEST(CliTrain, ConfigFileAndCommandLinePrecedence) {
  const std::string dir = make_temp_dir();
  {
    std::ofstream f(dir + "/sac.toml");
    f << "task = \"pendulum\"\nreward = \"native\"\nobs = \"plain\"\nhidden = [16, 16]\n"
         "batch = 32\nsteps = 1000\neval-every = 100\neval-points = 1\n";
  }
  const CommandResult r =
      run_dsrl("train --config " + dir + "/sac.toml --steps 200 --out " + dir + "/run --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["steps"], 200);
  const std::string resolved = read_file(dir + "/run/config.toml");
  EXPECT_NE(resolved.find("batch = 32"), std::string::npos) << resolved;
  EXPECT_NE(resolved.find("steps = 200"), std::string::npos) << resolved;
  {
    std::ofstream f(dir + "/bad.toml");
    f << "task = \"pendulum\"\nbatchsize = 3\n";
  }
  const CommandResult bad = run_dsrl("train --config " + dir + "/bad.toml --out " + dir + "/x");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.err.find("unknown key 'batchsize'"), std::string::npos) << bad.err;
  std::filesystem::remove_all(dir);
}

TEST(CliTrain, BadInputIsOneLineOnStderr) {
  const std::string dir = make_temp_dir();
  for (const std::string& args :
       {"train --task pendulum --reward native --obs plain --out " + dir + " --batch 0",
        "train --task pendulum --reward native --obs plain --out " + dir + " --hidden 64,x",
        "train --task pendulum --reward native --obs plain --out " + dir + " --agent ppo",
        "train --task chain --reward ds --obs time --out " + dir,
        "train --task pendulum --reward native --obs plain --out " + dir + "/none --resume"}) {
    const CommandResult r = run_dsrl(args);
    EXPECT_NE(r.exit_code, 0) << args;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << ": " << r.err;
  }
  std::filesystem::remove_all(dir);
}

TEST(CliBench, SacUpdateJson) {
  const CommandResult r = run_dsrl(
      "bench sac-update --obs 3 --act 1 --hidden 16,16 --batch 32 --seconds 0.2 --threads 1 "
      "--json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_GT(j["updates_per_s"].get<double>(), 0.0);
  EXPECT_GT(j["gflops"].get<double>(), 0.0);
  EXPECT_NE(run_dsrl("bench sac-update --seconds 0").exit_code, 0);
}


// ---- run directories are never clobbered -----------------------------------------------------------

TEST(CliTrain, AFinishedRunIsNotClobbered) {
  const std::string dir = make_temp_dir();
  const std::string run = dir + "/R";
  const CommandResult first = run_dsrl(std::string(kQuick) + " --steps 300 --out " + run);
  ASSERT_EQ(first.exit_code, 0) << first.err;
  const std::string policy = read_file(run + "/policy.dsrl");
  // Shorter, with another reward: refused, nothing written.
  const CommandResult again = run_dsrl(
      "train --task pendulum --reward distance --obs plain --hidden 16,16 --steps 150 --out " + run);
  EXPECT_NE(again.exit_code, 0);
  EXPECT_EQ(std::count(again.err.begin(), again.err.end(), '\n'), 1) << again.err;
  EXPECT_NE(again.err.find("holds a run already"), std::string::npos) << again.err;
  EXPECT_NE(again.err.find("--resume"), std::string::npos) << again.err;
  EXPECT_NE(again.err.find("--overwrite"), std::string::npos) << again.err;
  EXPECT_EQ(read_file(run + "/policy.dsrl"), policy);

  const CommandResult both = run_dsrl("train --out " + run + " --resume --overwrite");
  EXPECT_NE(both.exit_code, 0);
  EXPECT_EQ(std::count(both.err.begin(), both.err.end(), '\n'), 1) << both.err;

  const CommandResult replaced = run_dsrl(
      "train --task pendulum --reward distance --obs plain --hidden 16,16 --batch 32 --steps 150 "
      "--eval-every 150 --eval-points 2 --json --overwrite --out " + run);
  ASSERT_EQ(replaced.exit_code, 0) << replaced.err;
  EXPECT_NE(read_file(run + "/config.toml").find("reward = \"distance\""), std::string::npos);
  EXPECT_EQ(nlohmann::json::parse(replaced.out)["steps"], 150);
  std::size_t entries = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++entries;
  EXPECT_EQ(entries, 1u);  // R alone: the sibling the new run was built in is gone
  std::filesystem::remove_all(dir);
}

TEST(CliTrain, ASecondTrainIntoTheSameDirectoryIsRefusedWithTheFirstOnesPid) {
  const std::string dir = make_temp_dir();
  const std::string run = dir + "/R";
  const std::string train =
      "train --task dcmotor --hidden 16,16 --batch 32 --steps 300000 --eval-every 100000 "
      "--eval-points 2 --out " + run;
  // The first in the background; the second once the first holds the lock (it has written its
  // pid into it). run_dsrl captures only the last command, so each writes to its own files.
  const CommandResult r = run_dsrl(
      train + " >/dev/null 2>&1 & first=$!; echo $first > " + dir + "/pid; "
      "for i in $(seq 400); do [ -s " + run + "/dsrl.lock ] && break; sleep 0.05; done; "
      "\"$DSRL_BINARY\" " + train + " 2> " + dir + "/err; rc=$?; kill -9 $first; "
      "wait $first 2>/dev/null; exit $rc");
  EXPECT_NE(r.exit_code, 0);
  std::string pid = read_file(dir + "/pid");
  pid.erase(pid.find_last_not_of('\n') + 1);
  ASSERT_FALSE(pid.empty());
  const std::string err = read_file(dir + "/err");
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_NE(err.find("in use by process " + pid), std::string::npos) << err;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace dsrl::testing
