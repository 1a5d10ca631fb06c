#pragma once
// Shared pieces of the controller tests: a temporary folder removed on destruction, running
// programs, random SAC actors and the policy dsrl itself would run (the reference).

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>

#include "dsrl/controller/sac_export.h"
#include "dsrl/core/random.h"
#include "dsrl/env/env.h"
#include "dsrl/nn/mlp.h"
#include "dsrl/task/registry.h"
#include "support/python.h"

namespace dsrl::controller::testing {

/// A fresh folder under the system temp folder, removed with everything in it on destruction.
class TempDir {
 public:
  TempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "dsrl-controller-XXXXXX").string();
    char* made = mkdtemp(pattern.data());
    if (made == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = made;
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

inline std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

inline void write_text(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

/// Runs a shell command with stdout and stderr into `log`; returns its exit status.
inline int run(const std::string& command, const std::string& log) {
  const int status = std::system((command + " > '" + log + "' 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// A Python with onnx and numpy (Debian's python3-onnx), or nothing.
inline std::optional<std::string> python_with_onnx(const TempDir& dir) {
  return dsrl::testing::python_with_onnx(dir.file("python.log"));
}

inline nn::Mlp<float> random_actor(int obs_dim, int act_dim, std::vector<int> hidden, std::uint64_t seed) {
  nn::Mlp<float> actor(obs_dim, std::move(hidden), 2 * act_dim);
  Rng rng(seed);
  actor.init_default(rng);
  return actor;
}

/// The deterministic SAC policy as dsrl runs it, in double: actor on dsrl's (scaled) observation,
/// tanh of the means, mapped to the action box.
class ReferencePolicy {
 public:
  ReferencePolicy(const nn::Mlp<float>& actor, const env::Env& env)
      : actor_(actor.cast<double>()), batch_(actor_, 1), low_(env.action_low()), high_(env.action_high()) {}
  Vector operator()(const Vector& observation) {
    batch_.input().col(0) = observation;
    nn::forward(actor_, batch_);
    const Eigen::Index a = low_.size();
    const Vector squashed = batch_.output().col(0).head(a).array().tanh();
    return low_ + (0.5 * (squashed.array() + 1.0) * (high_ - low_).array()).matrix();
  }

 private:
  nn::Mlp<double> actor_;
  nn::MlpBatch<double> batch_;
  Vector low_, high_;
};

/// A random observation pair: dsrl's (state scaled) and the exported network's (state unscaled).
/// States range over the observation box widened by half on each side; the other features over
/// what they can be (time left in [0, 1], balance and rewards in [-2, 2], reached in {0, 1}).
struct ObservationPair {
  Vector dsrl, raw;
};

inline ObservationPair random_observation(const env::Env& env, Rng& rng) {
  const task::Task& task = env.task();
  const Box& box = task.observation_box();
  ObservationPair o{Vector(env.observation_dim()), Vector(env.observation_dim())};
  const int n = task.state_dim();
  for (int i = 0; i < n; ++i) {
    const double x = box.center()[i] + box.half_width()[i] * rng.uniform(-1.5, 1.5);
    o.raw[i] = x;
    o.dsrl[i] = task.features().scale ? (x - box.center()[i]) / box.half_width()[i] : x;
  }
  for (int k = n; k < env.observation_dim(); ++k) {
    const bool last = k + 1 == env.observation_dim();
    const env::ObservationKind kind = env.config().observation;
    double value = rng.uniform(-2.0, 2.0);
    if (k == n) value = rng.uniform(0.0, 1.0);
    if (last && kind != env::ObservationKind::time) value = rng.uniform(0.0, 1.0) < 0.5 ? 0.0 : 1.0;
    o.raw[k] = o.dsrl[k] = value;
  }
  return o;
}

inline env::Env make_env(const task::Task& task, env::ObservationKind observation,
                         reward::RewardKind reward = reward::RewardKind::ds) {
  env::EnvConfig config;
  config.observation = observation;
  config.reward = reward;
  return env::Env(task, config);
}

inline env::Env make_env(const std::string& task, env::ObservationKind observation,
                         reward::RewardKind reward = reward::RewardKind::ds) {
  return make_env(task::builtin_task(task), observation, reward);
}

/// Compiles C sources with the system compiler, warnings as errors; returns the program's path.
inline std::string compile(const TempDir& dir, const std::vector<std::string>& sources, const std::string& program) {
  std::string command = "cc -std=c99 -O2 -Wall -Wextra -pedantic -Werror";
  for (const std::string& s : sources) command += " '" + s + "'";
  command += " -lm -o '" + dir.file(program) + "'";
  const std::string log = dir.file(program + ".log");
  EXPECT_EQ(run(command, log), 0) << command << "\n" << read_text(log);
  return dir.file(program);
}

/// A C program that reads observations from stdin and prints policy_act's actions, a line each.
inline constexpr const char* kActHarness = R"C(
#include <stdio.h>
#include "policy.h"
int main(void) {
  float obs[policy_OBS_DIM], act[policy_ACT_DIM];
  for (;;) {
    int i;
    for (i = 0; i < policy_OBS_DIM; ++i) {
      if (scanf("%f", &obs[i]) != 1) return 0;
    }
    policy_act(obs, act);
    for (i = 0; i < policy_ACT_DIM; ++i) printf("%.9g ", act[i]);
    printf("\n");
  }
}
)C";

inline std::vector<double> read_numbers(const std::string& path) {
  std::istringstream in(read_text(path));
  std::vector<double> values;
  for (double v; in >> v;) values.push_back(v);
  return values;
}

}  // namespace dsrl::controller::testing
