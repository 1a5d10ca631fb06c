#include "dsrl/agent/dgpq.h"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>

#include "dsrl/core/error.h"

namespace dsrl::agent {

double max_distance_to_point(const Box& box, const Eigen::Ref<const Vector>& point) {
  require(box.dim() == point.size(),
          fmt::format("max_distance_to_point: box has dimension {}, point {}", box.dim(),
                      point.size()));
  // The distance is convex, so its maximum over a box is at a corner; coordinates separate.
  double sum = 0.0;
  for (int i = 0; i < box.dim(); ++i) {
    const double far = std::max(std::abs(box.low()[i] - point[i]), std::abs(box.high()[i] - point[i]));
    sum += far * far;
  }
  return std::sqrt(sum);
}

PacBound pac_bound(const task::Task& task, int deadline, const reward::RewardParameters& rewards,
                   double epsilon, double delta) {
  require(std::isfinite(epsilon) && epsilon >= 0.0,
          fmt::format("pac_bound: epsilon must be >= 0, got {}", epsilon));
  require(delta >= 0.0 && delta <= 1.0, fmt::format("pac_bound: delta must be in [0, 1], got {}", delta));
  require(deadline >= 1, fmt::format("pac_bound: deadline must be >= 1, got {}", deadline));
  require(rewards.reach_reward > rewards.fail_reward,
          fmt::format("pac_bound: the reach reward ({}) must exceed the fail reward ({})",
                      rewards.reach_reward, rewards.fail_reward));
  PacBound b;
  b.epsilon = epsilon;
  b.delta = delta;
  b.r_fr = rewards.reach_reward;
  b.r_nr = rewards.fail_reward;
  b.epsilon_ds = epsilon / (b.r_fr - b.r_nr);
  b.d_max = max_distance_to_point(task.initial(), task.target().center());
  b.mu = task.target().reach_threshold();
  b.deadline = deadline;
  b.v_min = b.r_nr;
  b.v_max = b.r_fr + std::max(0.0, b.d_max - b.mu) * (deadline - 1);
  return b;
}

void DgpqConfig::validate() const {
  require(eval_every >= 1, fmt::format("dgpq: eval_every must be >= 1, got {}", eval_every));
  require(eval_points >= 1 || !eval_states.empty(),
          fmt::format("dgpq: eval_points must be >= 1, got {}", eval_points));
  for (double w : feature_weights) {
    require(std::isfinite(w), "dgpq: feature weights must be finite");
  }
  require(std::isfinite(learner.v_max) || v_max_from_task, "dgpq: v_max must be finite");
}

DgpqConfig default_dgpq_config() {
  // Tuned on dcmotor-discrete / ds-pac / rmdp-compact (docs/DGPQ.md): exact U-form, gamma = 1, a
  // narrow kernel, a small Lipschitz constant so that one failure lowers Q̂ over a wide region, and
  // the current's feature shrunk (it ranges over +-5, ten times the angle's scaled range).
  DgpqConfig c;
  c.relative_to_balance = true;
  c.learner.epsilon1 = 0.025;
  c.learner.lipschitz = 2.0;
  c.learner.variance_tolerance = 0.3;
  c.learner.gamma = 1.0;
  c.learner.gp.length_scale = 0.03;
  c.learner.gp.signal_variance = 1.0;
  c.learner.gp.noise_variance = 0.1;
  c.learner.gp.budget = 100;
  c.feature_weights = {1.0, 1.0, 0.05, 0.3, 0.0, 1.0};  // theta, omega, i, time left, balance, K
  return c;
}

DgpqConfig default_dgpq_config(const env::Env& env) {
  DgpqConfig c = default_dgpq_config();
  if (env.task().name() != "dcmotor-discrete" ||
      env.config().observation != env::ObservationKind::rmdp_compact)
    c.feature_weights.clear();
  return c;
}

std::vector<Vector> dgpq_eval_states(const task::Task& task, const DgpqConfig& config) {
  if (!config.eval_states.empty()) {
    for (const Vector& s : config.eval_states) {
      require(s.size() == task.state_dim(),
              fmt::format("dgpq: an evaluation state has {} entries, the task's state {}", s.size(),
                          task.state_dim()));
    }
    return config.eval_states;
  }
  Rng rng(config.eval_seed);
  std::vector<Vector> states(config.eval_points, Vector(task.state_dim()));
  for (Vector& s : states) task.initial().sample(rng, s);
  return states;
}

namespace {

DgpqParameters resolved_parameters(const env::Env& env, const DgpqConfig& config) {
  require(env.discrete_actions(),
          fmt::format("dgpq needs a task with discrete actions; '{}' has continuous ones",
                      env.task().name()));
  config.validate();
  require(static_cast<int>(config.feature_weights.size()) <= env.observation_dim(),
          fmt::format("dgpq: {} feature weights for an observation of {} entries",
                      config.feature_weights.size(), env.observation_dim()));
  DgpqParameters p = config.learner;
  if (config.v_max_from_task) {
    const auto& rewards = env.config().reward_parameters;
    p.v_max = config.relative_to_balance
                  ? rewards.reach_reward
                  : pac_bound(env.task(), env.deadline(), rewards, 0.0, 0.0).v_max;
  }
  return p;
}

}  // namespace

DgpqAgent::DgpqAgent(const env::Env& env, const DgpqConfig& config)
    : config_(config),
      learner_(env.observation_dim(), env.num_actions(), resolved_parameters(env, config)),
      x_(env.observation_dim()),
      x_next_(env.observation_dim()) {}

void DgpqAgent::features(const env::Env& env, Eigen::Ref<Vector> out) const {
  const Vector& obs = env.observation();
  DSRL_ASSERT(out.size() == obs.size());
  out = obs;
  const int n = static_cast<int>(config_.feature_weights.size());
  for (int i = 0; i < n; ++i) out[i] *= config_.feature_weights[i];
}

int DgpqAgent::act(const env::Env& env, Rng& rng) {
  features(env, x_);
  return learner_.greedy_action(x_, rng);
}

int DgpqAgent::train_episode(env::Env& env, Rng& rng) {
  features(env, x_);
  int steps = 0;
  while (!env.episode_done()) {
    const int action = learner_.greedy_action(x_, rng);
    const double balance_before = env.balance();
    const env::StepResult result = env.step(action);
    ++steps;
    features(env, x_next_);
    // U = Q + b: r + b_{t-1} - b_t telescopes to the return; at the end the remaining balance is
    // added back so that the sum is the return exactly whatever the reward leaves in it.
    const double reward =
        !config_.relative_to_balance ? result.reward
        : result.terminated          ? result.reward + balance_before
                                     : result.reward + balance_before - env.balance();
    // A truncation (the clock, on observations without time) bootstraps; a termination does not.
    learner_.observe(x_, action, reward, x_next_, result.terminated);
    x_.swap(x_next_);
  }
  return steps;
}

namespace {

DgpqEvalRow evaluate(DgpqAgent& agent, env::Env& env, const std::vector<Vector>& states,
                     std::uint64_t seed) {
  // Ties at evaluation are broken by their own stream, so that evaluating does not change training.
  Rng rng(seed);
  DgpqEvalRow row;
  int safe = 0;
  double total = 0.0;
  double to_reach = 0.0;
  for (const Vector& s0 : states) {
    env.reset(s0);
    bool reached = false;
    while (!env.episode_done()) {
      const double r = env.step(agent.act(env, rng)).reward;
      total += r;
      if (!reached) to_reach += r;
      reached = env.reached();
    }
    if (env.summary().deadline_safe) ++safe;
  }
  const double n = static_cast<double>(states.size());
  row.ds_rate = safe / n;
  row.mean_return = total / n;
  row.mean_return_to_reach = to_reach / n;
  int points = 0;
  for (int a = 0; a < agent.learner().num_actions(); ++a) points += agent.learner().envelope(a).size();
  row.envelope_points = points;
  row.delayed_updates = agent.learner().delayed_updates();
  return row;
}

}  // namespace

DgpqTrainResult train_dgpq(const env::Env& env_template, const DgpqConfig& config, int episodes,
                           Rng& rng, const DgpqProgress& progress) {
  require(episodes >= 1, fmt::format("train_dgpq: episodes must be >= 1, got {}", episodes));
  const auto start = std::chrono::steady_clock::now();
  env::Env env(env_template);
  env::Env eval_env(env_template);
  DgpqAgent agent(env, config);
  const std::vector<Vector> states = dgpq_eval_states(env.task(), config);
  DgpqTrainResult result;
  for (int episode = 1; episode <= episodes; ++episode) {
    env.reset(rng);
    result.steps += agent.train_episode(env, rng);
    result.episodes = episode;
    if (episode % config.eval_every != 0 && episode != episodes) continue;
    DgpqEvalRow row = evaluate(agent, eval_env, states, config.eval_seed ^ 0x5bd1e995ULL);
    row.episode = episode;
    row.steps = result.steps;
    row.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (row.ds_rate > result.peak_ds_rate || result.rows.empty()) {
      result.peak_ds_rate = row.ds_rate;
      result.episodes_to_peak = episode;
    }
    result.final_ds_rate = row.ds_rate;
    result.rows.push_back(row);
    if (progress) progress(row);
  }
  result.delayed_updates = agent.learner().delayed_updates();
  result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

void write_dgpq_progress_csv(const std::string& path, const DgpqTrainResult& result) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "w"), &std::fclose);
  if (!file) throw Error(fmt::format("cannot write '{}'", path));
  std::fputs("episode,steps,ds_rate,mean_return,mean_return_to_reach,delayed_updates,envelope_points,wall_s\n",
             file.get());
  for (const DgpqEvalRow& r : result.rows) {
    std::fprintf(file.get(), "%d,%lld,%.6f,%.6f,%.6f,%lld,%d,%.3f\n", r.episode,
                 static_cast<long long>(r.steps), r.ds_rate, r.mean_return, r.mean_return_to_reach,
                 static_cast<long long>(r.delayed_updates), r.envelope_points, r.wall_s);
  }
}

}  // namespace dsrl::agent
