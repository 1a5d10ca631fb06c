#include "dsrl/agent/sac.h"

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <span>
#include <thread>

#include "dsrl/core/error.h"
#include "dsrl/nn/denormals.h"

namespace dsrl::agent {

void SacConfig::validate() const {
  require(!hidden.empty(), "sac: hidden must list at least one layer size");
  for (int h : hidden) require(h >= 1, "sac: hidden layer sizes must be >= 1, got {}", h);
  require(batch_size >= 1, "sac: batch must be >= 1, got {}", batch_size);
  require(buffer_size >= 1, "sac: buffer-size must be >= 1, got {}", buffer_size);
  require(learning_starts >= 0, "sac: learning-starts must be >= 0, got {}",
          learning_starts);
  require(learning_rate > 0 && std::isfinite(learning_rate),
          "sac: learning-rate must be > 0, got {}", learning_rate);
  require(gamma >= 0 && gamma <= 1, "sac: gamma must be in [0, 1], got {}", gamma);
  require(tau >= 0 && tau <= 1, "sac: tau must be in [0, 1], got {}", tau);
  require(train_freq >= 1, "sac: train-freq must be >= 1, got {}", train_freq);
  require(gradient_steps >= 0, "sac: gradient-steps must be >= 0, got {}", gradient_steps);
  require(initial_ent_coef > 0 && std::isfinite(initial_ent_coef),
          "sac: ent-coef must be > 0, got {}", initial_ent_coef);
  require(!target_entropy || std::isfinite(*target_entropy),
          "sac: target-entropy must be finite");
  require(threads == 1 || threads == 2, "sac: threads must be 1 or 2, got {}", threads);
  require(demo_share >= 0 && demo_share < 1, "sac: demo-share must be in [0, 1), got {}",
          demo_share);
  require(bc_weight >= 0 && std::isfinite(bc_weight), "sac: bc-weight must be >= 0, got {}",
          bc_weight);
}

ReplayBuffer::ReplayBuffer(int obs_dim, int act_dim, std::int64_t capacity) : capacity_(capacity) {
  require(obs_dim >= 1 && act_dim >= 1,
          "ReplayBuffer: dimensions must be >= 1, got {} and {}", obs_dim, act_dim);
  require(capacity >= 1, "ReplayBuffer: capacity must be >= 1, got {}", capacity);
  // Left uninitialised on purpose: pages of a large buffer are touched only once used.
  obs_.resize(obs_dim, capacity);
  act_.resize(act_dim, capacity);
  next_obs_.resize(obs_dim, capacity);
  rew_.resize(capacity);
  done_.resize(capacity);
}

void ReplayBuffer::add(const Eigen::Ref<const Eigen::VectorXf>& obs,
                       const Eigen::Ref<const Eigen::VectorXf>& action, float reward,
                       const Eigen::Ref<const Eigen::VectorXf>& next_obs, bool terminated) {
  require(
      obs.size() == obs_.rows() && next_obs.size() == obs_.rows() && action.size() == act_.rows(),
      "ReplayBuffer::add: expected observations of {} and actions of {} entries", obs_.rows(),
      act_.rows());
  obs_.col(pos_) = obs;
  act_.col(pos_) = action;
  next_obs_.col(pos_) = next_obs;
  rew_(pos_) = reward;
  done_(pos_) = terminated ? 1.0f : 0.0f;
  pos_ = (pos_ + 1) % capacity_;
  size_ = std::min(size_ + 1, capacity_);
}

void ReplayBuffer::set_size_position(std::int64_t size, std::int64_t position) {
  require(size >= 0 && size <= capacity_ && position >= 0 && position < capacity_ &&
              (size == capacity_ || position == size),
          "ReplayBuffer: size {} / position {} do not fit capacity {}", size, position,
          capacity_);
  size_ = size;
  pos_ = position;
}

// A second thread that runs critic 1's half of each critic phase while the caller runs critic 0's.
// The halves touch disjoint buffers, so the result is the same as running them in turn.
struct SacAgent::Parallel {
  explicit Parallel(SacAgent* agent) : agent(agent), worker([this] { loop(); }) {}
  ~Parallel() {
    {
      std::lock_guard lock(mutex);
      stop = true;
      ++posted;
    }
    wake.notify_one();
    worker.join();
  }
  void run(bool with_params) {
    {
      std::lock_guard lock(mutex);
      job_with_params = with_params;
      ++posted;
    }
    wake.notify_one();
    agent->critic_pass(0, with_params);
    std::unique_lock lock(mutex);
    finished.wait(lock, [this] { return completed == posted; });
  }
  void loop() {
    const nn::ScopedFlushDenormals flush;  // this thread does network work only
    std::int64_t seen = 0;
    for (;;) {
      bool with_params = false;
      {
        std::unique_lock lock(mutex);
        wake.wait(lock, [&] { return posted != seen; });
        seen = posted;
        if (stop) return;
        with_params = job_with_params;
      }
      agent->critic_pass(1, with_params);
      {
        std::lock_guard lock(mutex);
        completed = seen;
      }
      finished.notify_one();
    }
  }

  SacAgent* agent;
  std::mutex mutex;
  std::condition_variable wake, finished;
  std::int64_t posted = 0, completed = 0;
  bool job_with_params = false;
  bool stop = false;
  std::thread worker;
};

namespace {
std::vector<int> critic_hidden(const SacConfig& c) { return c.hidden; }
}  // namespace

SacAgent::SacAgent(int obs_dim, int act_dim, const SacConfig& config, Rng& rng)
    : obs_dim_(obs_dim),
      act_dim_(act_dim),
      config_((config.validate(), config)),
      target_entropy_(static_cast<float>(config.target_entropy.value_or(-double(act_dim)))),
      actor_(obs_dim, config.hidden, 2 * act_dim),
      q1_(obs_dim + act_dim, critic_hidden(config), 1),
      q2_(obs_dim + act_dim, critic_hidden(config), 1),
      q1_target_(q1_),
      q2_target_(q2_),
      actor_opt_(actor_.num_params(), {.lr = config.learning_rate}),
      q1_opt_(q1_.num_params(), {.lr = config.learning_rate}),
      q2_opt_(q2_.num_params(), {.lr = config.learning_rate}),
      alpha_opt_(1, {.lr = config.learning_rate}),
      log_alpha_(static_cast<float>(std::log(config.initial_ent_coef))),
      actor_batch_(actor_, config.batch_size),
      actor_next_batch_(actor_, config.batch_size),
      q_batch_{nn::MlpBatch<float>(q1_, config.batch_size),
               nn::MlpBatch<float>(q2_, config.batch_size)},
      q_target_batch_{nn::MlpBatch<float>(q1_, config.batch_size),
                      nn::MlpBatch<float>(q2_, config.batch_size)},
      dist_(act_dim, config.batch_size),
      next_dist_(act_dim, config.batch_size),
      act_batch_(actor_, 1),
      act_dist_(act_dim, 1) {
  require(obs_dim >= 1 && act_dim >= 1, "SacAgent: dimensions must be >= 1, got {} and {}",
          obs_dim, act_dim);
  // SB3 builds actor then critic (each critic in turn), the targets being copies of the critics.
  actor_.init_default(rng);
  q1_.init_default(rng);
  q2_.init_default(rng);
  q1_target_ = q1_;
  q2_target_ = q2_;
  const int b = config.batch_size;
  obs_.setZero(obs_dim, b);
  next_obs_.setZero(obs_dim, b);
  act_.setZero(act_dim, b);
  noise_.setZero(act_dim, b);
  next_noise_.setZero(act_dim, b);
  d_action_.setZero(act_dim, b);
  rew_.setZero(b);
  done_.setZero(b);
  target_.setZero(b);
  d_log_prob_.setZero(b);
  q_demo_.setZero(b);
  actor_grad_.assign(actor_.num_params(), 0.0f);
  q_grad_[0].assign(q1_.num_params(), 0.0f);
  q_grad_[1].assign(q2_.num_params(), 0.0f);
  indices_.assign(b, 0);
  act_noise_.setZero(act_dim, 1);
  const Eigen::Index pairs = (Eigen::Index(act_dim) * b + 1) / 2;
  u1_.setZero(pairs);
  u2_.setZero(pairs);
  radius_.setZero(pairs);
  if (config.threads == 2) parallel_ = new Parallel(this);
}

SacAgent::~SacAgent() { delete parallel_; }

void SacAgent::set_target_entropy(double target) {
  require(std::isfinite(target), "sac: target entropy must be finite, got {}", target);
  target_entropy_ = static_cast<float>(target);
}

double SacAgent::ent_coef() const { return std::exp(static_cast<double>(log_alpha_)); }

void SacAgent::act(const Eigen::Ref<const Eigen::VectorXf>& obs, bool deterministic, Rng& rng,
                   Eigen::Ref<Eigen::VectorXf> action) {
  require(obs.size() == obs_dim_ && action.size() == act_dim_,
          "SacAgent::act: expected an observation of {} and an action of {} entries, got {} "
          "and {}",
          obs_dim_, act_dim_, obs.size(), action.size());
  act_batch_.input().col(0) = obs;
  nn::forward(actor_, act_batch_);
  if (deterministic) {
    nn::SquashedGaussian<float>::mean_action(act_batch_.output(), action);
    return;
  }
  for (int i = 0; i < act_dim_; ++i) act_noise_(i, 0) = static_cast<float>(rng.normal());
  act_dist_.sample(act_batch_.output(), act_noise_);
  action = act_dist_.action().col(0);
}

// Standard normals into out (column-major order) by Box-Muller in float, vectorised by Eigen: two
// 24-bit uniforms from each 64-bit draw. Float precision is ample for exploration noise, and the
// stream is a fixed function of rng's, so runs stay reproducible.
void SacAgent::fill_normal(Rng& rng, Matrix& out) {
  const Eigen::Index n = out.size(), pairs = (n + 1) / 2;
  for (Eigen::Index i = 0; i < pairs; ++i) {
    const std::uint64_t bits = rng();
    u1_(i) = static_cast<float>((bits >> 40) + 1) * 0x1.0p-24f;  // (0, 1]: log is finite
    u2_(i) = static_cast<float>((bits >> 16) & 0xFFFFFF) * 0x1.0p-24f;
  }
  auto u1 = u1_.head(pairs), u2 = u2_.head(pairs);
  radius_.head(pairs) = (-2.0f * u1.log()).sqrt();
  u2 *= 6.28318530717958647692f;
  Eigen::Map<Eigen::ArrayXf> flat(out.data(), n);
  const Eigen::Index half = n / 2;
  flat.head(half) = radius_.head(half) * u2.head(half).cos();
  flat.tail(n - half) = radius_.head(n - half) * u2.head(n - half).sin();
}

// Columns [0, demo_columns) from the demonstrations, the rest from the replay buffer.
void SacAgent::gather(const ReplayBuffer& buffer, const ReplayBuffer* demos, int demo_columns,
                      Rng& rng) {
  const int b = config_.batch_size;
  const auto size = static_cast<std::uint64_t>(buffer.size());
  if (demo_columns > 0) {
    const auto demo_size = static_cast<std::uint64_t>(demos->size());
    for (int j = 0; j < demo_columns; ++j)
      indices_[j] = static_cast<std::int64_t>(rng.uniform_index(demo_size));
  }
  for (int j = demo_columns; j < b; ++j)
    indices_[j] = static_cast<std::int64_t>(rng.uniform_index(size));
  for (int j = 0; j < b; ++j) {
    const ReplayBuffer& from = j < demo_columns ? *demos : buffer;
    const float* obs = from.obs().data();
    const float* act = from.actions().data();
    const float* next = from.next_obs().data();
    const std::int64_t i = indices_[j];
    std::copy_n(obs + i * obs_dim_, obs_dim_, obs_.data() + std::int64_t(j) * obs_dim_);
    std::copy_n(act + i * act_dim_, act_dim_, act_.data() + std::int64_t(j) * act_dim_);
    std::copy_n(next + i * obs_dim_, obs_dim_, next_obs_.data() + std::int64_t(j) * obs_dim_);
    rew_(j) = from.rewards()(i);
    done_(j) = from.terminated()(i);
  }
  fill_normal(rng, noise_);
  fill_normal(rng, next_noise_);
}

// Critic k's share of the current phase. with_params selects, in the actor phase, the backward
// pass (input gradient) instead of the forward pass.
void SacAgent::critic_pass(int k, bool with_params) {
  nn::Mlp<float>& q = k == 0 ? q1_ : q2_;
  const float inv_b = 1.0f / static_cast<float>(config_.batch_size);
  switch (phase_) {
    case Phase::target: {
      auto& batch = q_target_batch_[k];
      batch.input().topRows(obs_dim_) = next_obs_;
      batch.input().bottomRows(act_dim_) = next_dist_.action();
      nn::forward(k == 0 ? q1_target_ : q2_target_, batch);
      break;
    }
    case Phase::critic: {
      auto& batch = q_batch_[k];
      batch.input().topRows(obs_dim_) = obs_;
      batch.input().bottomRows(act_dim_) = act_;
      nn::forward(q, batch);
      batch.output_grad() = (batch.output().row(0) - target_.transpose()) * inv_b;
      std::fill(q_grad_[k].begin(), q_grad_[k].end(), 0.0f);
      nn::backward(q, batch, q_grad_[k].data());
      (k == 0 ? q1_opt_ : q2_opt_).step(q.params(), q_grad_[k]);
      break;
    }
    case Phase::actor: {
      auto& batch = q_batch_[k];
      if (!with_params) {
        batch.input().topRows(obs_dim_) = obs_;
        batch.input().bottomRows(act_dim_) = dist_.action();
        nn::forward(q, batch);
      } else {
        nn::backward<float>(q, batch, nullptr, obs_dim_, obs_dim_ + act_dim_);
      }
      break;
    }
  }
}

SacLosses SacAgent::update(const ReplayBuffer& buffer, Rng& rng,
                           const ReplayBuffer* demonstrations) {
  require(buffer.size() > 0, "SacAgent::update: the replay buffer is empty");
  require(buffer.obs_dim() == obs_dim_ && buffer.act_dim() == act_dim_,
          "SacAgent::update: buffer dimensions {}/{} differ from the agent's {}/{}",
          buffer.obs_dim(), buffer.act_dim(), obs_dim_, act_dim_);
  require(demonstrations == nullptr ||
              (demonstrations->obs_dim() == obs_dim_ && demonstrations->act_dim() == act_dim_),
          "SacAgent::update: the demonstrations' dimensions differ from the agent's");
  const int demo_columns =
      demonstrations != nullptr && demonstrations->size() > 0
          ? static_cast<int>(std::lround(config_.demo_share * config_.batch_size))
          : 0;
  const nn::ScopedFlushDenormals flush;
  const int b = config_.batch_size;
  const float inv_b = 1.0f / static_cast<float>(b);
  auto both = [this](Phase phase, bool flag) {
    phase_ = phase;
    if (parallel_ != nullptr) {
      parallel_->run(flag);
    } else {
      critic_pass(0, flag);
      critic_pass(1, flag);
    }
  };
  SacLosses losses;
  gather(buffer, demonstrations, demo_columns, rng);

  actor_batch_.input() = obs_;
  nn::forward(actor_, actor_batch_);
  dist_.sample(actor_batch_.output(), noise_);
  const Eigen::VectorXf& log_prob = dist_.log_prob();

  // alpha is read before its own step, as SB3 does.
  const float alpha = std::exp(log_alpha_);
  const float mean_entropy_gap = log_prob.mean() + target_entropy_;
  losses.ent_coef = alpha;
  losses.ent_coef_loss = -static_cast<double>(log_alpha_) * mean_entropy_gap;
  if (config_.learn_ent_coef) {
    const float grad = -mean_entropy_gap;
    alpha_opt_.step(std::span<float>(&log_alpha_, 1), std::span<const float>(&grad, 1));
  }

  // Targets, once per update.
  actor_next_batch_.input() = next_obs_;
  nn::forward(actor_, actor_next_batch_);
  next_dist_.sample(actor_next_batch_.output(), next_noise_);
  both(Phase::target, false);
  const float gamma = static_cast<float>(config_.gamma);
  target_ = rew_.array() + gamma * (1.0f - done_.array()) *
                               (q_target_batch_[0].output().row(0).transpose().array().min(
                                    q_target_batch_[1].output().row(0).transpose().array()) -
                                alpha * next_dist_.log_prob().array());

  both(Phase::critic, true);
  {
    const double mse1 = (q_batch_[0].output().row(0).transpose() - target_).squaredNorm() * inv_b;
    const double mse2 = (q_batch_[1].output().row(0).transpose() - target_).squaredNorm() * inv_b;
    losses.critic_loss = 0.5 * (mse1 + mse2);
  }
  for (int j = 0; j < demo_columns; ++j)
    q_demo_(j) = std::min(q_batch_[0].output()(0, j), q_batch_[1].output()(0, j));

  // Actor: min over the updated critics; the gradient flows into the smaller one only.
  both(Phase::actor, false);
  double actor_loss = 0.0;
  auto& g1 = q_batch_[0].output_grad();
  auto& g2 = q_batch_[1].output_grad();
  for (int j = 0; j < b; ++j) {
    const float v1 = q_batch_[0].output()(0, j), v2 = q_batch_[1].output()(0, j);
    const bool first = v1 <= v2;
    g1(0, j) = first ? -inv_b : 0.0f;
    g2(0, j) = first ? 0.0f : -inv_b;
    actor_loss += alpha * log_prob(j) - (first ? v1 : v2);
  }
  losses.actor_loss = actor_loss / b;
  both(Phase::actor, true);
  d_action_ =
      q_batch_[0].input_grad().bottomRows(act_dim_) + q_batch_[1].input_grad().bottomRows(act_dim_);
  d_log_prob_.setConstant(alpha * inv_b);
  dist_.backward(&d_action_, d_log_prob_, actor_batch_.output_grad());
  if (demo_columns > 0 && config_.bc_weight > 0) {
    // d/dmu of bc_weight/b ||tanh(mu) - a_demo||^2 on the columns the Q-filter keeps.
    const float w = static_cast<float>(config_.bc_weight) * inv_b;
    double bc = 0.0;
    int kept = 0;
    for (int j = 0; j < demo_columns; ++j) {
      const float q_pi = std::min(q_batch_[0].output()(0, j), q_batch_[1].output()(0, j));
      if (!(q_demo_(j) > q_pi)) continue;
      ++kept;
      for (int i = 0; i < act_dim_; ++i) {
        const float mean = std::tanh(actor_batch_.output()(i, j));
        const float gap = mean - act_(i, j);
        bc += static_cast<double>(w) * gap * gap;
        actor_batch_.output_grad()(i, j) += 2.0f * w * gap * (1.0f - mean * mean);
      }
    }
    losses.bc_loss = bc;
    losses.bc_accepted = static_cast<double>(kept) / demo_columns;
  }
  std::fill(actor_grad_.begin(), actor_grad_.end(), 0.0f);
  nn::backward(actor_, actor_batch_, actor_grad_.data());
  actor_opt_.step(actor_.params(), actor_grad_);

  const float tau = static_cast<float>(config_.tau);
  nn::polyak_update<float>(q1_target_.params(), q1_.params(), tau);
  nn::polyak_update<float>(q2_target_.params(), q2_.params(), tau);
  ++updates_;
  return losses;
}

double SacAgent::update_flops() const {
  const double b = config_.batch_size;
  const double fa = actor_.forward_flops(config_.batch_size);
  const double fq = q1_.forward_flops(config_.batch_size);
  const double fa1 = 2.0 * b * actor_.sizes()[0] * actor_.sizes()[1];
  const double fq1 = 2.0 * b * q1_.sizes()[0] * q1_.sizes()[1];
  const double action_rows = 2.0 * b * act_dim_ * q1_.sizes()[1];
  double flops = 2 * fa;                         // actor on o and o'
  flops += 2 * fq;                               // target critics
  flops += 2 * (fq + fq + (fq - fq1));           // critic forward, dW, dX above layer 0
  flops += 2 * (fq + (fq - fq1) + action_rows);  // critics on (o, a_pi), dQ/da
  flops += fa + (fa - fa1);                      // actor dW and dX above layer 0
  return flops;
}

}  // namespace dsrl::agent
