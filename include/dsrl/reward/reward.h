#pragma once
// Rewards on reach-avoid tasks (docs/SEMANTICS.md §3). Each reward is a small object with its
// episode state (the balance of shaping rewards not yet paid back, what has been paid so far). The
// environment tells it what happened at each step; it answers with r_t.
//
// Early ends. A collision or a failure ends an episode before its deadline. For the rewards with a
// per-step cost (distance, stl, native) that would cut the costs still to come, so that ending an
// episode early could pay more than staying in it. Their termination rule (on by default): every
// step that does not end the episode pays at least the reward's floor r_lo (the least it pays on a
// state of the reward box, see reward_box()), and the step that ends it early pays r_lo for itself
// and for each step left to the deadline, (T - t + 1) r_lo. So no episode that ends early returns
// more than any episode with the same first t - 1 steps. ds-pac needs no rule (an early end
// returns R_fail, the least any episode returns), and neither do the potential-based rewards (ds,
// pbrs, episodic: ending early freezes the shaping sum, which is what staying put would keep).

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dsrl/core/error.h"
#include "dsrl/core/sets.h"
#include "dsrl/task/task.h"

namespace dsrl::reward {

enum class RewardKind { ds, ds_pac, pbrs, episodic, distance, stl, native };

/// Readings of the dense STL reward (docs/STL.md, "Reward variants"):
///  - prefix: r_t = rho(phi, s_0..s_t), the spec's robustness on the prefix read as the whole
///    trace, as an online monitor gives it (STLGym's dense reward);
///  - predicate: r_t = rho(phi, s_t s_t s_t ...), the spec on the trace that stays at s_t: its
///    temporal operators dropped, so a Boolean combination of the predicates at the current state;
///  - prefix-normalized, predicate-normalized: the same on the state divided by the observation
///    box's half-widths (the scale the networks see), for the spec derived from the task's sets.
enum class StlVariant { prefix, predicate, prefix_normalized, predicate_normalized };

/// "ds", "ds-pac", "pbrs", "episodic", "distance", "stl", "native".
std::string to_string(RewardKind kind);
/// @throws InvalidArgument listing the valid names.
RewardKind parse_reward_kind(std::string_view name);
std::vector<std::string> reward_kind_names();

/// "prefix", "predicate", "prefix-normalized", "predicate-normalized".
std::string to_string(StlVariant variant);
/// @throws InvalidArgument listing the valid names.
StlVariant parse_stl_variant(std::string_view name);
std::vector<std::string> stl_variant_names();

/// True for the rewards with a per-step cost, which the termination rule applies to: distance,
/// stl, native.
bool has_step_cost(RewardKind kind);

/// The box a reward's floor r_lo is taken over: the task's state limit if it has one, else its
/// observation box (Task::observation_box).
const Box& reward_box(const task::Task& task);

struct RewardParameters {
  double reach_reward = 10.0;  ///< R_reach (r_fr of Lemma V.3)
  double fail_reward = -10.0;  ///< R_fail (r_nr of Lemma V.3), used by ds-pac
  double unsafe_weight = 1.0;  ///< w_u of the distance baseline
  double unsafe_margin = 0.1;  ///< m of the distance baseline
  StlVariant stl_variant = StlVariant::prefix;  ///< which dense STL reward `stl` is
  /// The termination rule of the rewards with a per-step cost (file comment); ignored by the
  /// others.
  bool termination_penalty = true;
};

/// What happened at step t (1-based): s_{t-1} -> s_t under action a_{t-1}. The deadline is the
/// reward's own, given once to make_reward.
struct Transition {
  int t = 0;
  const Vector* previous_state = nullptr;
  const Vector* state = nullptr;  ///< s_t; for a failure, the last valid state s_{t-1}
  const Vector* action = nullptr;
  double previous_distance = 0.0;  ///< d(s_{t-1}) to the target's centre
  double distance = 0.0;           ///< d(*state)
  bool in_target = false;          ///< s_t in the target
  bool first_reach = false;        ///< s_t in the target and no earlier s_k was
  bool reached = false;            ///< some s_k, k <= t, in the target
  bool collision = false;          ///< s_t in an unsafe set: the episode ends after this step
  bool failure = false;  ///< s_t not finite or outside the state limit: the episode ends
};

class Reward {
 public:
  virtual ~Reward() = default;
  virtual RewardKind kind() const = 0;
  /// Starts an episode at s_0.
  virtual void reset(const Vector& initial_state) = 0;
  /// r_t for the transition. Called once per step, in order, until the episode ends.
  virtual double step(const Transition& transition) = 0;
  /// Shaping rewards paid and not yet paid back (0 for rewards without a balance).
  virtual double balance() const { return 0.0; }
  /// The floor r_lo of the termination rule, if this reward applies it (file comment).
  virtual std::optional<double> step_floor() const { return std::nullopt; }
  virtual std::unique_ptr<Reward> clone() const = 0;
  /// Takes other's episode state, as a copy would have it, without allocating once this reward
  /// has held an episode as long (the deadline-safe shield copies episodes every step).
  /// @throws InvalidArgument if other is another class of reward.
  virtual void assign(const Reward& other) = 0;
};

/// clone() and assign() of a reward class Self that copies as a whole (its copy constructor and
/// copy assignment).
template <class Self>
class CopyableReward : public Reward {
 public:
  std::unique_ptr<Reward> clone() const override {
    return std::make_unique<Self>(static_cast<const Self&>(*this));
  }
  void assign(const Reward& other) override {
    const Self* same = dynamic_cast<const Self*>(&other);
    require(same != nullptr, "Reward::assign: a {} reward cannot take the episode of a {} reward",
            to_string(kind()), to_string(other.kind()));
    static_cast<Self&>(*this) = *same;
  }
};

/// The reward of `kind` for `task` at `deadline`.
/// @throws InvalidArgument if the kind does not apply (native on a task other than pendulum, stl
/// with a spec that does not parse, a normalized STL variant on a task that gives its own spec)
/// or a parameter is out of range (reach_reward <= fail_reward).
std::unique_ptr<Reward> make_reward(RewardKind kind, const task::Task& task, int deadline,
                                    const RewardParameters& parameters = {});

}  // namespace dsrl::reward
