// Sweeps: grids expanded to manifests, the manifest's checks, workers (skip, resume, locks,
// failures, edited runs), Slurm scripts and the collection of results.

#include "dsrl/experiment/sweep/sweep.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <thread>

#include "dsrl/core/archive.h"
#include "dsrl/core/error.h"
#include "dsrl/experiment/sweep/sweep_collect.h"
#include "dsrl/experiment/sweep/sweep_run.h"
#include "dsrl/experiment/sweep/sweep_slurm.h"
#include "dsrl/run/directory.h"
#include "dsrl/run/progress.h"
#include "dsrl/run/train.h"
#include "dsrl/task/registry.h"
#include "support/scratch.h"

namespace dsrl::experiment {
namespace {

namespace fs = std::filesystem;
using dsrl::testing::make_temp_dir;

// A SAC run of a few hundred steps on the DC motor (well under a second).
constexpr const char* kTinyFields = R"(task = "dcmotor"
steps = 200
hidden = [8, 8]
batch = 16
learning-starts = 50
eval-every = 100
eval-points = 5
checkpoint-every = 0
)";

std::string tiny_grid(const std::string& varying) {
  return std::string(kTinyFields) + varying + "\n[evaluation]\npoints = 20\nseed = 7\n";
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

std::string without_timing(const std::string& path) {
  const run::ProgressTable t = run::read_progress(path);
  std::ostringstream out;
  for (const auto& row : t.rows) {
    for (std::size_t i = 0; i < row.size(); ++i)
      if (!run::is_timing_column(t.columns[i])) out << row[i] << ',';
    out << '\n';
  }
  return out.str();
}

TEST(Grid, ListsVaryAndScalarsFixInFieldOrder) {
  const Grid g = expand_grid(
      "seed = [0, 1, 2]\nreward = [\"ds\", \"stl\"]\ntask = \"dcmotor\"\nsteps = 300\n", "g.toml");
  ASSERT_EQ(g.configs.size(), 6u);
  EXPECT_EQ(g.varying, (std::vector<std::string>{"reward", "seed"}));
  // reward comes before seed in config.toml, so seed changes fastest.
  const std::vector<std::pair<std::string, std::uint64_t>> expected = {
      {"ds", 0}, {"ds", 1}, {"ds", 2}, {"stl", 0}, {"stl", 1}, {"stl", 2}};
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(g.configs[i].reward, expected[i].first) << i;
    EXPECT_EQ(g.configs[i].seed, expected[i].second) << i;
    EXPECT_EQ(g.configs[i].steps, 300);
    EXPECT_EQ(g.configs[i].task, "dcmotor");
  }
  EXPECT_EQ(g.evaluation.points, 1000);  // dsrl eval's defaults
  EXPECT_EQ(g.evaluation.seed, 0u);
}

TEST(Grid, AListOfListsVariesAListField) {
  const Grid g = expand_grid("task = \"dcmotor\"\nhidden = [[16, 16], [32]]\n", "g.toml");
  ASSERT_EQ(g.configs.size(), 2u);
  EXPECT_EQ(g.configs[0].hidden, (std::vector<int>{16, 16}));
  EXPECT_EQ(g.configs[1].hidden, (std::vector<int>{32}));
  const Grid fixed = expand_grid("task = \"dcmotor\"\nhidden = [16, 16]\nfeature-weights = []\n",
                                 "g.toml");
  ASSERT_EQ(fixed.configs.size(), 1u);
  EXPECT_EQ(fixed.configs[0].hidden, (std::vector<int>{16, 16}));
  EXPECT_TRUE(fixed.varying.empty());
  const Grid e = expand_grid(
      "task = \"dcmotor\"\n[evaluation]\npoints = 50\nseed = 3\ninterval = \"clopper-pearson\"\n",
      "g.toml");
  EXPECT_EQ(e.evaluation.points, 50);
  EXPECT_EQ(e.evaluation.seed, 3u);
  EXPECT_EQ(e.evaluation.interval, eval::IntervalMethod::clopper_pearson);
}

TEST(Grid, BadInputNamesTheKeyInOneLine) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"task = \"dcmotor\"\nbuffersize = 10\n", "'buffersize'"},
      {"task = \"dcmotor\"\nseed = []\n", "'seed' is an empty list"},
      {"", "the grid is empty"},
      {"[evaluation]\npoints = 5\n", "the grid is empty"},
      {"task = \"dcmotor\"\nlr = \"fast\"\n", "'lr' must be a number"},
      {"task = \"dcmotor\"\nlr = [0.1, \"x\"]\n", "value 2 of 2"},
      {"task = \"dcmotor\"\nthreads = [1, 2]\n", "'threads'"},
      {"task = \"dcmotor\"\n[evaluation]\npoint = 5\n", "'evaluation.point'"},
      {"task = \"dcmotor\"\n[evaluation]\npoints = 0\n", "'evaluation.points'"},
      {"task = \"dcmotor\"\ndeadline = [15, 0]\n", "run 2 of 2 (deadline = 0): deadline"},
      {"task = \"dcmotor\"\n[reward]\nx = 1\n", "'reward'"},
  };
  for (const auto& c : cases) {
    const std::string& grid = c.first;
    const std::string& expected = c.second;
    const std::string m = message_of([&] { expand_grid(grid, "g.toml"); });
    EXPECT_NE(m.find(expected), std::string::npos) << grid << "\n-> " << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    EXPECT_EQ(m.rfind("g.toml", 0), 0u) << m;
  }
  EXPECT_THROW(expand_grid("task = \n", "g.toml"), ParseError);
}

TEST(Manifest, PlanNamesEntriesByTheirHashAndReadsBack) {
  const std::string dir = make_temp_dir() + "/s";
  const Grid g = expand_grid(tiny_grid("reward = [\"ds\", \"stl\"]\nseed = [0, 1]"), "g.toml");
  const Sweep s = plan_sweep(dir, g.configs, g.evaluation);
  ASSERT_EQ(s.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    const run::RunConfig resolved =
        run::resolved(g.configs[i], task::load_task("dcmotor"));
    EXPECT_EQ(s.entry(i).name, run::identity_hash(resolved));
    EXPECT_EQ(s.entry(i).config.deadline, resolved.deadline);  // resolved: the task's deadline
    EXPECT_EQ(s.run_dir(i), dir + "/runs/" + s.entry(i).name);
  }
  const std::string text = read_text_file(s.manifest_path());
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 4);
  const Sweep back = Sweep::open(dir);
  ASSERT_EQ(back.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(back.entry(i).name, s.entry(i).name);
    EXPECT_EQ(run::to_toml(back.entry(i).config), run::to_toml(s.entry(i).config));
    EXPECT_EQ(back.entry(i).evaluation.points, 20);
    EXPECT_EQ(back.entry(i).evaluation.seed, 7u);
  }
  // The same plan again is fine; another one is refused unless replaced.
  EXPECT_NO_THROW(plan_sweep(dir, g.configs, g.evaluation));
  const std::vector<run::RunConfig> fewer(g.configs.begin(), g.configs.begin() + 2);
  EXPECT_NE(message_of([&] { plan_sweep(dir, fewer, g.evaluation); }).find("another plan"),
            std::string::npos);
  EXPECT_EQ(plan_sweep(dir, fewer, g.evaluation, true).size(), 2u);
  EXPECT_EQ(Sweep::open(dir).size(), 2u);
  const std::string past = message_of([&] { Sweep::open(dir).entry(2); });
  EXPECT_NE(past.find("index 2 is past the end of the manifest (2 entries: 0..1)"),
            std::string::npos)
      << past;
}

TEST(Manifest, SameRunTwiceIsRefused) {
  run::RunConfig a;
  a.task = "dcmotor";
  run::RunConfig b = a;
  b.epsilon1 = 0.5;  // a DGPQ field: a SAC run does not depend on it
  const std::string m = message_of([&] { plan_sweep(make_temp_dir(), {a, b}, {}); });
  EXPECT_NE(m.find("runs 1 and 2 are the same run"), std::string::npos) << m;
  EXPECT_THROW(plan_sweep(make_temp_dir(), {}, {}), InvalidArgument);
  run::RunConfig bad = a;
  bad.task = "no-such-task";
  EXPECT_NE(message_of([&] { plan_sweep(make_temp_dir(), {a, bad}, {}); }).find("run 2 of 2"),
            std::string::npos);
}

TEST(Manifest, ConfigsRoundTripThroughJson) {
  run::RunConfig c;
  c.task = "pendulum";
  c.reward = "native";
  c.obs = "plain";
  c.lr = 3e-4;
  c.tau = 0.005;
  c.gamma = 0.99;
  c.target_entropy = -1.0;
  c.hidden = {7, 9};
  c.seed = 1234567890123ULL;
  const run::RunConfig back = config_from_json(config_to_json(c), "test");
  EXPECT_EQ(run::to_toml(back), run::to_toml(c));
  EXPECT_EQ(run::identity_hash(back), run::identity_hash(c));
  EXPECT_THROW(config_from_json(nlohmann::json{{"lr", "x"}}, "test"), InvalidArgument);
  EXPECT_THROW(config_from_json(nlohmann::json{{"nope", 1}}, "test"), InvalidArgument);
}

TEST(Manifest, AnEditedEntryIsRefusedNamingItsLine) {
  const std::string dir = make_temp_dir() + "/s";
  const Grid g = expand_grid(tiny_grid("seed = [0, 1]"), "g.toml");
  plan_sweep(dir, g.configs, g.evaluation);
  std::string text = read_text_file(dir + "/manifest.jsonl");
  const auto at = text.find("\"lr\":0.001,", text.find('\n'));  // in the second line
  ASSERT_NE(at, std::string::npos) << text;
  text.replace(at, 11, "\"lr\":0.5,");
  write_file_atomically(dir + "/manifest.jsonl", text);
  const std::string m = message_of([&] { Sweep::open(dir); });
  EXPECT_NE(m.find("manifest.jsonl:2: entry 1's name"), std::string::npos) << m;
  EXPECT_NE(m.find("edited after planning"), std::string::npos) << m;
  write_file_atomically(dir + "/manifest.jsonl", "{not json}\n");
  EXPECT_THROW(Sweep::open(dir), ParseError);
  EXPECT_THROW(Sweep::open(make_temp_dir()), Error);
}

TEST(Worker, TrainsEvaluatesThenSkips) {
  const std::string dir = make_temp_dir() + "/s";
  const Grid g = expand_grid(tiny_grid(""), "g.toml");
  const Sweep s = plan_sweep(dir, g.configs, g.evaluation);
  EXPECT_EQ(entry_status(s, 0).state, EntryState::pending);
  const EntryOutcome first = run_entry(s, 0);
  ASSERT_EQ(first.action, EntryAction::trained) << first.error;
  const nlohmann::json record = run::RunDirectory(s.run_dir(0)).read_eval();
  EXPECT_EQ(record.at("config_hash"), s.entry(0).name);
  EXPECT_EQ(record.at("points"), 20);
  EXPECT_EQ(record.at("seed"), 7);
  EXPECT_EQ(record.at("step"), 200);
  EXPECT_DOUBLE_EQ(first.ds_rate, record.at("ds_rate").get<double>());
  EXPECT_TRUE(check_done(s, 0).done);
  EXPECT_EQ(entry_status(s, 0).state, EntryState::done);
  const std::string eval_before = read_text_file(s.run_dir(0) + "/eval.json");
  const EntryOutcome second = run_entry(s, 0);
  EXPECT_EQ(second.action, EntryAction::skipped);
  EXPECT_EQ(read_text_file(s.run_dir(0) + "/eval.json"), eval_before);
}

TEST(Worker, AnInterruptedRunResumesToTheSameResult) {
  const Grid g = expand_grid(tiny_grid(""), "g.toml");
  const Sweep whole = plan_sweep(make_temp_dir() + "/a", g.configs, g.evaluation);
  const Sweep cut = plan_sweep(make_temp_dir() + "/b", g.configs, g.evaluation);
  ASSERT_EQ(run_entry(whole, 0).action, EntryAction::trained);
  // A worker killed after its checkpoint at step 100: the run directory as it leaves it.
  struct StopAt150 : agent::Callback {
    bool on_step(agent::Learner& l) override { return l.counters().steps < 150; }
  } stop;
  run::TrainOptions t;
  t.progress_line = 0;
  t.callback = &stop;
  const run::RunDirectory dir(cut.run_dir(0));
  EXPECT_TRUE(run::train(cut.entry(0).config, dir, t).stopped);
  const EntryStatus st = entry_status(cut, 0);
  EXPECT_EQ(st.state, EntryState::pending);
  EXPECT_TRUE(st.resumable);
  const EntryOutcome resumed = run_entry(cut, 0);
  ASSERT_EQ(resumed.action, EntryAction::resumed) << resumed.error;
  EXPECT_EQ(without_timing(dir.progress_path()),
            without_timing(run::RunDirectory(whole.run_dir(0)).progress_path()));
  nlohmann::json a = run::RunDirectory(whole.run_dir(0)).read_eval();
  nlohmann::json b = dir.read_eval();
  a.erase("run");
  b.erase("run");
  EXPECT_EQ(a, b);
}

TEST(Worker, AStopRequestKeepsTheCheckpoint) {
  const Grid g = expand_grid(tiny_grid(""), "g.toml");
  const Sweep s = plan_sweep(make_temp_dir() + "/s", g.configs, g.evaluation);
  std::atomic<bool> stop{true};
  EntryRunOptions o;
  o.stop = &stop;
  EXPECT_EQ(run_entry(s, 0, o).action, EntryAction::stopped);
  EXPECT_EQ(entry_status(s, 0).state, EntryState::pending);
}

TEST(Worker, ASecondWorkerWaitsOrSkipsOnTheLock) {
  const Grid g = expand_grid(tiny_grid(""), "g.toml");
  const Sweep s = plan_sweep(make_temp_dir() + "/s", g.configs, g.evaluation);
  const int fd = ::open(s.lock_path(0).c_str(), O_RDWR | O_CREAT, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX), 0);
  EXPECT_EQ(entry_status(s, 0).state, EntryState::running);
  EntryRunOptions skip;
  skip.locked = LockPolicy::skip;
  EXPECT_EQ(run_entry(s, 0, skip).action, EntryAction::locked);
  EXPECT_FALSE(run::RunDirectory(s.run_dir(0)).has_config());  // not touched
  // A waiting worker goes on once the other lets go.
  std::thread release([fd] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    ::close(fd);
  });
  const EntryOutcome waited = run_entry(s, 0);
  release.join();
  EXPECT_EQ(waited.action, EntryAction::trained) << waited.error;
}

TEST(Worker, FailuresAreRecordedAndOthersGoOn) {
  // dgpq needs discrete actions; the DC motor's are continuous: planning passes, training fails.
  const Grid g = expand_grid(tiny_grid("agent = [\"dgpq\", \"sac\"]"), "g.toml");
  const Sweep s = plan_sweep(make_temp_dir() + "/s", g.configs, g.evaluation);
  SweepRunOptions o;
  o.progress = false;
  o.jobs = 2;
  const SweepRunResult r = run_sweep(s, o);
  ASSERT_EQ(r.outcomes.size(), 2u);
  EXPECT_EQ(r.failed, 1u);
  EXPECT_EQ(r.outcomes[0].action, EntryAction::failed);
  EXPECT_NE(r.outcomes[0].error.find("discrete action set"), std::string::npos);
  EXPECT_EQ(r.outcomes[1].action, EntryAction::trained);
  const SweepStatus st = sweep_status(s);
  EXPECT_EQ(st.failed, 1u);
  EXPECT_EQ(st.done, 1u);
  EXPECT_NE(st.entries[0].error.find("discrete action set"), std::string::npos);
  EXPECT_TRUE(fs::is_regular_file(s.error_path(0)));
}

TEST(Worker, ARunEditedAfterItFinishedIsNeitherDoneNorTouched) {
  const Grid g = expand_grid(tiny_grid(""), "g.toml");
  const Sweep s = plan_sweep(make_temp_dir() + "/s", g.configs, g.evaluation);
  ASSERT_EQ(run_entry(s, 0).action, EntryAction::trained);
  const std::string config = s.run_dir(0) + "/config.toml";
  std::string text = read_text_file(config);
  text.replace(text.find("\nlr = "), 6, "\nlr = 0.5 #");
  write_file_atomically(config, text);
  const std::string eval_before = read_text_file(s.run_dir(0) + "/eval.json");
  const EntryOutcome out = run_entry(s, 0);
  EXPECT_EQ(out.action, EntryAction::failed);
  EXPECT_NE(out.error.find("config.toml is of another configuration"), std::string::npos)
      << out.error;
  EXPECT_EQ(read_text_file(s.run_dir(0) + "/eval.json"), eval_before);
  EXPECT_EQ(read_text_file(config), text);
  EXPECT_EQ(entry_status(s, 0).state, EntryState::failed);
}

TEST(Worker, IndicesStridesAndTheEnvironment) {
  const Grid g = expand_grid(tiny_grid("seed = [0, 1, 2, 3, 4]"), "g.toml");
  const Sweep s = plan_sweep(make_temp_dir() + "/s", g.configs, g.evaluation);
  SweepRunOptions o;
  EXPECT_EQ(selected_entries(s, o), (std::vector<std::size_t>{0, 1, 2, 3, 4}));
  o.index = 1;
  EXPECT_EQ(selected_entries(s, o), (std::vector<std::size_t>{1}));
  o.stride = 2;
  EXPECT_EQ(selected_entries(s, o), (std::vector<std::size_t>{1, 3}));
  o.index = 5;
  EXPECT_NE(message_of([&] { selected_entries(s, o); }).find("index 5 is past the end"),
            std::string::npos);
  o.index.reset();
  EXPECT_THROW(selected_entries(s, o), InvalidArgument);  // a stride needs an index

  ::unsetenv("SLURM_ARRAY_TASK_ID");
  ::unsetenv("DSRL_SWEEP_OFFSET");
  EXPECT_NE(message_of([] { index_from_environment(); }).find("SLURM_ARRAY_TASK_ID is not set"),
            std::string::npos);
  ::setenv("SLURM_ARRAY_TASK_ID", "3", 1);
  EXPECT_EQ(index_from_environment(), 3u);
  ::setenv("DSRL_SWEEP_OFFSET", "1001", 1);
  EXPECT_EQ(index_from_environment(), 1004u);
  ::setenv("SLURM_ARRAY_TASK_ID", "x", 1);
  EXPECT_THROW(index_from_environment(), InvalidArgument);
  ::unsetenv("SLURM_ARRAY_TASK_ID");
  ::unsetenv("DSRL_SWEEP_OFFSET");
}

TEST(Slurm, ChunksUnderMaxArraySizeWithThrottleAndRequeue) {
  const Grid g = expand_grid(tiny_grid("seed = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11]"), "g.toml");
  const Sweep s = plan_sweep(make_temp_dir() + "/s", g.configs, g.evaluation);
  SlurmOptions o;
  o.max_array_size = 5;
  o.max_parallel = 2;
  o.partition = "short";
  o.time = "0:10:00";
  o.dsrl_binary = "/opt/dsrl/bin/dsrl";
  const SlurmScript r = write_slurm_script(s, o);
  EXPECT_EQ(r.tasks, 12u);
  EXPECT_EQ(r.chunks, 3u);  // 5 + 5 + 2 tasks, ids 0..4 each
  const std::string script = read_text_file(r.script);
  for (const char* line :
       {"#SBATCH --requeue\n", "#SBATCH --cpus-per-task=1\n", "#SBATCH --partition=short\n",
        "#SBATCH --time=0:10:00\n", "export OMP_NUM_THREADS=1",
        "exec '/opt/dsrl/bin/dsrl' sweep run '"})
    EXPECT_NE(script.find(line), std::string::npos) << line << "\n" << script;
  EXPECT_NE(script.find("--index-from-env\n"), std::string::npos) << script;
  EXPECT_EQ(script.find("#SBATCH --array"), std::string::npos);  // the chunks say it
  const std::string submit = read_text_file(r.submit);
  for (const char* part : {"--array=0-4%2 --export=ALL,DSRL_SWEEP_OFFSET=0 ",
                           "--array=0-4%2 --export=ALL,DSRL_SWEEP_OFFSET=5 ",
                           "--array=0-1%2 --export=ALL,DSRL_SWEEP_OFFSET=10 ",
                           "--dependency=afterany:$previous"})
    EXPECT_NE(submit.find(part), std::string::npos) << part << "\n" << submit;

  // Fewer tasks, each running every fourth... entry: 12 entries, 5 per task -> 3 tasks, stride 3.
  SlurmOptions fewer;
  fewer.entries_per_task = 5;
  fewer.max_array_size = 1001;
  const SlurmScript f = write_slurm_script(s, fewer);
  EXPECT_EQ(f.tasks, 3u);
  EXPECT_EQ(f.stride, 3u);
  EXPECT_EQ(f.chunks, 1u);
  const std::string fs_script = read_text_file(f.script);
  EXPECT_NE(fs_script.find("#SBATCH --array=0-2\n"), std::string::npos) << fs_script;
  EXPECT_NE(fs_script.find("--index-from-env --stride 3\n"), std::string::npos) << fs_script;

  SlurmOptions bad;
  bad.partition = "a\n#SBATCH --x";
  EXPECT_THROW(write_slurm_script(s, bad), InvalidArgument);
  bad = {};
  bad.extra = {"--mail-type=END\nrm -rf /"};
  EXPECT_THROW(write_slurm_script(s, bad), InvalidArgument);
}

TEST(Collect, FinishedRunsAndTheMissingOnes) {
  const Grid g = expand_grid(tiny_grid("reward = [\"ds\", \"stl\"]\nseed = [0, 1]"), "g.toml");
  const Sweep s = plan_sweep(make_temp_dir() + "/s", g.configs, g.evaluation);
  ASSERT_EQ(run_entry(s, 0).action, EntryAction::trained);
  ASSERT_EQ(run_entry(s, 3).action, EntryAction::trained);
  const Collection c = collect_sweep(s);
  EXPECT_EQ(c.entries, 4u);
  // gamma too: resolved from the reward (1 for ds on R-MDP observations, else 0.99).
  EXPECT_EQ(c.varying, (std::vector<std::string>{"reward", "seed", "gamma"}));
  ASSERT_EQ(c.runs.size(), 2u);
  EXPECT_EQ(c.runs[0].index, 0u);
  EXPECT_EQ(c.runs[1].index, 3u);
  EXPECT_EQ(c.runs[1].config.reward, "stl");
  EXPECT_EQ(c.runs[0].points, 20);
  EXPECT_EQ(c.runs[0].steps, 200);
  EXPECT_GT(c.runs[0].train_seconds, 0.0);
  const nlohmann::json record = run::RunDirectory(s.run_dir(3)).read_eval();
  EXPECT_DOUBLE_EQ(c.runs[1].rates.ds_rate, record.at("ds_rate").get<double>());
  ASSERT_EQ(c.missing.size(), 2u);
  EXPECT_EQ(c.missing[0].index, 1u);
  EXPECT_EQ(c.missing[1].index, 2u);
  const nlohmann::ordered_json j = to_json(c);
  EXPECT_EQ(j.at("runs")[1].at("config").at("reward"), "stl");
  EXPECT_EQ(j.at("missing")[0].at("state"), "pending");
  const std::string csv = collection_csv(c);
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "index,name,reward,seed,gamma,ds_rate,ci95_lo,ci95_hi,reach_rate,collision_rate,miss_rate,"
            "failure_rate,mean_return,points,steps,episodes,train_seconds");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 3);
  const std::string md = collection_markdown(c);
  EXPECT_NE(md.find("2 of 4 runs finished"), std::string::npos);
  EXPECT_NE(md.find("Missing (2)"), std::string::npos);
  const CollectFiles files = write_collection(s, c, false);
  EXPECT_EQ(files.files.size(), 3u);
  for (const std::string& f : files.files) EXPECT_TRUE(fs::is_regular_file(f)) << f;
}

}  // namespace
}  // namespace dsrl::experiment
