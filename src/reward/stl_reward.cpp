// Baseline 1, the dense STL reward, in the readings of reward.h's StlVariant (docs/STL.md, "Reward
// variants").

#include <fmt/format.h>

#include <algorithm>
#include <limits>
#include <memory>

#include "dsrl/core/error.h"
#include "dsrl/spec/monitor.h"
#include "dsrl/spec/parser.h"
#include "reward_internal.h"

namespace dsrl::reward {

namespace {

using spec::Formula;
using spec::FormulaKind;

std::vector<Formula> frozen_operands(const Formula& f);

/// The formula's value on a trace that stays at one state: every temporal operator is dropped
/// (F, G, X, Y, O, H keep their operand; U and S become the conjunction of theirs, as the paper's
/// until reads a constant trace; rise and fall become p & !p), so what is left is a Boolean
/// combination of the predicates at the current state.
Formula frozen(const Formula& f) {
  switch (f.kind()) {
    case FormulaKind::Predicate: return f;
    case FormulaKind::Not: return Formula::negation(frozen(f.operands()[0]));
    case FormulaKind::And: return Formula::conjunction(frozen_operands(f));
    case FormulaKind::Or: return Formula::disjunction(frozen_operands(f));
    case FormulaKind::Implies:
      return Formula::implication(frozen(f.operands()[0]), frozen(f.operands()[1]));
    case FormulaKind::Iff: return Formula::iff(frozen(f.operands()[0]), frozen(f.operands()[1]));
    case FormulaKind::Xor:
      return Formula::exclusive_or(frozen(f.operands()[0]), frozen(f.operands()[1]));
    case FormulaKind::Eventually:
    case FormulaKind::Always:
    case FormulaKind::Next:
    case FormulaKind::Previous:
    case FormulaKind::Once:
    case FormulaKind::Historically: return frozen(f.operands()[0]);
    case FormulaKind::Until:
    case FormulaKind::Since: return Formula::conjunction(frozen_operands(f));
    case FormulaKind::Rise:
    case FormulaKind::Fall: {
      const Formula p = frozen(f.operands()[0]);
      return Formula::conjunction({p, Formula::negation(p)});
    }
  }
  DSRL_ASSERT(false);
  return f;
}

std::vector<Formula> frozen_operands(const Formula& f) {
  std::vector<Formula> out;
  for (const Formula& operand : f.operands()) out.push_back(frozen(operand));
  return out;
}

/// Turns a state into the signals the formula reads: the state itself, or (normalized variants)
/// the scaled signed distances to the target and to each unsafe set.
class Signals {
 public:
  Signals(const task::Task& task, bool normalized) : normalized_(normalized) {
    if (!normalized) return;
    const Vector h = task.observation_box().half_width();
    auto sets = std::make_shared<std::vector<ScaledRegion>>();
    sets->emplace_back(task.target(), h);
    for (const Region& set : task.unsafe()) sets->emplace_back(set, h);
    y_ = Vector::Zero(static_cast<Eigen::Index>(sets->size()));
    sets_ = std::move(sets);
  }
  std::span<const double> of(const Vector& state) {
    if (!normalized_) return {state.data(), static_cast<std::size_t>(state.size())};
    for (std::size_t i = 0; i < sets_->size(); ++i)
      y_[static_cast<Eigen::Index>(i)] = (*sets_)[i].signed_distance(state);
    return {y_.data(), static_cast<std::size_t>(y_.size())};
  }

 private:
  bool normalized_;
  // Shared between copies (they never change), so that copying an episode copies no set.
  std::shared_ptr<const std::vector<ScaledRegion>> sets_;
  Vector y_;
};

class StlReward final : public CopyableReward<StlReward> {
 public:
  StlReward(const Formula& formula, int deadline, bool per_state, Signals signals,
            TerminationRule rule)
      : monitor_(per_state ? frozen(formula) : formula, per_state ? 1 : deadline + 1),
        per_state_(per_state),
        signals_(std::move(signals)),
        rule_(rule) {}
  RewardKind kind() const override { return RewardKind::stl; }
  std::optional<double> step_floor() const override {
    return rule_.enabled ? std::optional<double>(rule_.floor) : std::nullopt;
  }
  void reset(const Vector& initial_state) override {
    monitor_.reset();
    if (!per_state_) monitor_.update(signals_.of(initial_state));
  }
  double step(const Transition& tr) override { return rule_.apply(value(*tr.state), tr); }

  /// The reward of a step to `state` without the termination rule (for the floor).
  double value(const Vector& state) {
    if (per_state_) monitor_.reset();
    return monitor_.update(signals_.of(state));
  }
  void set_rule(TerminationRule rule) { rule_ = rule; }

 private:
  spec::OnlineMonitor monitor_;
  bool per_state_;
  Signals signals_;
  TerminationRule rule_;
};

/// The formula of the normalized variants over signals y1 (target), y2.. (unsafe sets): the
/// derived spec's structure with each set's robustness its scaled signed distance.
Formula normalized_formula(const task::Task& task, int deadline) {
  std::vector<std::string> names;
  std::string text = fmt::format("F[1,{}](y1 <= 0)", deadline);
  names.emplace_back("y1");
  for (std::size_t j = 0; j < task.unsafe().size(); ++j) {
    names.push_back(fmt::format("y{}", j + 2));
    text += fmt::format(" & G[1,{}](y{} > 0)", deadline, j + 2);
  }
  return spec::parse_formula(text, names);
}

}  // namespace

std::unique_ptr<Reward> make_stl_reward(const task::Task& task, int deadline,
                                        const RewardParameters& parameters) {
  const StlVariant variant = parameters.stl_variant;
  const bool normalized = variant == StlVariant::prefix_normalized ||
                          variant == StlVariant::predicate_normalized;
  const bool per_state =
      variant == StlVariant::predicate || variant == StlVariant::predicate_normalized;
  if (normalized)
    require(task.spec_template() == task::derived_spec(task.target(), task.unsafe()),
            "task '{}': the STL variant '{}' is defined for the spec derived from the task's sets, "
            "and this task gives its own spec",
            task.name(), to_string(variant));
  const Formula formula = [&] {
    if (normalized) return normalized_formula(task, deadline);
    try {
      return spec::parse_formula(task.spec(deadline), task.signal_names());
    } catch (const Error& e) {
      throw InvalidArgument(
          fmt::format("task '{}': its STL spec does not parse: {}", task.name(), e.what()));
    }
  }();
  auto reward = std::make_unique<StlReward>(formula, deadline, per_state, Signals(task, normalized),
                                            TerminationRule{false, 0.0, deadline});
  // The floor: the least per-state robustness at the reward box's corners and centre (for the
  // derived spec of a ball target this is the least over the box; the prefix robustness of F/G
  // over predicates is never below the least per-state one), and at most 0.
  StlReward probe(formula, deadline, true, Signals(task, normalized),
                  TerminationRule{false, 0.0, deadline});
  double floor = 0.0;
  for (const Vector& x : probe_points(reward_box(task))) floor = std::min(floor, probe.value(x));
  require(std::isfinite(floor), "task '{}': the STL reward is not finite on the reward box",
          task.name());
  reward->set_rule(TerminationRule{parameters.termination_penalty, floor, deadline});
  return reward;
}

}  // namespace dsrl::reward
