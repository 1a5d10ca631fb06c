#include "dsrl/agent/sac_learner.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <utility>

#include "dsrl/core/error.h"
#include "dsrl/nn/squashed_gaussian.h"
#include "sac_guide_internal.h"

namespace dsrl::agent {

namespace {

constexpr std::int64_t kMaxEpisodeInputs = std::int64_t{1} << 28;

double mean_or_nan(double sum, std::int64_t n) {
  return n > 0 ? sum / static_cast<double>(n) : std::numeric_limits<double>::quiet_NaN();
}

void put_params(ArchiveWriter& out, std::span<const float> p) { out.put_array(p); }
void get_params(ArchiveReader& in, std::span<float> p, const char* field) {
  in.get_array(p, field);
}
void put_adam(ArchiveWriter& out, const nn::Adam<float>& a) {
  out.put<std::int64_t>(a.steps());
  put_params(out, a.first_moment());
  put_params(out, a.second_moment());
}
void get_adam(ArchiveReader& in, nn::Adam<float>& a, const char* field) {
  a.set_steps(in.get<std::int64_t>(field));
  get_params(in, a.first_moment(), field);
  get_params(in, a.second_moment(), field);
}

void put_mlp(ArchiveWriter& out, const nn::Mlp<float>& net) {
  out.put_array(net.sizes());
  out.put<std::uint8_t>(net.activation() == nn::Activation::relu ? 0 : 1);
  put_params(out, net.params());
}

nn::Mlp<float> get_mlp(ArchiveReader& in, const char* field) {
  const std::vector<int> sizes = in.get_vector<int>(field, 64);
  if (sizes.size() < 2) in.fail(field, "has fewer than two layer sizes");
  for (int s : sizes)
    if (s < 1 || s > (1 << 20)) in.fail(field, fmt::format("has a layer of size {}", s));
  const auto activation = in.get<std::uint8_t>(field);
  if (activation > 1) in.fail(field, "has an unknown activation");
  // Weights and biases must be in the file before the network is allocated: a corrupt size
  // would otherwise ask for terabytes.
  std::uint64_t params = 0;
  for (std::size_t l = 0; l + 1 < sizes.size(); ++l)
    params += static_cast<std::uint64_t>(sizes[l] + 1) * static_cast<std::uint64_t>(sizes[l + 1]);
  if (params > in.remaining() / sizeof(float))
    in.fail(field, fmt::format("claims {} parameters, more than the file holds", params));
  nn::Mlp<float> net(sizes.front(), std::vector<int>(sizes.begin() + 1, sizes.end() - 1),
                     sizes.back(), activation == 0 ? nn::Activation::relu : nn::Activation::tanh);
  get_params(in, net.params(), field);
  return net;
}

}  // namespace

void put_buffer(ArchiveWriter& out, const ReplayBuffer& buffer) {
  const std::int64_t n = buffer.size();
  out.put(n);
  out.put(buffer.position());
  const auto un = static_cast<std::size_t>(n);
  out.put_array(buffer.obs().data(), un * buffer.obs_dim());
  out.put_array(buffer.actions().data(), un * buffer.act_dim());
  out.put_array(buffer.rewards().data(), un);
  out.put_array(buffer.next_obs().data(), un * buffer.obs_dim());
  out.put_array(buffer.terminated().data(), un);
}

std::int64_t get_buffer(ArchiveReader& in, ReplayBuffer& buffer, const std::string& what) {
  const auto field = [&](const char* name) { return what + " " + name; };
  const auto n = in.get<std::int64_t>(field("size").c_str());
  const auto pos = in.get<std::int64_t>(field("position").c_str());
  if (n < 0 || n > buffer.capacity())
    in.fail(field("size").c_str(),
            fmt::format("is {}, this run's buffer holds {}", n, buffer.capacity()));
  if (pos < 0) in.fail(field("position").c_str(), "is negative");
  const auto un = static_cast<std::size_t>(n);
  in.get_array(buffer.mutable_obs().data(), un * buffer.obs_dim(), field("observations").c_str());
  in.get_array(buffer.mutable_actions().data(), un * buffer.act_dim(), field("actions").c_str());
  in.get_array(buffer.mutable_rewards().data(), un, field("rewards").c_str());
  in.get_array(buffer.mutable_next_obs().data(), un * buffer.obs_dim(),
               field("next observations").c_str());
  in.get_array(buffer.mutable_terminated().data(), un, field("terminations").c_str());
  // Size first, position later: the caller sets the position it accepts.
  buffer.set_size_position(n, n == buffer.capacity() ? 0 : n);
  return pos;
}

SacActorPolicy::SacActorPolicy(const nn::Mlp<float>& actor, const Vector& action_low,
                               const Vector& action_high, int batch)
    : actor_(actor),
      low_(action_low.cast<float>()),
      span_((action_high - action_low).cast<float>()),
      batch_(actor, batch),
      mean_(actor.output_size() / 2, batch),
      action_(actor.output_size() / 2, batch) {
  require(action_low.size() == action_high.size() && 2 * action_low.size() == actor.output_size(),
          "sac policy: the actor acts in {} dimensions, the action box has {}",
          actor.output_size() / 2, action_low.size());
}

void SacActorPolicy::act(const Eigen::Ref<const Matrix>& observations, Eigen::Ref<Matrix> actions) {
  const Eigen::Index n = observations.cols(), batch = batch_.batch();
  require(observations.rows() == actor_.input_size() && actions.rows() == mean_.rows() &&
              actions.cols() == n,
          "sac policy: {}x{} observations and {}x{} actions do not fit an actor of {} inputs and "
          "{} outputs",
          observations.rows(), n, actions.rows(), actions.cols(), actor_.input_size(),
          mean_.rows());
  for (Eigen::Index begin = 0; begin < n; begin += batch) {
    const Eigen::Index m = std::min(batch, n - begin);
    batch_.input().leftCols(m) = observations.middleCols(begin, m).cast<float>();
    batch_.input().rightCols(batch - m).setZero();
    nn::forward(actor_, batch_);
    nn::SquashedGaussian<float>::mean_action(batch_.output(), mean_);
    for (Eigen::Index j = 0; j < m; ++j)
      action_.col(j) = env::unit_to_box(mean_.col(j), low_, span_);
    actions.middleCols(begin, m) = action_.leftCols(m).cast<double>();
  }
}

SacLearner::SacLearner(const env::Env& env, const SacConfig& config, std::uint64_t seed,
                       std::int64_t planned_steps, SacGuide guide)
    : env_(env),
      config_(config),
      buffer_(env.observation_dim(), env.action_dim(),
              std::max<std::int64_t>(1, std::min(config.buffer_size, planned_steps))) {
  config_.validate();
  require(!env_.discrete_actions(),
          "sac needs continuous actions; task '{}' has {} discrete actions", env_.task().name(),
          env_.num_actions());
  require(planned_steps >= 1, "sac: planned steps must be >= 1, got {}", planned_steps);
  // The streams of a run: network initialisation, environment resets, exploration, batches.
  Rng root(seed);
  Rng init_rng = root.split();
  env_rng_ = root.split();
  act_rng_ = root.split();
  update_rng_ = root.split();
  agent_ = std::make_unique<SacAgent>(env_.observation_dim(), env_.action_dim(), config_, init_rng);
  obs_.resize(env_.observation_dim());
  next_obs_.resize(env_.observation_dim());
  action_.resize(env_.action_dim());
  input_.resize(env_.action_dim());
  low_ = env_.action_low();
  span_ = env_.action_high() - env_.action_low();
  episode_inputs_.reserve(static_cast<std::size_t>(env_.deadline()) * env_.action_dim());
  // After every other stream, so that an unguided run draws what it drew before guides existed.
  if (guide.enabled) make_guide(std::move(guide), root.split());
  start_episode();
}

SacLearner::~SacLearner() = default;

void SacLearner::step() {
  const int act_dim = env_.action_dim();
  env_.observation(obs_);
  if (counters_.steps < config_.learning_starts) {
    for (int k = 0; k < act_dim; ++k) action_(k) = static_cast<float>(act_rng_.uniform(-1.0, 1.0));
  } else {
    agent_->act(obs_, false, act_rng_, action_);
  }
  input_ = env::unit_to_box(action_.cast<double>(), low_, span_);
  const env::StepResult r = env_.step(input_);
  for (int k = 0; k < act_dim; ++k) episode_inputs_.push_back(input_(k));
  env_.observation(next_obs_);
  buffer_.add(obs_, action_, static_cast<float>(r.reward), next_obs_, r.terminated);
  episode_return_ += r.reward;
  ++counters_.steps;
  counters_.episode_ended = r.done();
  if (r.done()) {
    ++counters_.episodes;
    window_.returns += episode_return_;
    ++window_.episodes;
    episode_return_ = 0.0;
    if (guide_) end_guided_episode();
    episode_inputs_.clear();
    start_episode();
  }
  if (counters_.steps > config_.learning_starts && counters_.steps % config_.train_freq == 0) {
    for (int g = 0; g < config_.gradient_steps; ++g) {
      const SacLosses l = agent_->update(buffer_, update_rng_, demonstrations());
      window_.bc += l.bc_loss;
      window_.bc_accepted += l.bc_accepted;
      window_.critic += l.critic_loss;
      window_.actor += l.actor_loss;
      window_.ent += l.ent_coef;
      window_.ent_loss += l.ent_coef_loss;
      ++window_.updates;
    }
  }
}

env::PolicyFactory SacLearner::policy() const {
  const nn::Mlp<float>* actor = &std::as_const(*agent_).actor();
  const Vector low = env_.action_low(), high = env_.action_high();
  return [actor, low, high]() -> std::unique_ptr<env::Policy> {
    return std::make_unique<SacActorPolicy>(*actor, low, high, env::kMaxPolicyBatch);
  };
}

std::vector<Metric> SacLearner::take_metrics() {
  std::vector<Metric> m = {{"train_return", mean_or_nan(window_.returns, window_.episodes)},
                           {"critic_loss", mean_or_nan(window_.critic, window_.updates)},
                           {"actor_loss", mean_or_nan(window_.actor, window_.updates)},
                           {"ent_coef", mean_or_nan(window_.ent, window_.updates)},
                           {"ent_coef_loss", mean_or_nan(window_.ent_loss, window_.updates)},
                           {"updates", static_cast<double>(agent_->num_updates())}};
  if (guide_) {
    for (Metric& g : guide_metrics()) m.push_back(std::move(g));
  }
  window_ = Window{};
  return m;
}

void SacLearner::save(ArchiveWriter& out) const {
  out.put(counters_.steps);
  out.put(counters_.episodes);
  out.put<std::uint8_t>(counters_.episode_ended ? 1 : 0);
  out.put_rng(env_rng_);
  out.put_rng(act_rng_);
  out.put_rng(update_rng_);
  SacAgent& agent = *agent_;
  put_params(out, agent.actor().params());
  for (int k = 0; k < 2; ++k) put_params(out, agent.critic(k).params());
  for (int k = 0; k < 2; ++k) put_params(out, agent.critic_target(k).params());
  put_adam(out, agent.actor_optimizer());
  for (int k = 0; k < 2; ++k) put_adam(out, agent.critic_optimizer(k));
  put_adam(out, agent.ent_coef_optimizer());
  out.put(agent.log_ent_coef());
  out.put<std::int64_t>(agent.num_updates());
  put_buffer(out, buffer_);
  out.put_array(episode_s0_.data(), static_cast<std::size_t>(episode_s0_.size()));
  out.put_array(episode_inputs_);
  out.put(episode_return_);
  for (double v : {window_.critic, window_.actor, window_.ent, window_.ent_loss, window_.returns})
    out.put(v);
  out.put(window_.updates);
  out.put(window_.episodes);
  if (guide_) {
    out.put(window_.bc);
    out.put(window_.bc_accepted);
    save_guide(out);
  }
}

void SacLearner::load(ArchiveReader& in) {
  counters_.steps = in.get<std::int64_t>("steps");
  counters_.episodes = in.get<std::int64_t>("episodes");
  counters_.episode_ended = in.get<std::uint8_t>("episode ended") != 0;
  if (counters_.steps < 0 || counters_.episodes < 0) in.fail("steps", "is negative");
  in.get_rng(env_rng_, "environment generator");
  in.get_rng(act_rng_, "exploration generator");
  in.get_rng(update_rng_, "batch generator");
  SacAgent& agent = *agent_;
  get_params(in, agent.actor().params(), "actor");
  for (int k = 0; k < 2; ++k) get_params(in, agent.critic(k).params(), "critic");
  for (int k = 0; k < 2; ++k) get_params(in, agent.critic_target(k).params(), "critic target");
  get_adam(in, agent.actor_optimizer(), "actor optimiser");
  for (int k = 0; k < 2; ++k) get_adam(in, agent.critic_optimizer(k), "critic optimiser");
  get_adam(in, agent.ent_coef_optimizer(), "entropy optimiser");
  agent.log_ent_coef() = in.get<float>("entropy coefficient");
  agent.set_num_updates(in.get<std::int64_t>("updates"));
  const std::int64_t pos = get_buffer(in, buffer_, "buffer");
  const std::int64_t n = buffer_.size();
  buffer_.set_size_position(n, n == buffer_.capacity() ? pos % buffer_.capacity() : n);
  in.get_array(episode_s0_.data(), static_cast<std::size_t>(episode_s0_.size()), "episode start");
  episode_inputs_ = in.get_vector<double>("episode inputs", kMaxEpisodeInputs);
  if (episode_inputs_.size() % static_cast<std::size_t>(env_.action_dim()) != 0)
    in.fail("episode inputs", "is not a whole number of actions");
  episode_return_ = in.get<double>("episode return");
  for (double* v : {&window_.critic, &window_.actor, &window_.ent, &window_.ent_loss, &window_.returns})
    *v = in.get<double>("metrics window");
  window_.updates = in.get<std::int64_t>("metrics window");
  window_.episodes = in.get<std::int64_t>("metrics window");
  if (guide_) {
    window_.bc = in.get<double>("metrics window");
    window_.bc_accepted = in.get<double>("metrics window");
    load_guide(in);
  }
  // Rebuild the episode in flight by replaying its inputs (the plant is deterministic).
  env_.reset(episode_s0_);
  const int act_dim = env_.action_dim();
  for (std::size_t i = 0; i < episode_inputs_.size(); i += act_dim) {
    if (env_.episode_done()) in.fail("episode inputs", "outlast the episode");
    for (int k = 0; k < act_dim; ++k) input_(k) = episode_inputs_[i + k];
    env_.step(input_);
  }
  if (env_.episode_done()) in.fail("episode inputs", "end the episode");
}

void SacLearner::save_policy(ArchiveWriter& out) const {
  put_mlp(out, agent_->actor());
  out.put_array(env_.action_low().data(), static_cast<std::size_t>(env_.action_dim()));
  out.put_array(env_.action_high().data(), static_cast<std::size_t>(env_.action_dim()));
}

SacPolicyParameters read_sac_policy(ArchiveReader& in) {
  nn::Mlp<float> actor = get_mlp(in, "actor");
  if (actor.output_size() % 2 != 0) in.fail("actor", "has an odd number of outputs");
  const auto act_dim = static_cast<std::size_t>(actor.output_size() / 2);
  SacPolicyParameters p{std::move(actor), Vector(act_dim), Vector(act_dim)};
  in.get_array(p.action_low.data(), act_dim, "action low");
  in.get_array(p.action_high.data(), act_dim, "action high");
  if (!p.action_low.allFinite() || !p.action_high.allFinite() ||
      (p.action_low.array() > p.action_high.array()).any())
    in.fail("action low", "is not a box");
  return p;
}

}  // namespace dsrl::agent
