#pragma once
// What a SAC learner can be taught with (sac_learner.h): demonstrations, deadline-safe input
// sequences from initial states that are replayed through the training environment into a
// demonstration buffer (exact transitions, the training rewards and observations), and a
// demonstrator that the learner asks, from states its own failed episodes went through, for a
// deadline-safe continuation (on-policy corrections, as DAgger asks its expert). The
// demonstrations are used as the literature on learning from demonstrations does: a share of every
// batch (DDPGfD), a behaviour-cloning term filtered by the critics (Nair et al. 2018; SacConfig),
// and episodes that start from states along a demonstration (Nair et al.'s resets to
// demonstration states) until the policy has succeeded from them often enough.
// The agent module knows nothing of how demonstrations are found (run/guide.h finds them with
// eval's witness search).

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "dsrl/core/random.h"
#include "dsrl/core/sets.h"

namespace dsrl::agent {

/// Plant inputs from an initial state whose episode is deadline-safe.
struct Demonstration {
  Vector s0;
  std::vector<Vector> inputs;
};

/// Finds a deadline-safe continuation of an episode in progress.
class Demonstrator {
 public:
  virtual ~Demonstrator() = default;
  /// Writes steps_left plant inputs to `inputs` whose continuation from `state` is deadline-safe
  /// (`reached`: the episode has reached the target already) and returns true, or returns false.
  /// `warm_start`: what the policy did from `state` (at most steps_left inputs; may be empty), a
  /// plan to start a search from. Must be a function of its arguments and rng's state.
  virtual bool continuation(const Vector& state, int steps_left, bool reached,
                            std::span<const Vector> warm_start, Rng& rng,
                            std::vector<Vector>& inputs) = 0;
};

struct GuideConfig {
  /// Episodes that start along a demonstration while the curriculum runs (0: none): at a step
  /// drawn uniformly before the first reach of a demonstration drawn uniformly, with the time,
  /// balance and reached flag the demonstration has there.
  double curriculum_share = 0.5;
  /// When the curriculum ends: its distance starts at curriculum_step and grows by
  /// curriculum_step whenever the last curriculum_window episodes started along a demonstration
  /// were deadline-safe at a rate of curriculum_success or more; the curriculum ends when the
  /// distance reaches the latest first reach of the demonstrations (so a longer task practises
  /// from demonstration states for more windows). Then every episode starts from the initial box.
  int curriculum_step = 3;
  int curriculum_window = 20;
  double curriculum_success = 0.6;
  /// On-policy corrections: after a training episode that is not deadline-safe, ask the
  /// demonstrator from one state the policy went through (drawn uniformly), warm-started from the
  /// policy's own inputs from there, and add its continuation to the demonstration buffer; if none
  /// is found, ask again from the state halfway back to the episode's start, up to
  /// correction_probes times (false: never ask).
  bool corrections = true;
  int correction_probes = 2;
  /// Transitions the demonstration buffer holds (the oldest corrections are overwritten first
  /// once it is full; the initial demonstrations take the first places).
  std::int64_t capacity = 200'000;

  /// @throws InvalidArgument naming the first field out of range.
  void validate() const;
};

struct SacGuide {
  bool enabled = false;  ///< false: the learner is not taught (the rest is ignored)
  GuideConfig config;
  std::vector<Demonstration> demonstrations;  ///< replayed into the buffer at construction
  std::shared_ptr<Demonstrator> demonstrator;  ///< for corrections (may be null: none)
};

/// The entropy target of a learner taught by demonstrations whose SacConfig gives none:
/// -action_dim (SB3's) minus the share of the demonstrations that first reach the target in the
/// last fifth of the deadline (T - reach < T / 5), so between -action_dim and -(action_dim + 1).
/// Why: a squashed Gaussian's entropy falls as its mean nears a face of the action box, so SB3's
/// target keeps a policy's inputs off the bounds, and a policy that has to keep pace with
/// witnesses that barely make the deadline needs the bounds they hold (docs/TRAINING.md); where
/// the witnesses have time to spare, the lower target only sharpens the policy, and late in
/// training that has cost deadline-safe states (the DC motor at T = 30).
/// @throws InvalidArgument if action_dim < 1, deadline < 1, there are no reach steps or one is
/// outside [1, deadline].
double guided_target_entropy(int action_dim, std::span<const int> first_reach_steps, int deadline);

}  // namespace dsrl::agent
