#include "dsrl/agent/sac.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "dsrl/agent/sac_train.h"
#include "dsrl/core/error.h"
#include "dsrl/task/registry.h"
#include "nn/alloc_counter.h"

namespace dsrl::agent {
namespace {

SacConfig small_config() {
  SacConfig c;
  c.hidden = {32, 32};
  c.batch_size = 64;
  return c;
}

ReplayBuffer random_buffer(int obs, int act, int n, Rng& rng) {
  ReplayBuffer buffer(obs, act, n);
  Eigen::VectorXf o(obs), a(act), o2(obs);
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < obs; ++k) o(k) = static_cast<float>(rng.normal());
    for (int k = 0; k < obs; ++k) o2(k) = static_cast<float>(rng.normal());
    for (int k = 0; k < act; ++k) a(k) = static_cast<float>(rng.uniform(-1, 1));
    buffer.add(o, a, static_cast<float>(rng.normal()), o2, i % 7 == 0);
  }
  return buffer;
}

TEST(SacConfig, RejectsOutOfRangeFields) {
  SacConfig c;
  EXPECT_NO_THROW(c.validate());
  c.batch_size = 0;
  EXPECT_THROW(c.validate(), InvalidArgument);
  c = SacConfig{};
  c.hidden = {};
  EXPECT_THROW(c.validate(), InvalidArgument);
  c = SacConfig{};
  c.gamma = 1.5;
  EXPECT_THROW(c.validate(), InvalidArgument);
  c = SacConfig{};
  c.threads = 3;
  EXPECT_THROW(c.validate(), InvalidArgument);
}

TEST(ReplayBuffer, WrapsAround) {
  ReplayBuffer b(2, 1, 3);
  Eigen::VectorXf o(2), a(1);
  for (int i = 0; i < 5; ++i) {
    o.setConstant(static_cast<float>(i));
    a.setConstant(0.5f);
    b.add(o, a, static_cast<float>(i), o, i == 4);
  }
  EXPECT_EQ(b.size(), 3);
  EXPECT_EQ(b.position(), 2);
  EXPECT_EQ(b.rewards()(0), 3.0f);
  EXPECT_EQ(b.rewards()(1), 4.0f);
  EXPECT_EQ(b.terminated()(1), 1.0f);
  EXPECT_THROW(b.add(Eigen::VectorXf(3), a, 0, o, false), InvalidArgument);
  EXPECT_THROW(ReplayBuffer(0, 1, 3), InvalidArgument);
}

TEST(SacAgent, UpdateAndActAllocateNothing) {
  Rng rng(1);
  ReplayBuffer buffer = random_buffer(5, 2, 500, rng);
  SacAgent agent(5, 2, small_config(), rng);
  agent.update(buffer, rng);
  Eigen::VectorXf obs = Eigen::VectorXf::Ones(5), action(2);
  testing::AllocationGuard guard;
  for (int i = 0; i < 5; ++i) {
    agent.update(buffer, rng);
    agent.act(obs, false, rng, action);
    agent.act(obs, true, rng, action);
  }
  EXPECT_EQ(guard.stats().count, 0u);
}

TEST(SacAgent, UpdateAllocatesNothingAtDefaultSizes) {
  Rng rng(1);
  ReplayBuffer buffer = random_buffer(17, 6, 300, rng);
  SacAgent agent(17, 6, SacConfig{}, rng);
  agent.update(buffer, rng);
  testing::AllocationGuard guard;
  agent.update(buffer, rng);
  EXPECT_EQ(guard.stats().count, 0u);
}

TEST(SacAgent, CriticLossFallsOnAFixedBuffer) {
  Rng rng(2);
  ReplayBuffer buffer = random_buffer(3, 1, 256, rng);
  SacConfig c = small_config();
  c.batch_size = 256;
  SacAgent agent(3, 1, c, rng);
  const double first = agent.update(buffer, rng).critic_loss;
  double last = 0;
  for (int i = 0; i < 300; ++i) last = agent.update(buffer, rng).critic_loss;
  EXPECT_LT(last, first);
  EXPECT_EQ(agent.num_updates(), 301);
  EXPECT_LT(agent.ent_coef(), 1.0);  // log pi of a near-uniform policy exceeds -dim(A)
}

TEST(SacAgent, TwoThreadsGiveTheSameBits) {
  Rng data(3);
  ReplayBuffer buffer = random_buffer(4, 2, 400, data);
  SacConfig c1 = small_config(), c2 = small_config();
  c2.threads = 2;
  Rng r1(9), r2(9);
  SacAgent a1(4, 2, c1, r1), a2(4, 2, c2, r2);
  for (int i = 0; i < 20; ++i) {
    const SacLosses l1 = a1.update(buffer, r1), l2 = a2.update(buffer, r2);
    ASSERT_EQ(l1.critic_loss, l2.critic_loss);
    ASSERT_EQ(l1.actor_loss, l2.actor_loss);
  }
  for (std::size_t i = 0; i < a1.actor().params().size(); ++i)
    ASSERT_EQ(a1.actor().params()[i], a2.actor().params()[i]);
}

TEST(SacAgent, ChecksArguments) {
  Rng rng(0);
  SacAgent agent(3, 1, small_config(), rng);
  ReplayBuffer empty(3, 1, 10), other(4, 1, 10);
  EXPECT_THROW(agent.update(empty, rng), InvalidArgument);
  Eigen::VectorXf o(4);
  o.setZero();
  Eigen::VectorXf a(1);
  other.add(o, a, 0, o, false);
  EXPECT_THROW(agent.update(other, rng), InvalidArgument);
  EXPECT_THROW(agent.act(o, true, rng, a), InvalidArgument);
}

// --- training loop ---

env::Env pendulum() {
  env::EnvConfig config;
  config.reward = reward::RewardKind::native;
  config.observation = env::ObservationKind::plain;
  return env::Env(task::builtin_task("pendulum"), config);
}

std::string temp_dir(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() /
             ("dsrl-sac-" + name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  return dir.string();
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The progress file without its timing columns (wall_s, steps_per_s).
std::string without_timing(const std::string& csv) {
  std::stringstream in(csv), out;
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ls(line);
    std::string cell;
    while (std::getline(ls, cell, ',')) cells.push_back(cell);
    for (std::size_t i = 0; i < cells.size(); ++i)
      if (i != 1 && i != 2) out << cells[i] << ',';
    out << '\n';
  }
  return out.str();
}

TrainOptions quick_options(const std::string& dir, std::int64_t steps) {
  TrainOptions o;
  o.steps = steps;
  o.eval_every = 200;
  o.eval_points = 3;
  o.seed = 5;
  o.out_dir = dir;
  o.progress_line = 0;
  return o;
}

TEST(TrainSac, ProgressHeaderAndDeterminism) {
  const env::Env env = pendulum();
  SacConfig c = small_config();
  const std::string a = temp_dir("det-a"), b = temp_dir("det-b");
  const TrainResult ra = train_sac(env, c, quick_options(a, 400));
  c.threads = 2;  // results do not depend on the thread count
  train_sac(env, c, quick_options(b, 400));
  const std::string csv = slurp(a + "/progress.csv");
  EXPECT_EQ(csv.rfind("step,wall_s,steps_per_s,episodes,ds_rate,eval_return,", 0), 0u);
  EXPECT_EQ(without_timing(csv), without_timing(slurp(b + "/progress.csv")));
  EXPECT_EQ(ra.steps, 400);
  EXPECT_EQ(ra.updates, 300);
  EXPECT_EQ(ra.episodes, 2);
  EXPECT_TRUE(std::isfinite(ra.final_eval_return));
  const SacPolicy policy = load_sac_policy(a + "/policy.dsrl");
  EXPECT_EQ(policy.meta["step"], 400);
  const Eigen::VectorXf action = policy.act(Eigen::VectorXf::Ones(3));
  EXPECT_LE(std::abs(action(0)), 1.0f);
  std::filesystem::remove_all(a);
  std::filesystem::remove_all(b);
}

TEST(TrainSac, ResumeGivesTheRowsOfTheUninterruptedRun) {
  const env::Env env = pendulum();
  const SacConfig c = small_config();
  const std::string full = temp_dir("full"), part = temp_dir("part");
  // 300 steps: the checkpoint at 200 falls in the middle of an episode (Pendulum's is 200 long...
  // plus learning starts at 100), so the resume must rebuild an episode in flight.
  TrainOptions o = quick_options(full, 700);
  o.eval_every = 300;
  train_sac(env, c, o);
  o.out_dir = part;
  o.steps = 300;
  train_sac(env, c, o);
  o.steps = 700;
  o.resume = true;
  const TrainResult r = train_sac(env, c, o);
  EXPECT_EQ(r.steps, 700);
  EXPECT_EQ(without_timing(slurp(full + "/progress.csv")),
            without_timing(slurp(part + "/progress.csv")));
  std::filesystem::remove_all(full);
  std::filesystem::remove_all(part);
}

TEST(TrainSac, SparseCheckpointsKeepResumeExact) {
  const env::Env env = pendulum();
  const SacConfig c = small_config();
  const std::string full = temp_dir("sparse-full"), part = temp_dir("sparse-part");
  TrainOptions o = quick_options(full, 700);
  o.eval_every = 100;
  o.checkpoint_every = 250;  // rows every 100 steps, checkpoints at 300 and 600, and at the end
  EXPECT_EQ(train_sac(env, c, o).checkpoints, 3);
  EXPECT_EQ(load_sac_policy(full + "/policy.dsrl").meta["step"], 700);
  o.out_dir = part;
  o.steps = 500;  // ends between two checkpoints: the last one is still written
  EXPECT_EQ(train_sac(env, c, o).checkpoints, 2);
  EXPECT_EQ(load_sac_policy(part + "/policy.dsrl").meta["step"], 500);
  o.steps = 700;
  o.resume = true;
  train_sac(env, c, o);
  EXPECT_EQ(without_timing(slurp(full + "/progress.csv")),
            without_timing(slurp(part + "/progress.csv")));
  o.checkpoint_every = -1;
  EXPECT_THROW(train_sac(env, c, o), InvalidArgument);
  std::filesystem::remove_all(full);
  std::filesystem::remove_all(part);
}

TEST(TrainSac, RefusesCorruptAndForeignCheckpoints) {
  const env::Env env = pendulum();
  const SacConfig c = small_config();
  const std::string dir = temp_dir("corrupt");
  TrainOptions o = quick_options(dir, 200);
  train_sac(env, c, o);
  o.resume = true;
  o.steps = 400;
  TrainOptions foreign = o;
  foreign.seed = 6;
  try {
    train_sac(env, c, foreign);
    ADD_FAILURE() << "a checkpoint of another seed was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("another run"), std::string::npos) << e.what();
  }
  SacConfig wider = c;
  wider.hidden = {64, 32};
  EXPECT_THROW(train_sac(env, wider, o), Error);
  {
    std::fstream f(dir + "/policy.dsrl", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(200);
    f.put('\x7f');
  }
  try {
    train_sac(env, c, o);
    ADD_FAILURE() << "a corrupt checkpoint was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("corrupt"), std::string::npos) << e.what();
  }
  {
    std::ofstream f(dir + "/policy.dsrl", std::ios::trunc);
    f << "hello";
  }
  EXPECT_THROW(load_sac_policy(dir + "/policy.dsrl"), ParseError);
  std::filesystem::remove_all(dir);
}

TEST(TrainSac, RejectsDiscreteActionsAndBadOptions) {
  env::EnvConfig config;
  config.observation = env::ObservationKind::time;
  const env::Env chain(task::builtin_task("chain"), config);
  EXPECT_THROW(train_sac(chain, small_config(), quick_options("", 100)), InvalidArgument);
  TrainOptions bad = quick_options("", 0);
  EXPECT_THROW(train_sac(pendulum(), small_config(), bad), InvalidArgument);
}

// Short learning check: Pendulum at RLtools' network and batch sizes with a larger learning rate,
// 5000 steps (measured about -147 on seeds 0-4; at 4000 steps one seed in five is still at -470),
// against about -1200 for the random policy.
TEST(TrainSac, LearnsPendulumQuickly) {
  const env::Env env = pendulum();
  SacConfig c;
  c.hidden = {64, 64};
  c.batch_size = 100;
  c.learning_rate = 1e-3;
  double total = 0;
  for (std::uint64_t seed : {0, 1, 2}) {
    TrainOptions o;
    o.steps = 5000;
    o.eval_every = 5000;
    o.eval_points = 5;
    o.seed = seed;
    o.progress_line = 0;
    const TrainResult r = train_sac(env, c, o);
    EXPECT_GT(r.final_eval_return, -400) << "seed " << seed;
    total += r.final_eval_return;
  }
  EXPECT_GT(total / 3, -250);
}

}  // namespace
}  // namespace dsrl::agent
