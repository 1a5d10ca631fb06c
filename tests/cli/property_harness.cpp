// The command-line property harness: random valid task files, and every command run on each with
// tiny budgets. Each run must exit 0, or print exactly one line on stderr and exit non-zero: never a
// signal (an abort), never a hang past its timeout.
//
// Environment (all optional; the defaults are the short pass of the normal test command):
//   DSRL_PROPERTY_CASES    task x command cases to run at least (default 80)
//   DSRL_PROPERTY_SEED     the generator's seed (default 20261218)
//   DSRL_PROPERTY_SECONDS  no new task after this many seconds (0: no limit; default 0)
//   DSRL_PROPERTY_TIMEOUT  seconds each command may take (default 60)
//   DSRL_PROPERTY_KEEP     directory where each failing input is written (task file + command)
//   DSRL_PROPERTY_LOG      file that gets one line per case: exit status, command, first stderr line
// scripts/property_harness.sh runs the long offline pass.

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "cli_harness.h"
#include "dsrl/core/random.h"
#include "property_generator.h"

namespace dsrl::testing {
namespace {

namespace fs = std::filesystem;

std::uint64_t env_number(const char* name, std::uint64_t fallback) {
  const char* text = std::getenv(name);
  if (text == nullptr || *text == '\0') return fallback;
  return std::strtoull(text, nullptr, 10);
}

struct Tally {
  int tasks = 0;
  int loaded = 0;  // tasks `task show` read
  int cases = 0;
  int succeeded = 0;
  int refused = 0;  // one-line errors
  int failures = 0;
  std::map<std::string, int> per_command;
};

// What the commands are run with besides the task; drawn per task.
struct Choices {
  std::string seed, reward, obs, policy, agent, method;
};

Choices draw_choices(const GeneratedTask& task, Rng& rng) {
  auto pick = [&](const std::vector<std::string>& items) { return items[rng.uniform_index(items.size())]; };
  Choices c;
  c.seed = std::to_string(rng.uniform_index(1000));
  c.reward = pick({"ds", "ds-pac", "pbrs", "episodic", "distance", "stl", "native"});
  c.obs = pick({"plain", "time", "rmdp", "rmdp-compact"});
  c.policy = pick({"random", "zero"});
  // The matching agent mostly; the other one now and then (a one-line refusal).
  c.agent = task.discrete != (rng.uniform() < 0.1) ? "dgpq" : "sac";
  c.method = pick({"random", "global"});
  return c;
}

// A kept input is the task file with this header, so that the regression test runs the very
// commands that failed on it.
std::string header(const GeneratedTask& t, const Choices& c, const std::string& origin) {
  return fmt::format(
      "# {}\n# x0: {}\n# actions: {}\n# seed: {}\n# reward: {}\n# obs: {}\n# policy: {}\n"
      "# agent: {}\n# method: {}\n",
      origin, t.x0, t.actions, c.seed, c.reward, c.obs, c.policy, c.agent, c.method);
}

std::pair<GeneratedTask, Choices> from_header(const std::string& text) {
  GeneratedTask t;
  Choices c;
  t.toml = text;
  const std::vector<std::pair<std::string, std::string*>> keys = {
      {"x0", &t.x0},         {"actions", &t.actions}, {"seed", &c.seed},   {"reward", &c.reward},
      {"obs", &c.obs},       {"policy", &c.policy},   {"agent", &c.agent}, {"method", &c.method}};
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line) && line.starts_with("#")) {
    for (const auto& [key, value] : keys) {
      if (line.starts_with("# " + key + ": ")) *value = line.substr(key.size() + 4);
    }
  }
  return {t, c};
}

bool one_line(const std::string& err) {
  return !err.empty() && err.back() == '\n' && std::count(err.begin(), err.end(), '\n') == 1 &&
         err.find("internal error") == std::string::npos;
}

class Harness {
 public:
  Harness(int timeout, std::string keep, const char* log) : timeout_(timeout), keep_(std::move(keep)) {
    if (log != nullptr && *log != '\0') log_.open(log, std::ios::app);
  }

  // Runs every command on the task. A task text that starts with a header is written as it is.
  void run_task(const GeneratedTask& task, const Choices& c, const std::string& origin) {
    const std::string dir = make_temp_dir();
    const std::string file = dir + "/task.toml";
    const std::string text = task.toml.starts_with("#") ? task.toml : header(task, c, origin) + task.toml;
    std::ofstream(file) << text;
    ++tally_.tasks;
    auto run = [&](const std::string& name, const std::string& arguments) {
      const CommandResult r = run_dsrl(arguments, dir, timeout_);
      ++tally_.cases;
      ++tally_.per_command[name];
      if (log_.is_open()) {
        log_ << r.exit_code << "\t" << arguments << "\t" << r.err.substr(0, r.err.find('\n')) << "\n"
             << std::flush;
      }
      if (r.exit_code == 0) {
        ++tally_.succeeded;
      } else if (r.exit_code < 124 && one_line(r.err)) {
        ++tally_.refused;
      } else {
        fail(name, arguments, r, text, origin);
      }
      return r.exit_code == 0;
    };
    const std::string& seed = c.seed;
    if (!run("task show", "task show task.toml")) {
      std::filesystem::remove_all(dir);
      return;  // every other command would stop at the same line
    }
    ++tally_.loaded;
    const std::string& reward = c.reward;
    const std::string& obs = c.obs;
    run("stl check", "stl check --task task.toml");
    run("simulate", fmt::format("simulate --task task.toml --x0 '{}' --actions '{}' --trajectories sim.csv",
                                task.x0, task.actions));
    run("rollout", fmt::format("rollout --task task.toml --episodes 2 --policy {} --reward {} --obs {} "
                               "--seed {} --trajectories roll.csv",
                               c.policy, reward, obs, seed));
    if (fs::exists(dir + "/roll.csv")) run("plot", "plot --trajectories roll.csv --out rollplot");
    run("optimal", fmt::format("optimal --task task.toml --points 2 --max-iterations 3 --max-starts 1 "
                               "--certify-unreachable --max-pieces 20 --seed {}",
                               seed));
    run("unreachable", fmt::format("unreachable --task task.toml --points 2 --max-pieces 20 --seed {}", seed));
    // A GP budget of 3 makes DGPQ delete basis vectors from its third sample on.
    const std::string budget = c.agent == "dgpq" ? "--agent dgpq --episodes 3 --eval-every 1 --gp-budget 3"
                                    : "--steps 120 --eval-every 60 --learning-starts 30 --batch 16";
    const bool trained =
        run("train", fmt::format("train --task task.toml --out run --reward {} --obs {} --seed {} "
                                 "--eval-points 2 --hidden 8,8 --json {}",
                                 reward, obs, seed, budget));
    if (trained) {
      run("eval", "eval --run run --points 3 --trajectories eval.csv --episodes episodes.csv");
      run("simulate", fmt::format("simulate --run run --x0 '{}' --steps 3", task.x0));
      run("rollout", fmt::format("rollout --run run --episodes 2 --seed {}", seed));
      fs::create_directories(dir + "/export");
      for (const auto& [format, extension] : std::vector<std::pair<std::string, std::string>>{
               {"onnx", "onnx"}, {"polar", "txt"}, {"c", "c"}, {"verisig", "yml"}}) {
        run("export", fmt::format("export --run run --format {} --out export/net.{}", format, extension));
      }
      run("certify", "certify --run run --max-seconds 2 --max-cells 200");
      run("falsify", fmt::format("falsify --run run --budget 8 --method {} --seed {} --out falsify",
                                 c.method, seed));
      run("plot", "plot run --out runplot");
      if (fs::exists(dir + "/eval.csv")) run("plot", "plot --trajectories eval.csv --out evalplot");
      if (fs::exists(dir + "/export/net.onnx")) {
        run("eval", "eval --controller export/net.onnx --task task.toml --points 3");
      }
    }
    std::filesystem::remove_all(dir);
  }

  const Tally& tally() const { return tally_; }

 private:
  void fail(const std::string& name, const std::string& arguments, const CommandResult& r,
            const std::string& text, const std::string& origin) {
    ++tally_.failures;
    const std::string what = r.exit_code == 124 || r.exit_code == 137
                                 ? fmt::format("did not finish in {} s", timeout_)
                                 : fmt::format("exit {}, stderr:\n{}", r.exit_code, r.err);
    ADD_FAILURE() << "dsrl " << arguments << " (" << origin << "): " << what << "\ntask.toml:\n" << text;
    if (keep_.empty()) return;
    fs::create_directories(keep_);
    const std::string stem = fmt::format("{}/failure-{}", keep_, tally_.failures);
    std::ofstream(stem + ".toml") << text;
    std::ofstream(stem + ".txt") << "dsrl " << arguments << "\n" << what << "\n";
    (void)name;
  }

  int timeout_;
  std::string keep_;
  std::ofstream log_;
  Tally tally_;
};

void print(const Tally& t, std::uint64_t seed, double seconds) {
  std::string commands;
  for (const auto& [name, count] : t.per_command) commands += fmt::format(" {}={}", name, count);
  std::cout << fmt::format(
                   "property harness: seed {}, {} tasks ({} loaded), {} task x command cases: {} exit 0, "
                   "{} one-line errors, {} failures; {:.0f} s\ncases per command:{}\n",
                   seed, t.tasks, t.loaded, t.cases, t.succeeded, t.refused, t.failures, seconds, commands)
            << std::flush;
}

TEST(PropertyHarness, RandomTasksNeverAbortOrHang) {
  const std::uint64_t cases = env_number("DSRL_PROPERTY_CASES", 80);
  const std::uint64_t seed = env_number("DSRL_PROPERTY_SEED", 20261218);
  const std::uint64_t seconds = env_number("DSRL_PROPERTY_SECONDS", 0);
  Harness harness(static_cast<int>(env_number("DSRL_PROPERTY_TIMEOUT", 60)),
                  std::getenv("DSRL_PROPERTY_KEEP") ? std::getenv("DSRL_PROPERTY_KEEP") : "",
                  std::getenv("DSRL_PROPERTY_LOG"));
  Rng master(seed);
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  for (int k = 0; static_cast<std::uint64_t>(harness.tally().cases) < cases; ++k) {
    if (seconds > 0 && elapsed() > static_cast<double>(seconds)) break;
    Rng rng = master.split();
    const GeneratedTask task = generate_task(rng);
    const Choices choices = draw_choices(task, rng);
    harness.run_task(task, choices, fmt::format("property harness seed {}, task {}", seed, k));
  }
  print(harness.tally(), seed, elapsed());
  EXPECT_EQ(harness.tally().failures, 0);
  // Most generated tasks are read: a generator that makes invalid files tests little.
  EXPECT_GE(harness.tally().loaded * 10, harness.tally().tasks * 9);
}

// Every input the harness ever failed on, kept in tests/cli/data/property, run through the same
// commands.
TEST(PropertyHarness, KeptInputs) {
  const fs::path folder = fs::path(DSRL_SOURCE_DIR) / "tests/cli/data/property";
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(folder)) {
    if (entry.path().extension() == ".toml") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  ASSERT_FALSE(files.empty());
  Harness harness(60, "", nullptr);
  for (const fs::path& file : files) {
    const auto [task, choices] = from_header(read_file(file.string()));
    harness.run_task(task, choices, file.filename().string());
  }
  EXPECT_EQ(harness.tally().loaded, static_cast<int>(files.size()));
}

}  // namespace
}  // namespace dsrl::testing
