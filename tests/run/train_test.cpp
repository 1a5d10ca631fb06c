// Training runs in run directories: the files, determinism, exact resumes (also after the process
// was killed with SIGKILL in the middle of an episode), sparse checkpoints, foreign and corrupt
// checkpoints, and a DGPQ run evaluated like a SAC run.

#include "dsrl/run/train.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "dsrl/core/archive.h"
#include "dsrl/core/error.h"
#include "dsrl/core/output_directory.h"
#include "dsrl/run/loaded_run.h"
#include "dsrl/run/progress.h"
#include "dsrl/task/registry.h"
#include "support/scratch.h"

namespace dsrl::run {
namespace {

RunConfig pendulum_config() {
  RunConfig c;
  c.task = "pendulum";
  c.reward = "native";
  c.obs = "plain";
  c.hidden = {32, 32};
  c.batch = 64;
  c.steps = 400;
  c.eval_every = 200;
  c.eval_points = 3;
  c.checkpoint_every = 0;  // a checkpoint at every evaluation
  c.seed = 5;
  c.guide = "none";  // the run directory of the learner alone (guided runs: guided_config)
  return c;
}

RunConfig chain_config() {
  RunConfig c;
  c.task = "chain:4";
  c.agent = "dgpq";
  c.reward = "ds-pac";
  c.obs = "rmdp-compact";
  c.episodes = 30;
  c.eval_every = 3;
  c.eval_points = 2;
  c.checkpoint_every = 0;
  c.seed = 3;
  c.epsilon1 = 0.1;
  c.lipschitz = 5.0;
  c.bandwidth = 0.1;
  return c;
}

TrainOptions quiet() {
  TrainOptions o;
  o.progress_line = 0;
  return o;
}

// The progress log without its timing columns.
std::string without_timing(const std::string& path) {
  const ProgressTable t = read_progress(path);
  std::ostringstream out;
  for (const auto& row : t.rows) {
    for (std::size_t i = 0; i < row.size(); ++i)
      if (!is_timing_column(t.columns[i])) out << row[i] << ',';
    out << '\n';
  }
  return out.str();
}

class StopAt : public agent::Callback {
 public:
  explicit StopAt(std::int64_t steps) : steps_(steps) {}
  bool on_step(agent::Learner& l) override { return l.counters().steps < steps_; }

 private:
  std::int64_t steps_;
};

// Kills this process with SIGKILL after `steps` environment steps.
class KillAt : public agent::Callback {
 public:
  explicit KillAt(std::int64_t steps) : steps_(steps) {}
  bool on_step(agent::Learner& l) override {
    if (l.counters().steps >= steps_) std::raise(SIGKILL);
    return true;
  }

 private:
  std::int64_t steps_;
};

// Trains in a child process that is killed with SIGKILL at `kill_step`.
void train_and_kill(const RunConfig& config, const RunDirectory& dir, std::int64_t kill_step) {
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    KillAt kill(kill_step);
    TrainOptions o = quiet();
    o.callback = &kill;
    train(config, dir, o);
    _exit(0);  // not reached when the kill step comes before the end
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "the run was not killed";
}

TEST(Train, WritesTheRunDirectory) {
  const RunDirectory dir(testing::make_temp_dir() + "/run");
  const TrainSummary s = train(pendulum_config(), dir, quiet());
  EXPECT_EQ(s.steps, 400);
  EXPECT_EQ(s.episodes, 2);
  EXPECT_EQ(s.checkpoints, 2);  // checkpoint-every 0: at every row
  for (const std::string& f : {dir.config_path(), dir.task_path(), dir.progress_path(),
                               dir.checkpoint_path(), dir.policy_path()})
    EXPECT_TRUE(std::filesystem::exists(f)) << f;
  const ProgressTable t = read_progress(dir.progress_path());
  std::vector<std::string> expected = common_progress_columns();
  for (const char* m : {"train_return", "critic_loss", "actor_loss", "ent_coef", "ent_coef_loss", "updates"})
    expected.emplace_back(m);
  EXPECT_EQ(t.columns, expected);
  EXPECT_EQ(t.column("step"), (std::vector<double>{200, 400}));
  const RunConfig stored = dir.read_config();
  EXPECT_EQ(stored.deadline, 200);
  EXPECT_EQ(stored.gamma, 0.99);
  EXPECT_EQ(dir.read_policy_header().steps, 400);
}

TEST(Train, SameSeedSameRunWithAnyThreadCount) {
  const RunDirectory a(testing::make_temp_dir()), b(testing::make_temp_dir());
  train(pendulum_config(), a, quiet());
  RunConfig two = pendulum_config();
  two.threads = 2;
  train(two, b, quiet());
  EXPECT_EQ(without_timing(a.progress_path()), without_timing(b.progress_path()));
  EXPECT_EQ(read_text_file(a.policy_path()), read_text_file(b.policy_path()));
}

TEST(Train, SacResumedAfterSigkillEndsLikeTheUninterruptedRun) {
  RunConfig c = pendulum_config();
  c.steps = 700;
  c.eval_every = 100;
  c.checkpoint_every = 250;  // checkpoints at 300 and 600
  const RunDirectory full(testing::make_temp_dir()), part(testing::make_temp_dir());
  train(c, full, quiet());
  train_and_kill(c, part, 550);  // after the checkpoint at 300, in the middle of an episode
  EXPECT_EQ(read_progress(part.progress_path()).rows.size(), 5u);  // rows up to 500 were written
  TrainOptions resume = quiet();
  resume.resume = true;
  const TrainSummary s = train(c, part, resume);
  EXPECT_EQ(s.steps, 700);
  EXPECT_EQ(without_timing(full.progress_path()), without_timing(part.progress_path()));
  EXPECT_EQ(read_text_file(full.policy_path()), read_text_file(part.policy_path()));
}

TEST(Train, DgpqResumedAfterSigkillEndsLikeTheUninterruptedRun) {
  const RunConfig c = chain_config();
  const RunDirectory full(testing::make_temp_dir()), part(testing::make_temp_dir());
  const TrainSummary uninterrupted = train(c, full, quiet());
  EXPECT_EQ(uninterrupted.unit, "episode");
  EXPECT_EQ(uninterrupted.episodes, 30);
  train_and_kill(c, part, 100);  // chain:4 episodes last at most 6 steps: episode 17 or so
  TrainOptions resume = quiet();
  resume.resume = true;
  const TrainSummary s = train(c, part, resume);
  EXPECT_EQ(s.episodes, 30);
  EXPECT_EQ(s.steps, uninterrupted.steps);
  EXPECT_EQ(without_timing(full.progress_path()), without_timing(part.progress_path()));
  EXPECT_EQ(read_text_file(full.policy_path()), read_text_file(part.policy_path()));
  EXPECT_DOUBLE_EQ(s.final_ds_rate, 1.0);
}

TEST(Train, ResumeToALargerBudget) {
  RunConfig c = pendulum_config();
  const RunDirectory full(testing::make_temp_dir()), part(testing::make_temp_dir());
  c.steps = 600;
  c.buffer_size = 600;  // the buffer is sized by the budget: keep it the same for both runs
  train(c, full, quiet());
  c.steps = 400;
  train(c, part, quiet());
  c.steps = 600;
  TrainOptions resume = quiet();
  resume.resume = true;
  train(c, part, resume);
  EXPECT_EQ(without_timing(full.progress_path()), without_timing(part.progress_path()));
  EXPECT_EQ(part.read_policy_header().steps, 600);
}

TEST(Train, StoppedByACallbackKeepsTheLastCheckpoint) {
  RunConfig c = pendulum_config();
  c.eval_every = 100;
  const RunDirectory dir(testing::make_temp_dir());
  StopAt stop(250);
  TrainOptions o = quiet();
  o.callback = &stop;
  const TrainSummary s = train(c, dir, o);
  EXPECT_TRUE(s.stopped);
  EXPECT_EQ(s.steps, 250);
  EXPECT_EQ(dir.read_policy_header().steps, 200);
}

TEST(Train, RefusesForeignAndCorruptCheckpoints) {
  const RunDirectory dir(testing::make_temp_dir());
  RunConfig c = pendulum_config();
  c.steps = 200;
  train(c, dir, quiet());
  TrainOptions resume = quiet();
  resume.resume = true;
  RunConfig other = c;
  other.steps = 400;
  other.seed = 6;
  try {
    train(other, dir, resume);
    ADD_FAILURE() << "a checkpoint of another seed was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("belongs to another run"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("seed: 5 vs 6"), std::string::npos) << e.what();
  }
  {
    std::fstream f(dir.checkpoint_path(), std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(300);
    f.put('\x7f');
  }
  other.seed = 5;
  try {
    train(other, dir, resume);
    ADD_FAILURE() << "a corrupt checkpoint was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("corrupt"), std::string::npos) << e.what();
  }
  std::filesystem::remove(dir.checkpoint_path());
  EXPECT_THROW(train(other, dir, resume), Error);
}

TEST(Train, RejectsALearnerThatDoesNotFitTheTask) {
  RunConfig c = pendulum_config();
  c.agent = "dgpq";
  EXPECT_THROW(train(c, RunDirectory(testing::make_temp_dir()), quiet()), InvalidArgument);
  RunConfig d = chain_config();
  d.agent = "sac";
  EXPECT_THROW(train(d, RunDirectory(testing::make_temp_dir()), quiet()), InvalidArgument);
}

TEST(EvaluateRun, DgpqRunsAreEvaluatedLikeSacRuns) {
  const std::string dir = testing::make_temp_dir();
  train(chain_config(), RunDirectory(dir), quiet());
  eval::EvaluationConfig ec;
  ec.points = 5;
  const RunEvaluation e = evaluate_run(dir, ec);
  EXPECT_EQ(e.run.policy.algorithm, "dgpq");
  EXPECT_DOUBLE_EQ(e.result.ds_rate, 1.0);  // the chain has one initial state, which it learned
  EXPECT_EQ(e.record["agent"], "dgpq");
  EXPECT_EQ(RunDirectory(dir).read_eval()["ds_rate"], 1.0);
}


// ---- the run directory as one writer's, never clobbered ------------------------------------------

// Blocks in training (after the first step) until killed, having said so on a pipe.
class Hold : public agent::Callback {
 public:
  explicit Hold(int fd) : fd_(fd) {}
  bool on_step(agent::Learner& /*learner*/) override {
    const char c = 'y';
    [[maybe_unused]] const ssize_t n = write(fd_, &c, 1);
    while (true) pause();
  }

 private:
  int fd_;
};

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// Directories beside `dir` other than `dir` itself.
std::vector<std::string> siblings(const std::string& dir) {
  std::vector<std::string> out;
  const std::filesystem::path p(dir);
  for (const auto& e : std::filesystem::directory_iterator(p.parent_path()))
    if (e.path().filename() != p.filename()) out.push_back(e.path().filename().string());
  return out;
}

TEST(Train, AFinishedRunIsRefusedUnlessResumedOrOverwritten) {
  const RunDirectory dir(testing::make_temp_dir() + "/run");
  RunConfig c = pendulum_config();
  c.steps = 200;
  train(c, dir, quiet());
  const std::string policy = read_text_file(dir.policy_path());
  RunConfig other = c;
  other.seed = 6;
  other.reward = "distance";
  const std::string refused = error_of([&] { train(other, dir, quiet()); });
  EXPECT_NE(refused.find("holds a run already"), std::string::npos) << refused;
  EXPECT_NE(refused.find("--resume"), std::string::npos) << refused;
  EXPECT_NE(refused.find("--overwrite"), std::string::npos) << refused;
  EXPECT_EQ(read_text_file(dir.policy_path()), policy);
  EXPECT_EQ(dir.read_config().seed, 5u);

  TrainOptions both = quiet();
  both.resume = both.overwrite = true;
  EXPECT_THROW(train(c, dir, both), InvalidArgument);

  TrainOptions overwrite = quiet();
  overwrite.overwrite = true;
  train(other, dir, overwrite);
  EXPECT_EQ(dir.read_config().seed, 6u);
  EXPECT_EQ(dir.read_config().reward, "distance");
  EXPECT_EQ(dir.read_policy_header().config_hash, result_hash(dir.read_config()));
  EXPECT_EQ(read_progress(dir.progress_path()).rows.size(), 1u);  // eval-every 200
  EXPECT_TRUE(siblings(dir.path()).empty());
  // Overwriting where there is no run is a plain train.
  const RunDirectory fresh(testing::make_temp_dir() + "/fresh");
  train(c, fresh, overwrite);
  EXPECT_EQ(read_text_file(fresh.policy_path()), policy);
}

TEST(Train, ASecondWriterIsRefusedNamingTheFirstOnesPid) {
  const RunDirectory dir(testing::make_temp_dir() + "/run");
  RunConfig c = pendulum_config();
  c.steps = 200;
  int ready[2];
  ASSERT_EQ(pipe(ready), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    Hold hold(ready[1]);
    TrainOptions o = quiet();
    o.callback = &hold;
    train(c, dir, o);
    _exit(0);
  }
  char byte = 0;
  ASSERT_EQ(read(ready[0], &byte, 1), 1);
  const std::string pid = "process " + std::to_string(child);
  for (int mode = 0; mode < 3; ++mode) {
    TrainOptions o = quiet();
    o.resume = mode == 1;
    o.overwrite = mode == 2;
    const std::string refused = error_of([&] { train(c, dir, o); });
    EXPECT_NE(refused.find(pid), std::string::npos) << mode << ": " << refused;
  }
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  close(ready[0]);
  close(ready[1]);
  // The kernel released the lock of the killed writer: the run (without a checkpoint) can be
  // replaced at once.
  TrainOptions overwrite = quiet();
  overwrite.overwrite = true;
  EXPECT_EQ(train(c, dir, overwrite).steps, 200);
}

TEST(Train, AnOverwriteKilledAnywhereLeavesTheOldRunOrTheNewOne) {
  const std::string root = testing::make_temp_dir();
  RunConfig old_config = pendulum_config();
  old_config.steps = 200;
  old_config.eval_every = 100;
  const RunDirectory original(root + "/original");
  train(old_config, original, quiet());
  const std::string old_hash = result_hash(original.read_config());
  const std::string old_policy = read_text_file(original.policy_path());
  RunConfig new_config = old_config;
  new_config.seed = 9;
  new_config.steps = 300;

  int old_seen = 0, new_seen = 0;
  // Kills by the clock (before, during or after the swap) and at steps (while the new run trains).
  const std::vector<int> delays_us = {0, 500, 2000, 5000, 10000, 20000, 50000, 100000, 200000};
  const std::vector<std::int64_t> kill_steps = {1, 150, 250};
  for (std::size_t trial = 0; trial < delays_us.size() + kill_steps.size(); ++trial) {
    const std::string path = fmt::format("{}/trial-{}/run", root, trial);
    std::filesystem::create_directories(std::filesystem::path(path).parent_path());
    std::filesystem::copy(original.path(), path, std::filesystem::copy_options::recursive);
    const RunDirectory dir(path);
    const bool by_step = trial >= delays_us.size();
    const pid_t child = fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      KillAt kill(by_step ? kill_steps[trial - delays_us.size()] : 1 << 30);
      TrainOptions o = quiet();
      o.overwrite = true;
      o.callback = &kill;
      train(new_config, dir, o);
      _exit(0);
    }
    if (!by_step) {
      usleep(static_cast<useconds_t>(delays_us[trial]));
      kill(child, SIGKILL);
    }
    int status = 0;
    ASSERT_EQ(waitpid(child, &status, 0), child);
    ASSERT_TRUE(std::filesystem::is_directory(path)) << trial;
    const RunConfig found = dir.read_config();
    if (found.seed == old_config.seed) {
      ++old_seen;
      EXPECT_EQ(result_hash(found), old_hash) << trial;
      EXPECT_EQ(read_text_file(dir.policy_path()), old_policy) << trial;
      EXPECT_EQ(read_progress(dir.progress_path()).rows.size(), 2u) << trial;
      EXPECT_TRUE(dir.has_checkpoint()) << trial;
    } else {
      ++new_seen;
      ASSERT_EQ(found.seed, new_config.seed) << trial;
      EXPECT_EQ(read_text_file(dir.task_path()), read_text_file(original.task_path())) << trial;
      const ProgressTable progress = read_progress(dir.progress_path());
      if (dir.has_policy()) {
        EXPECT_EQ(dir.read_policy_header().config_hash, result_hash(found)) << trial;
        // The policy is written just after its progress row: one of the rows is its own.
        const std::vector<double> steps = progress.column("step");
        EXPECT_NE(std::find(steps.begin(), steps.end(),
                            static_cast<double>(dir.read_policy_header().steps)),
                  steps.end())
            << trial;
      } else {
        EXPECT_LE(progress.rows.size(), 1u) << trial;  // killed before its first checkpoint
      }
    }
    // What may be left beside it is the sibling of the killed process, no other directory.
    for (const std::string& name : siblings(path))
      EXPECT_EQ(name, fmt::format("run.dsrl-replace-{}", child)) << trial;
    EXPECT_FALSE(FileLock::is_held(dir.lock_path())) << trial;
  }
  RecordProperty("old_seen", old_seen);
  RecordProperty("new_seen", new_seen);
  EXPECT_EQ(old_seen + new_seen, static_cast<int>(delays_us.size() + kill_steps.size()));
  EXPECT_GE(new_seen, static_cast<int>(kill_steps.size()));  // the kills at steps come after the swap
}

TEST(Train, ReadersSeeWholeFilesWhileARunWrites) {
  const RunDirectory dir(testing::make_temp_dir() + "/run");
  RunConfig c = pendulum_config();
  c.steps = 100;
  c.eval_every = 20;
  c.eval_points = 1;
  c.buffer_size = 100;  // the buffer is sized by the budget: keep it across the resume
  train(c, dir, quiet());
  c.steps = 1500;
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    TrainOptions o = quiet();
    o.resume = true;
    train(c, dir, o);
    _exit(0);
  }
  int reads = 0, failures = 0;
  std::string first_failure;
  int status = 0;
  while (waitpid(child, &status, WNOHANG) == 0) {
    try {
      const agent::PolicyModel model = dir.read_policy();
      const ProgressTable progress = read_progress(dir.progress_path());
      EXPECT_FALSE(progress.rows.empty());
      ++reads;
    } catch (const Error& e) {
      if (failures++ == 0) first_failure = e.what();
    }
    usleep(1000);
  }
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  EXPECT_EQ(failures, 0) << first_failure;
  EXPECT_GT(reads, 0);
  EXPECT_EQ(read_progress(dir.progress_path()).rows.size(), 75u);
}

// A guided run on the DC motor (a linear plant: its witnesses are QP-seeded and cheap).
RunConfig guided_config() {
  RunConfig c;
  c.task = "dcmotor";
  c.guide = "witnesses";
  c.guide_points = 8;
  c.hidden = {16, 16};
  c.batch = 32;
  c.steps = 700;
  c.learning_starts = 50;
  c.eval_every = 100;
  c.eval_points = 3;
  c.checkpoint_every = 250;
  c.seed = 4;
  return c;
}

TEST(Train, GuidedRunIsDeterministicAndResumedAfterSigkillEndsLikeTheUninterruptedRun) {
  const RunConfig c = guided_config();
  const RunDirectory full(testing::make_temp_dir()), two(testing::make_temp_dir()),
      part(testing::make_temp_dir());
  const TrainSummary s = train(c, full, quiet());
  EXPECT_EQ(s.guide_points, 8);
  EXPECT_GE(s.wall_s, s.guide_s);
  const ProgressTable t = read_progress(full.progress_path());
  EXPECT_GT(t.column("demo_transitions").back(), 0.0);
  // Derived from the witnesses (between SB3's -1 and -2 for one input), the same on every row.
  const std::vector<double> target = t.column("target_entropy");
  EXPECT_GE(target.front(), -2.0);
  EXPECT_LE(target.front(), -1.0);
  EXPECT_EQ(std::count(target.begin(), target.end(), target.front()),
            static_cast<std::ptrdiff_t>(target.size()));
  EXPECT_FALSE(full.read_config().target_entropy.has_value());
  RunConfig threads = c;
  threads.threads = 2;
  train(threads, two, quiet());
  EXPECT_EQ(without_timing(full.progress_path()), without_timing(two.progress_path()));
  EXPECT_EQ(read_text_file(full.policy_path()), read_text_file(two.policy_path()));
  train_and_kill(c, part, 550);
  TrainOptions resume = quiet();
  resume.resume = true;
  train(c, part, resume);
  EXPECT_EQ(without_timing(full.progress_path()), without_timing(part.progress_path()));
  EXPECT_EQ(read_text_file(full.policy_path()), read_text_file(part.policy_path()));
}

TEST(Train, GuidedRunRefusesATaskWithoutWitnessesAndAZeroBudget) {
  RunConfig c = guided_config();
  c.deadline = 1;  // the DC motor reaches nothing in one step
  try {
    train(c, RunDirectory(testing::make_temp_dir()), quiet());
    ADD_FAILURE() << "no error";
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("found no witness"), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
  for (const char* field : {"guide-points", "guide-starts", "guide-iterations"}) {
    RunConfig zero = guided_config();
    set_field(zero, field, "0");
    EXPECT_THROW(zero.validate(), InvalidArgument) << field;
  }
  RunConfig unknown = guided_config();
  unknown.guide = "oracle";
  EXPECT_THROW(unknown.validate(), InvalidArgument);
}

// An unguided run's config and identity hold guide = "none" and none of the guide's settings; a
// guided run's carry all of them and read back. A stored config is resolved, so guide = "none"
// reads back as none, not as the default auto.
TEST(Train, GuideFieldsBelongToGuidedRunsOnly) {
  RunConfig unguided = guided_config();
  unguided.guide = "none";
  unguided.bc_weight = 7.0;  // not used, so not part of the run
  const std::string text = to_toml(unguided);
  EXPECT_NE(text.find("\nguide = \"none\""), std::string::npos) << text;
  for (const char* key : {"guide-points", "demo-share", "bc-weight", "corrections"})
    EXPECT_EQ(text.find(std::string("\n") + key + " ="), std::string::npos) << key;
  EXPECT_EQ(from_toml(text, "test").guide, "none");
  RunConfig plain = unguided;
  plain.bc_weight = RunConfig{}.bc_weight;
  EXPECT_EQ(identity_hash(unguided), identity_hash(plain));
  const RunConfig guided = guided_config();
  const std::string guided_text = to_toml(guided);
  EXPECT_NE(guided_text.find("\nguide = \"witnesses\""), std::string::npos) << guided_text;
  EXPECT_NE(identity_hash(guided), identity_hash(plain));
  const RunConfig back = from_toml(guided_text, "test");
  EXPECT_EQ(back.guide, "witnesses");
  EXPECT_EQ(back.guide_points, 8);
}

// A run directory from before guides existed has no guide in its config.toml: it is unguided.
TEST(Train, AStoredConfigWithoutAGuideIsUnguided) {
  RunConfig old = guided_config();
  old.guide = "none";
  std::string text = to_toml(old);
  const std::size_t line = text.find("\nguide = ");
  ASSERT_NE(line, std::string::npos);
  text.erase(line, text.find('\n', line + 1) - line);
  const RunDirectory dir(testing::make_temp_dir());
  std::ofstream(dir.config_path()) << text;
  EXPECT_EQ(dir.read_config().guide, "none");
  EXPECT_EQ(from_toml(text, "a config file").guide, "auto");  // a user's file: the default
}

// The default guide is auto: SAC is taught by witnesses, DGPQ is not.
TEST(Train, TheDefaultGuideIsWitnessesForSacAndNoneForDgpq) {
  EXPECT_EQ(RunConfig{}.guide, "auto");
  RunConfig sac;
  sac.task = "dcmotor";
  EXPECT_EQ(resolved(sac, task::load_task("dcmotor")).guide, "witnesses");
  RunConfig dgpq;
  dgpq.task = "dcmotor-discrete";
  dgpq.agent = "dgpq";
  EXPECT_EQ(resolved(dgpq, task::load_task("dcmotor-discrete")).guide, "none");
  // An unguided run's entropy target is SB3's -dim(A); a guided run's learner derives its own
  // from its witnesses, so resolving leaves it unset; a given one wins.
  const task::Task attitude = task::load_task("attitude");  // three torques
  sac.task = "attitude";
  EXPECT_FALSE(resolved(sac, attitude).target_entropy.has_value());
  EXPECT_EQ(unresolved_field(resolved(sac, attitude)), "");
  sac.guide = "none";
  EXPECT_EQ(resolved(sac, attitude).target_entropy, -3.0);
  sac.guide = "witnesses";
  sac.target_entropy = -0.5;
  EXPECT_EQ(resolved(sac, attitude).target_entropy, -0.5);
}

// Where the default guide finds no witness, the run trains unguided and says so in one note; its
// config.toml says none, so a resumed run goes on unguided.
TEST(Train, TheDefaultGuideFallsBackToUnguidedWhereNoWitnessIsFound) {
  RunConfig c = guided_config();
  c.guide = "auto";
  c.deadline = 1;  // the DC motor reaches nothing in one step
  const RunDirectory dir(testing::make_temp_dir());
  const TrainSummary s = train(c, dir, quiet());
  ASSERT_FALSE(s.notes.empty());
  EXPECT_NE(s.notes.front().find("found no witness"), std::string::npos) << s.notes.front();
  EXPECT_NE(s.notes.front().find("not guided"), std::string::npos) << s.notes.front();
  EXPECT_EQ(s.guide_witnesses, 0);
  EXPECT_EQ(dir.read_config().guide, "none");
  const ProgressTable t = read_progress(dir.progress_path());
  EXPECT_FALSE(t.has_column("demo_transitions"));
  c.steps = 900;
  TrainOptions resume = quiet();
  resume.resume = true;
  EXPECT_NO_THROW(train(c, dir, resume));
  EXPECT_EQ(dir.read_config().guide, "none");
}

}  // namespace
}  // namespace dsrl::run
