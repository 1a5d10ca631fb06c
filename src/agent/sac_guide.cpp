// A SAC learner taught by demonstrations (sac_guide.h): the demonstration buffer, the reverse
// curriculum of episode starts, the on-policy corrections and their part of a checkpoint.

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "dsrl/agent/sac_learner.h"
#include "dsrl/core/error.h"
#include "sac_guide_internal.h"

namespace dsrl::agent {

namespace {

constexpr std::uint64_t kMaxDemonstrations = std::uint64_t{1} << 24;
constexpr std::uint64_t kMaxInputs = std::uint64_t{1} << 28;
constexpr std::uint32_t kGuideStateFormat = 2;  ///< the layout save_guide writes
/// A demonstration is tight when it has less than deadline / kTightDivisor steps to spare.
constexpr int kTightDivisor = 5;

}  // namespace

void GuideConfig::validate() const {
  require(curriculum_share >= 0 && curriculum_share <= 1,
          "guide: curriculum-share must be in [0, 1], got {}", curriculum_share);
  require(curriculum_step >= 1, "guide: curriculum-step must be >= 1, got {}", curriculum_step);
  require(curriculum_window >= 1, "guide: curriculum-window must be >= 1, got {}",
          curriculum_window);
  require(curriculum_success > 0 && curriculum_success <= 1,
          "guide: curriculum-success must be in (0, 1], got {}", curriculum_success);
  require(correction_probes >= 1, "guide: correction-probes must be >= 1, got {}",
          correction_probes);
  require(capacity >= 1, "guide: the demonstration buffer's capacity must be >= 1, got {}",
          capacity);
}

double guided_target_entropy(int action_dim, std::span<const int> first_reach_steps,
                             int deadline) {
  require(action_dim >= 1, "guided_target_entropy: action_dim must be >= 1, got {}", action_dim);
  require(deadline >= 1, "guided_target_entropy: deadline must be >= 1, got {}", deadline);
  require(!first_reach_steps.empty(), "guided_target_entropy: no demonstration reach steps");
  int tight = 0;
  for (int reach : first_reach_steps) {
    require(reach >= 1 && reach <= deadline,
            "guided_target_entropy: reach step {} is outside [1, {}]", reach, deadline);
    if (kTightDivisor * (deadline - reach) < deadline) ++tight;
  }
  return -static_cast<double>(action_dim) -
         static_cast<double>(tight) / static_cast<double>(first_reach_steps.size());
}

void SacLearner::set_guided_target_entropy() {
  if (config_.target_entropy || guide_->reach.empty()) return;
  agent_->set_target_entropy(
      guided_target_entropy(env_.action_dim(), guide_->reach, env_.deadline()));
}

void SacLearner::make_guide(SacGuide guide, Rng rng) {
  guide.config.validate();
  require(config_.demo_share == 0 || config_.batch_size * config_.demo_share >= 0.5 ||
              guide.demonstrations.empty(),
          "guide: demo-share {} of batch {} draws no demonstration", config_.demo_share,
          config_.batch_size);
  std::vector<Demonstration> demonstrations = std::move(guide.demonstrations);
  guide_ = std::make_unique<Guided>(env_, std::move(guide), rng);
  guide_->distance = guide_->config.curriculum_step;
  for (const Demonstration& d : demonstrations) {
    require(static_cast<int>(d.inputs.size()) == env_.deadline(),
            "guide: a demonstration has {} inputs, the deadline is {}", d.inputs.size(),
            env_.deadline());
    const env::EpisodeSummary summary = replay_demonstration(d.s0, d.inputs, 0, true);
    require(summary.deadline_safe, "guide: a demonstration is not deadline-safe in the environment");
    guide_->reach.push_back(*summary.reach_step);
  }
  guide_->fixed = std::min(guide_->buffer.size(), guide_->buffer.capacity() - 1);
  guide_->starts = std::move(demonstrations);
  set_guided_target_entropy();
}

const ReplayBuffer* SacLearner::demonstrations() const { return guide_ ? &guide_->buffer : nullptr; }

std::vector<std::string> SacLearner::metric_names() const {
  std::vector<std::string> names = {"train_return", "critic_loss", "actor_loss",
                                    "ent_coef",     "ent_coef_loss", "updates"};
  if (guide_) {
    for (const char* n : {"bc_loss", "bc_accepted", "demo_transitions", "curriculum",
                          "corrections", "correction_searches", "target_entropy"})
      names.emplace_back(n);
  }
  return names;
}

std::vector<Metric> SacLearner::guide_metrics() const {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto mean = [&](double sum) {
    return window_.updates > 0 ? sum / static_cast<double>(window_.updates) : nan;
  };
  return {{"bc_loss", mean(window_.bc)},
          {"bc_accepted", mean(window_.bc_accepted)},
          {"demo_transitions", static_cast<double>(guide_->buffer.size())},
          {"curriculum", guide_->curriculum_running() ? guide_->distance : nan},
          {"corrections", static_cast<double>(guide_->corrections)},
          {"correction_searches", static_cast<double>(guide_->searches)},
          {"target_entropy", agent_->target_entropy()}};
}

env::EpisodeSummary SacLearner::replay_demonstration(const Vector& s0,
                                                     std::span<const Vector> inputs, int from,
                                                     bool add) {
  Guided& g = *guide_;
  env::Env& env = g.replay_env;
  env.reset(s0);
  for (std::size_t k = 0; k < inputs.size() && !env.episode_done(); ++k) {
    const bool record = add && static_cast<int>(k) >= from;
    if (record) env.observation(g.obs);
    const env::StepResult r = env.step(inputs[k]);
    if (!record) continue;
    // The agent's scale of the input the plant received (after clipping).
    for (int i = 0; i < env.action_dim(); ++i)
      g.action(i) = span_(i) > 0 ? static_cast<float>(2.0 * (env.last_input()(i) - low_(i)) /
                                                          span_(i) - 1.0)
                                 : 0.0f;
    env.observation(g.next_obs);
    g.buffer.add(g.obs, g.action, static_cast<float>(r.reward), g.next_obs, r.terminated);
    // Once full, corrections overwrite corrections: the initial demonstrations stay.
    if (g.buffer.size() == g.buffer.capacity() && g.buffer.position() == 0 && g.fixed > 0)
      g.buffer.set_size_position(g.buffer.size(), g.fixed);
  }
  return env.summary();
}

void SacLearner::start_episode() {
  if (guide_ && guide_->curriculum_running() &&
      guide_->rng.uniform() < guide_->config.curriculum_share) {
    Guided& g = *guide_;
    const auto d = static_cast<std::size_t>(g.rng.uniform_index(g.starts.size()));
    // Every step before the first reach, not only the curriculum's distance: a task that needs a
    // detour is learnt from its early steps too, and the distance alone stalls where the policy
    // cannot yet follow a demonstration from far back.
    const int from = static_cast<int>(g.rng.uniform_index(g.reach[d]));
    const Demonstration& demo = g.starts[d];
    env_.reset(demo.s0);
    for (int k = 0; k < from; ++k) {
      env_.step(demo.inputs[k]);
      for (int i = 0; i < env_.action_dim(); ++i) episode_inputs_.push_back(demo.inputs[k](i));
    }
    episode_s0_ = demo.s0;
    g.from_demo = true;
    g.start_step = from;
    return;
  }
  env_.reset(env_rng_);
  episode_s0_ = env_.state();
  if (guide_) {
    guide_->from_demo = false;
    guide_->start_step = 0;
  }
}

void SacLearner::end_guided_episode() {
  Guided& g = *guide_;
  const bool safe = env_.summary().deadline_safe;
  if (g.from_demo && g.curriculum_running()) {
    ++g.window_episodes;
    g.window_safe += safe;
    if (g.window_episodes >= g.config.curriculum_window) {
      if (g.window_safe >= g.config.curriculum_success * g.window_episodes) {
        g.distance += g.config.curriculum_step;
        g.curriculum_done = g.distance >= *std::max_element(g.reach.begin(), g.reach.end());
      }
      g.window_episodes = g.window_safe = 0;
    }
  }
  if (safe || !g.config.corrections || !g.demonstrator) return;
  // A state the policy went through (its own steps, not a replayed start). The later the state,
  // the likelier the episode is lost there already, so a failed search asks again halfway back.
  const int steps = env_.t();
  if (steps <= g.start_step) return;
  int t = g.start_step + static_cast<int>(g.rng.uniform_index(steps - g.start_step));
  for (int probe = 0; probe < g.config.correction_probes; ++probe) {
    if (correct_from(t)) {
      ++g.corrections;
      return;
    }
    if (t == g.start_step) return;
    t = g.start_step + (t - g.start_step) / 2;
  }
}

bool SacLearner::correct_from(int t) {
  Guided& g = *guide_;
  const int act_dim = env_.action_dim(), steps = env_.t();
  // The episode's inputs up to t, then (as the warm start) the policy's own from t on, with the
  // episode's time, balance and reached flag at t as they were.
  std::vector<Vector>& plan = g.plan;
  plan.assign(static_cast<std::size_t>(steps), Vector(act_dim));
  for (int k = 0; k < steps; ++k)
    for (int i = 0; i < act_dim; ++i) plan[k](i) = episode_inputs_[k * act_dim + i];
  env::Env& env = g.replay_env;
  env.reset(episode_s0_);
  for (int k = 0; k < t; ++k) env.step(plan[k]);
  const Vector state = env.state();
  const bool reached = env.reached();
  const int left = env_.deadline() - t;
  std::vector<Vector> continuation;
  ++g.searches;
  if (!g.demonstrator->continuation(state, left, reached,
                                    std::span<const Vector>(plan).subspan(t), g.rng, continuation))
    return false;
  if (static_cast<int>(continuation.size()) != left) return false;
  plan.resize(static_cast<std::size_t>(t));
  plan.insert(plan.end(), continuation.begin(), continuation.end());
  if (!replay_demonstration(episode_s0_, plan, t, false).deadline_safe) return false;
  replay_demonstration(episode_s0_, plan, t, true);
  return true;
}

void SacLearner::save_guide(ArchiveWriter& out) const {
  const Guided& g = *guide_;
  out.put<std::uint32_t>(kGuideStateFormat);
  out.put_rng(g.rng);
  out.put<std::int32_t>(g.distance);
  out.put<std::uint8_t>(g.curriculum_done ? 1 : 0);
  out.put<std::int32_t>(g.window_episodes);
  out.put<std::int32_t>(g.window_safe);
  out.put<std::uint8_t>(g.from_demo ? 1 : 0);
  out.put<std::int32_t>(g.start_step);
  out.put(g.corrections);
  out.put(g.searches);
  out.put(g.fixed);
  out.put<std::uint64_t>(g.starts.size());
  for (std::size_t d = 0; d < g.starts.size(); ++d) {
    out.put_array(g.starts[d].s0.data(), static_cast<std::size_t>(g.starts[d].s0.size()));
    std::vector<double> flat;
    for (const Vector& u : g.starts[d].inputs) flat.insert(flat.end(), u.data(), u.data() + u.size());
    out.put_array(flat);
    out.put<std::int32_t>(g.reach[d]);
  }
  put_buffer(out, g.buffer);
}

void SacLearner::load_guide(ArchiveReader& in) {
  Guided& g = *guide_;
  // Guided training's state changed with its episode starts and correction probes; an older
  // state would resume a different method, so it is refused rather than read as the new one.
  if (in.get<std::uint32_t>("guide state format") != kGuideStateFormat)
    in.fail("guide state", "was written by an earlier version of guided training; start the run "
                           "again with --overwrite");
  in.get_rng(g.rng, "guide generator");
  g.distance = in.get<std::int32_t>("curriculum distance");
  g.curriculum_done = in.get<std::uint8_t>("curriculum done") != 0;
  g.window_episodes = in.get<std::int32_t>("curriculum window");
  g.window_safe = in.get<std::int32_t>("curriculum window");
  g.from_demo = in.get<std::uint8_t>("episode start") != 0;
  g.start_step = in.get<std::int32_t>("episode start");
  g.corrections = in.get<std::int64_t>("corrections");
  g.searches = in.get<std::int64_t>("correction searches");
  g.fixed = in.get<std::int64_t>("demonstration buffer");
  const int T = env_.deadline(), n = env_.task().state_dim(), m = env_.action_dim();
  if (g.distance < 0 || g.start_step < 0 || g.start_step >= T || g.corrections < 0 ||
      g.searches < g.corrections)
    in.fail("curriculum distance", "is out of range");
  const auto count = in.get<std::uint64_t>("demonstrations");
  if (count > kMaxDemonstrations || count > in.remaining())
    in.fail("demonstrations", fmt::format("claims {} demonstrations", count));
  g.starts.assign(count, Demonstration{});
  g.reach.assign(count, 0);
  for (std::uint64_t d = 0; d < count; ++d) {
    g.starts[d].s0.resize(n);
    in.get_array(g.starts[d].s0.data(), static_cast<std::size_t>(n), "demonstration start");
    const std::vector<double> flat = in.get_vector<double>("demonstration inputs", kMaxInputs);
    if (flat.size() != static_cast<std::size_t>(T) * m)
      in.fail("demonstration inputs", "do not fill the deadline");
    g.starts[d].inputs.assign(T, Vector(m));
    for (int k = 0; k < T; ++k)
      for (int i = 0; i < m; ++i) g.starts[d].inputs[k](i) = flat[k * m + i];
    g.reach[d] = in.get<std::int32_t>("demonstration reach step");
    if (g.reach[d] < 1 || g.reach[d] > T) in.fail("demonstration reach step", "is out of range");
  }
  ReplayBuffer& b = g.buffer;
  const std::int64_t pos = get_buffer(in, b, "demonstration buffer");
  const std::int64_t size = b.size();
  if (pos > size || pos >= b.capacity() || (size < b.capacity() && pos != size))
    in.fail("demonstration buffer position", "is out of range");
  if (g.fixed < 0 || g.fixed > size) in.fail("demonstration buffer", "is out of range");
  b.set_size_position(size, pos);
  set_guided_target_entropy();
}

}  // namespace dsrl::agent
