#include "dsrl/env/env.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cmath>
#include <typeinfo>

#include "dsrl/core/error.h"

namespace dsrl::env {

std::string to_string(ObservationKind kind) {
  switch (kind) {
    case ObservationKind::plain: return "plain";
    case ObservationKind::time: return "time";
    case ObservationKind::rmdp: return "rmdp";
    case ObservationKind::rmdp_compact: return "rmdp-compact";
  }
  DSRL_ASSERT(false);
  return "";
}

std::vector<std::string> observation_kind_names() { return {"plain", "time", "rmdp", "rmdp-compact"}; }

ObservationKind parse_observation_kind(std::string_view name) {
  for (ObservationKind kind : {ObservationKind::plain, ObservationKind::time, ObservationKind::rmdp,
                               ObservationKind::rmdp_compact}) {
    if (to_string(kind) == name) return kind;
  }
  throw InvalidArgument(fmt::format("unknown observation '{}' (expected one of: {})", name,
                                    fmt::join(observation_kind_names(), ", ")));
}

double default_gamma(reward::RewardKind reward, ObservationKind observation) {
  const bool deadline_safe = reward == reward::RewardKind::ds || reward == reward::RewardKind::ds_pac;
  return deadline_safe && observation != ObservationKind::plain ? 1.0 : 0.99;
}

int resolve_deadline(const task::Task& task, const std::optional<int>& requested) {
  if (!requested) return task.deadline();
  require(*requested >= 1, "deadline must be >= 1 (got {})", *requested);
  return *requested;
}

namespace {

int feature_dim(const task::Task& task) {
  return task.state_dim() + static_cast<int>(task.features().angles.size());
}

int observation_size(const task::Task& task, ObservationKind kind, int deadline) {
  const int features = feature_dim(task);
  switch (kind) {
    case ObservationKind::plain: return features;
    case ObservationKind::time: return features + 1;
    case ObservationKind::rmdp: return features + 1 + deadline + 1;
    case ObservationKind::rmdp_compact: return features + 3;
  }
  DSRL_ASSERT(false);
  return 0;
}

const Box& checked_scale(const task::Task& task, const EnvConfig& config) {
  if (!config.observation_scale) return task.observation_box();
  const Box& box = *config.observation_scale;
  require(box.dim() == task.state_dim(),
          "observation scale: a box of dimension {} for task '{}' with {} states", box.dim(),
          task.name(), task.state_dim());
  require((box.high() - box.low()).minCoeff() > 0.0,
          "observation scale: every coordinate needs a positive width");
  return box;
}

}  // namespace

EnvDefinition::EnvDefinition(task::Task task, EnvConfig config)
    : task_(std::move(task)),
      config_(std::move(config)),
      deadline_(resolve_deadline(task_, config_.deadline)),
      reward_(reward::make_reward(config_.reward, task_, deadline_, config_.reward_parameters)),
      observation_dim_(observation_size(task_, config_.observation, deadline_)),
      scale_center_(checked_scale(task_, config_).center()),
      scale_half_width_(checked_scale(task_, config_).half_width()) {
  config_.deadline = deadline_;
}

EnvDefinition::~EnvDefinition() = default;

Env::Env(std::shared_ptr<const EnvDefinition> definition) : definition_(std::move(definition)) {
  require(definition_ != nullptr, "environment: no definition");
  const EnvDefinition& d = *definition_;
  reward_ = d.reward().clone();
  state_ = Vector::Zero(d.task().state_dim());
  next_state_ = Vector::Zero(d.task().state_dim());
  action_ = Vector::Zero(d.action_dim());
  observation_ = Vector::Zero(d.observation_dim());
  history_.assign(static_cast<std::size_t>(d.deadline()), 0.0);
}

Env::Env(task::Task task, EnvConfig config)
    : Env(std::make_shared<const EnvDefinition>(std::move(task), std::move(config))) {}

Env::Env(const Env& other)
    : definition_(other.definition_),
      reward_(other.reward_->clone()),
      state_(other.state_),
      next_state_(other.next_state_),
      action_(other.action_),
      observation_(other.observation_),
      history_(other.history_),
      t_(other.t_),
      started_(other.started_),
      done_(other.done_),
      failed_(other.failed_),
      summary_(other.summary_) {}

Env& Env::operator=(const Env& other) {
  if (this != &other) *this = Env(other);
  return *this;
}

Env::Env(Env&&) noexcept = default;
Env& Env::operator=(Env&&) noexcept = default;
Env::~Env() = default;

double Env::balance() const { return reward_->balance(); }

void Env::reset(Rng& rng) {
  task().initial().sample(rng, next_state_);
  reset(next_state_);
}

void Env::reset(const Eigen::Ref<const Vector>& s0) {
  require(s0.size() == task().state_dim(), "reset: initial state has {} entries, expected {}", s0.size(),
          task().state_dim());
  require(s0.allFinite(), "reset: initial state is not finite");
  state_ = s0;
  t_ = 0;
  started_ = true;
  done_ = false;
  failed_ = false;
  summary_ = EpisodeSummary{};
  std::fill(history_.begin(), history_.end(), 0.0);
  reward_->reset(state_);
  write_observation();
}

void Env::assign_episode(const Env& other) {
  if (this == &other) return;
  require(other.state_.size() == state_.size() && other.action_.size() == action_.size() &&
              other.observation_dim() == observation_dim() && other.deadline() == deadline(),
          "assign_episode: the episodes' sizes or deadlines differ");
  state_ = other.state_;
  next_state_ = other.next_state_;
  action_ = other.action_;
  history_ = other.history_;
  t_ = other.t_;
  started_ = other.started_;
  done_ = other.done_;
  failed_ = other.failed_;
  summary_ = other.summary_;
  if (typeid(*reward_) == typeid(*other.reward_)) {
    reward_->assign(*other.reward_);
  } else {
    reward_ = other.reward_->clone();
  }
  observation_ = other.observation_;
}

StepResult Env::step(const Eigen::Ref<const Vector>& action) {
  require(!discrete_actions(), "task '{}' has discrete actions: step with an index", task().name());
  require(action.size() == action_.size(),
          "step: action has {} entries, expected {}", action.size(), action_.size());
  require(action.allFinite(), "step: action is not finite");
  if (config().clip_actions) {
    action_ = action.cwiseMax(action_low()).cwiseMin(action_high());
  } else {
    action_ = action;
  }
  return advance(action_);
}

StepResult Env::step(int index) {
  require(discrete_actions(), "task '{}' has continuous actions: step with a vector", task().name());
  require(index >= 0 && index < num_actions(),
          "step: action index {} is out of range 0..{}", index, num_actions() - 1);
  action_ = task().actions().action(index);
  return advance(action_);
}

StepResult Env::advance(const Vector& plant_input) {
  require(started_, "step: call reset() before the first step");
  require(!done_, "step: the episode has ended; call reset()");
  const task::Task& task = definition_->task();
  ++t_;
  const plant::StepStatus status = task.plant().step(state_, plant_input, next_state_);
  const bool failure = status == plant::StepStatus::diverged || !task.within_limits(next_state_);
  // A failed state (not finite, or outside the limits) is never used: the judgement and the
  // reward see the last valid state, and the episode ends there.
  const Vector& judged = failure ? state_ : next_state_;
  const bool collision = !failure && task.in_unsafe(judged);
  const bool in_target = !failure && task.target().contains(judged);
  const bool first_reach = in_target && !summary_.reach_step;

  reward::Transition tr;
  tr.t = t_;
  tr.previous_state = &state_;
  tr.state = &judged;
  tr.action = &plant_input;
  tr.previous_distance = task.target().distance_to_center(state_);
  tr.distance = task.target().distance_to_center(judged);
  tr.in_target = in_target;
  tr.first_reach = first_reach;
  tr.reached = in_target || summary_.reach_step.has_value();
  tr.collision = collision;
  tr.failure = failure;
  const bool reached_before = summary_.reach_step.has_value();
  const double r = reward_->step(tr);
  if (!reached_before && !first_reach) history_[static_cast<std::size_t>(t_ - 1)] = r;

  if (first_reach) summary_.reach_step = t_;
  if (collision) summary_.collision_step = t_;
  if (failure) summary_.failure_step = t_;
  summary_.episode_return += r;
  if (!reached_before) summary_.return_to_reach += r;
  summary_.steps = t_;
  failed_ = failure;
  if (!failure) state_.swap(next_state_);

  StepResult result;
  result.reward = r;
  if (collision || failure) {
    result.terminated = true;
  } else if (t_ == definition_->deadline()) {
    (definition_->config().observation == ObservationKind::plain ? result.truncated : result.terminated) = true;
  }
  done_ = result.done();
  if (done_) {
    summary_.deadline_safe = summary_.reach_step.has_value() && !summary_.collision_step &&
                             !summary_.failure_step;
  }
  write_observation();
  return result;
}

void Env::write_observation() {
  const EnvDefinition& d = *definition_;
  const task::ObservationFeatures& features = d.task().features();
  Eigen::Index k = 0;
  for (int i = 0; i < d.task().state_dim(); ++i) {
    const bool angle =
        std::find(features.angles.begin(), features.angles.end(), i) != features.angles.end();
    if (angle) {
      observation_[k++] = std::cos(state_[i]);
      observation_[k++] = std::sin(state_[i]);
    } else if (features.scale) {
      observation_[k++] = (state_[i] - d.scale_center_[i]) / d.scale_half_width_[i];
    } else {
      observation_[k++] = state_[i];
    }
  }
  const ObservationKind kind = d.config().observation;
  if (kind == ObservationKind::plain) return;
  observation_[k++] = static_cast<double>(d.deadline() - t_) / d.deadline();
  // Reward features are in units of R_reach so that they are O(1) like the state features.
  const double unit = 1.0 / std::abs(d.config().reward_parameters.reach_reward);
  const double reached = summary_.reach_step ? 1.0 : 0.0;
  if (kind == ObservationKind::rmdp) {
    for (double r : history_) observation_[k++] = r * unit;
    observation_[k++] = reached;
  } else if (kind == ObservationKind::rmdp_compact) {
    observation_[k++] = reward_->balance() * unit;
    observation_[k++] = reached;
  }
  DSRL_ASSERT(k == d.observation_dim());
}

void Env::observation(Eigen::Ref<Eigen::VectorXf> out) const {
  require(out.size() == observation_dim(),
          "observation: buffer has {} entries, expected {}", out.size(), observation_dim());
  out = observation_.cast<float>();
}

}  // namespace dsrl::env
