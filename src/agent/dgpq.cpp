#include "dsrl/agent/dgpq.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "dsrl/agent/dgpq_theorem.h"
#include "dsrl/agent/pac.h"
#include "dsrl/core/error.h"

namespace dsrl::agent {

void DgpqConfig::validate() const {
  for (double w : feature_weights) require(std::isfinite(w), "dgpq: feature weights must be finite");
  require(std::isfinite(learner.v_max) || v_max_from_task, "dgpq: v_max must be finite");
  require(!theorem || (std::isfinite(pac_epsilon) && pac_epsilon > 0 && pac_delta > 0 &&
                       pac_delta < 1),
          "dgpq: the theorem's settings need epsilon > 0 and delta in (0, 1) (got {}, {})",
          pac_epsilon, pac_delta);
}

std::vector<double> derived_feature_weights(const env::Env& env, bool relative_to_balance) {
  const task::Task& task = env.task();
  const auto& angles = task.features().angles;
  const Vector obs_half = env.observation_scale().half_width();
  const Vector init_half = task.initial().half_width();
  std::vector<double> w;
  w.reserve(static_cast<std::size_t>(env.observation_dim()));
  for (int i = 0; i < task.state_dim(); ++i) {
    if (std::find(angles.begin(), angles.end(), i) != angles.end()) {
      w.insert(w.end(), {1.0, 1.0});  // cos, sin
      continue;
    }
    // The range a state entry takes: the limit if the task declares one, else the initial box.
    const double range = task.state_limit() ? task.state_limit()->half_width()[i]
                         : task.features().scale ? obs_half[i]
                                                 : init_half[i];
    const double unit = task.features().scale ? obs_half[i] : 1.0;
    w.push_back(range > 0.0 && std::isfinite(range) ? unit / range : 1.0);
  }
  const env::ObservationKind kind = env.config().observation;
  if (kind == env::ObservationKind::plain) return w;
  w.push_back(2.0);  // time left in [0, 1]
  if (kind == env::ObservationKind::time) return w;
  double balance = 1.0;
  if (relative_to_balance) {
    balance = 0.0;
  } else if (env.config().reward == reward::RewardKind::ds_pac) {
    const auto& r = env.config().reward_parameters;
    const double shaping = pac_bound(task, env.deadline(), r, 0.0, 0.0).v_max - r.reach_reward;
    // The observation holds the balance in units of R_reach.
    if (shaping > 0.0) balance = 2.0 * std::abs(r.reach_reward) / shaping;
  }
  while (static_cast<int>(w.size()) < env.observation_dim() - 1) w.push_back(balance);
  w.push_back(2.0);  // reached in {0, 1}
  return w;
}

std::vector<double> resolved_feature_weights(const env::Env& env, const DgpqConfig& config) {
  return config.feature_weights.empty()
             ? derived_feature_weights(env, config.relative_to_balance)
             : config.feature_weights;
}

DgpqParameters resolved_dgpq_parameters(const env::Env& env, const DgpqConfig& config) {
  require(env.discrete_actions(),
          "dgpq needs a task with a discrete action set; '{}' has continuous actions (use sac)",
          env.task().name());
  config.validate();
  require(static_cast<int>(config.feature_weights.size()) <= env.observation_dim(),
          "dgpq: {} feature weights for an observation of {} entries",
          config.feature_weights.size(), env.observation_dim());
  DgpqParameters p = config.learner;
  if (config.v_max_from_task) {
    const auto& rewards = env.config().reward_parameters;
    p.v_max = config.relative_to_balance
                  ? rewards.reach_reward
                  : pac_bound(env.task(), env.deadline(), rewards, 0.0, 0.0).v_max;
  }
  if (config.theorem) {
    require(env.config().reward == reward::RewardKind::ds_pac,
            "dgpq: the theorem's settings need the ds-pac reward (its value range)");
    const DgpqTheorem t =
        dgpq_theorem(dgpq_theorem_input(env, config, config.pac_epsilon, config.pac_delta));
    p.epsilon1 = t.epsilon1;
    p.variance_tolerance = t.sigma2_tol;
  }
  return p;
}

namespace {

// Terminal samples kept per action for the Lipschitz check: one per episode, enough for any study
// here, and a bound on what a checkpoint may claim.
constexpr std::size_t kMaxTerminalSamples = 4096;

DgpqConfig with_weights(const env::Env& env, const DgpqConfig& config) {
  DgpqConfig c = config;
  c.feature_weights = resolved_feature_weights(env, config);
  return c;
}

void weigh(const std::vector<double>& weights, Eigen::Ref<Vector> x) {
  const int n = static_cast<int>(weights.size());
  for (int i = 0; i < n; ++i) x[i] *= weights[i];
}

}  // namespace

DgpqGreedyPolicy::DgpqGreedyPolicy(const std::vector<LipschitzEnvelope>& envelopes,
                                   std::vector<double> feature_weights, std::uint64_t tie_seed)
    : envelopes_(envelopes),
      weights_(std::move(feature_weights)),
      rng_(tie_seed),
      ties_(envelopes.size()) {
  require(!envelopes.empty(), "dgpq policy: no envelopes");
  x_.resize(envelopes.front().input_dim());
}

void DgpqGreedyPolicy::act(const Eigen::Ref<const Matrix>& observations,
                           Eigen::Ref<Matrix> actions) {
  require(observations.rows() == x_.size() && actions.rows() == 1 &&
              actions.cols() == observations.cols(),
          "dgpq policy: {}x{} observations and {}x{} actions do not fit a learner of {} inputs",
          observations.rows(), observations.cols(), actions.rows(), actions.cols(), x_.size());
  for (Eigen::Index j = 0; j < observations.cols(); ++j) {
    x_ = observations.col(j);
    weigh(weights_, x_);
    actions(0, j) = greedy_envelope_action(envelopes_, x_, rng_, ties_);
  }
}

DgpqLearner::DgpqLearner(const env::Env& env, const DgpqConfig& config, std::uint64_t seed)
    : env_(env),
      config_(with_weights(env, config)),
      dgpq_(env.observation_dim(), env.num_actions(), resolved_dgpq_parameters(env, config)),
      rng_(seed),
      x_(env.observation_dim()),
      x_next_(env.observation_dim()) {
  episode_s0_ = Vector::Zero(env_.task().state_dim());
  episode_actions_.reserve(static_cast<std::size_t>(env_.deadline()));
  const auto& rewards = env_.config().reward_parameters;
  v_min_ = config_.relative_to_balance
               ? rewards.fail_reward
               : pac_bound(env_.task(), env_.deadline(), rewards, 0.0, 0.0).v_min;
  terminal_samples_.resize(static_cast<std::size_t>(env_.num_actions()));
}

void DgpqLearner::features(Eigen::Ref<Vector> out) const {
  out = env_.observation();
  weigh(config_.feature_weights, out);
}

void DgpqLearner::step() {
  if (!in_episode_) {
    env_.reset(rng_);
    episode_s0_ = env_.state();
    episode_actions_.clear();
    in_episode_ = true;
  }
  features(x_);
  const int action = dgpq_.greedy_action(x_, rng_);
  const double balance_before = env_.balance();
  const env::StepResult result = env_.step(action);
  episode_actions_.push_back(action);
  features(x_next_);
  // U = Q + b: r + b_{t-1} - b_t telescopes to the return; at the end the remaining balance is
  // added back so that the sum is the return exactly whatever the reward leaves in it.
  const double reward = !config_.relative_to_balance ? result.reward
                        : result.terminated          ? result.reward + balance_before
                                                     : result.reward + balance_before - env_.balance();
  // A truncation (the clock, on observations without time) bootstraps; a termination does not.
  dgpq_.observe(x_, action, reward, x_next_, result.terminated);
  episode_return_ += reward;
  if (result.terminated) note_terminal(action, reward);
  ++counters_.steps;
  counters_.episode_ended = result.done();
  if (result.done()) {
    ++counters_.episodes;
    in_episode_ = false;
    const double v_max = dgpq_.parameters().v_max;
    // gamma = 1 sums to the episode's value; under discounting the check is not exact, skip it.
    if (dgpq_.parameters().gamma == 1.0 &&
        (episode_return_ < v_min_ - 1e-9 || episode_return_ > v_max + 1e-9))
      ++value_range_violations_;
    episode_return_ = 0.0;
  }
}

void DgpqLearner::note_terminal(int action, double reward) {
  // Q*(x, a) = r at a terminal step; pairs of one action bound Q*'s Lipschitz constant below.
  auto& samples = terminal_samples_[static_cast<std::size_t>(action)];
  for (const auto& [x, r] : samples) {
    const double d = (x - x_).norm();
    if (d > 0.0) lipschitz_lower_bound_ = std::max(lipschitz_lower_bound_, std::abs(r - reward) / d);
  }
  if (samples.size() < kMaxTerminalSamples) samples.emplace_back(x_, reward);
}

env::PolicyFactory DgpqLearner::policy() const {
  const std::vector<LipschitzEnvelope>* envelopes = &dgpq_.envelopes();
  const std::vector<double> weights = config_.feature_weights;
  return [envelopes, weights]() -> std::unique_ptr<env::Policy> {
    return std::make_unique<DgpqGreedyPolicy>(*envelopes, weights, kDgpqTieSeed);
  };
}

std::vector<Metric> DgpqLearner::take_metrics() {
  return {{"delayed_updates", static_cast<double>(dgpq_.delayed_updates())},
          {"envelope_points", static_cast<double>(dgpq_.envelope_points())},
          {"lipschitz_lower_bound", lipschitz_lower_bound_},
          {"value_range_violations", static_cast<double>(value_range_violations_)}};
}

void DgpqLearner::save(ArchiveWriter& out) const {
  out.put(counters_.steps);
  out.put(counters_.episodes);
  out.put<std::uint8_t>(counters_.episode_ended ? 1 : 0);
  out.put_rng(rng_);
  dgpq_.save(out);
  out.put<std::uint8_t>(in_episode_ ? 1 : 0);
  out.put_array(episode_s0_.data(), static_cast<std::size_t>(episode_s0_.size()));
  out.put_array(episode_actions_);
  out.put(episode_return_);
  out.put(value_range_violations_);
  out.put(lipschitz_lower_bound_);
  for (const auto& samples : terminal_samples_) {
    out.put<std::int64_t>(static_cast<std::int64_t>(samples.size()));
    for (const auto& [x, r] : samples) {
      out.put_array(x.data(), static_cast<std::size_t>(x.size()));
      out.put(r);
    }
  }
}

void DgpqLearner::load(ArchiveReader& in) {
  counters_.steps = in.get<std::int64_t>("steps");
  counters_.episodes = in.get<std::int64_t>("episodes");
  counters_.episode_ended = in.get<std::uint8_t>("episode ended") != 0;
  if (counters_.steps < 0 || counters_.episodes < 0) in.fail("steps", "is negative");
  in.get_rng(rng_, "generator");
  dgpq_.load(in);
  in_episode_ = in.get<std::uint8_t>("in episode") != 0;
  in.get_array(episode_s0_.data(), static_cast<std::size_t>(episode_s0_.size()), "episode start");
  episode_actions_ = in.get_vector<int>("episode actions", std::uint64_t{1} << 28);
  episode_return_ = in.get<double>("episode return");
  value_range_violations_ = in.get<std::int64_t>("value range violations");
  lipschitz_lower_bound_ = in.get<double>("lipschitz lower bound");
  for (auto& samples : terminal_samples_) {
    const auto n = in.get<std::int64_t>("terminal samples");
    if (n < 0 || n > static_cast<std::int64_t>(kMaxTerminalSamples)) in.fail("terminal samples", fmt::format("count {}", n));
    samples.assign(static_cast<std::size_t>(n), {Vector::Zero(x_.size()), 0.0});
    for (auto& [x, r] : samples) {
      in.get_array(x.data(), static_cast<std::size_t>(x.size()), "terminal sample");
      r = in.get<double>("terminal sample value");
    }
  }
  if (!in_episode_) return;
  env_.reset(episode_s0_);
  for (int a : episode_actions_) {
    if (env_.episode_done()) in.fail("episode actions", "outlast the episode");
    if (a < 0 || a >= env_.num_actions()) in.fail("episode actions", "holds an unknown action");
    env_.step(a);
  }
  if (env_.episode_done()) in.fail("episode actions", "end the episode");
}

void DgpqLearner::save_policy(ArchiveWriter& out) const {
  out.put<std::int32_t>(dgpq_.num_actions());
  for (const auto& e : dgpq_.envelopes()) e.save(out);
  out.put_array(config_.feature_weights);
}

DgpqPolicyParameters read_dgpq_policy(ArchiveReader& in) {
  const auto actions = in.get<std::int32_t>("actions");
  if (actions < 1 || actions > (1 << 16)) in.fail("actions", fmt::format("is {}", actions));
  DgpqPolicyParameters p;
  for (int a = 0; a < actions; ++a) {
    p.envelopes.push_back(LipschitzEnvelope::read(in));
    if (p.envelopes.back().input_dim() != p.envelopes.front().input_dim())
      in.fail("envelope dimension", "differs between actions");
  }
  p.feature_weights = in.get_vector<double>("feature weights", 1 << 20);
  if (static_cast<int>(p.feature_weights.size()) > p.envelopes.front().input_dim())
    in.fail("feature weights", "are more than the inputs");
  return p;
}

}  // namespace dsrl::agent
