#pragma once
// A reach-avoid task with a deadline (docs/SEMANTICS.md, docs/TASKS.md): a plant, its action space, the initial box,
// the target, the unsafe sets, the deadline T and an optional state-limit box and STL spec.
// A Task is an immutable, checked value; copying it copies (clones) the plant.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dsrl/core/sets.h"
#include "dsrl/plant/plant.h"

namespace dsrl::task {

/// Continuous actions in a box, or a finite set of action vectors.
class ActionSpace {
 public:
  /// @throws InvalidArgument if the box is malformed.
  static ActionSpace box(Vector low, Vector high);
  /// @throws InvalidArgument if the set is empty, ragged or not finite.
  static ActionSpace discrete(std::vector<Vector> actions);

  bool is_discrete() const { return !actions_.empty(); }
  /// Entries of one action vector.
  int dim() const { return bounds_.dim(); }
  /// Number of discrete actions (0 for a box).
  int size() const { return static_cast<int>(actions_.size()); }
  /// The box, or the bounding box of the discrete set.
  const Box& bounds() const { return bounds_; }
  /// Precondition: 0 <= index < size().
  const Vector& action(int index) const;
  const std::vector<Vector>& actions() const { return actions_; }

 private:
  ActionSpace(Box bounds, std::vector<Vector> actions);
  Box bounds_;
  std::vector<Vector> actions_;
};

/// How the state is turned into network inputs before the time/R-MDP features are appended.
struct ObservationFeatures {
  /// 0-based state indices that are angles: each is replaced by (cos, sin).
  std::vector<int> angles;
  /// Scale the other state entries to O(1) by the observation box (Task::observation_box).
  bool scale = true;
};

/// Everything a task is made of, before checking. Task's constructor validates it.
struct TaskDefinition {
  std::string name;
  std::string description;
  std::unique_ptr<plant::Plant> plant;
  std::optional<ActionSpace> actions;
  /// Bounded: initial states are drawn from it.
  std::optional<Box> initial;
  /// Any region: a ball, a box (possibly unbounded), a half-space or a union of these.
  std::optional<Region> target;
  /// Any regions; a union is listed as its members (the task stores them flattened).
  std::vector<Region> unsafe;
  int deadline = 0;
  /// Deadlines the paper's tables use for this task; defaults to {deadline}.
  std::vector<int> deadlines;
  /// Bounded, if given.
  std::optional<Box> state_limit;
  /// STL text over signals x1..xn; "{T}" stands for the deadline. Empty: derived from the sets.
  std::string spec;
  ObservationFeatures features;
};

class Task {
 public:
  /// @throws InvalidArgument naming the field when something is missing or inconsistent: no plant,
  /// a set whose dimension differs from the plant's state, actions whose dimension differs from
  /// the plant's input, deadline < 1, an unbounded initial or limits box, an initial box that is
  /// not inside the state limit, an angle index out of range.
  explicit Task(TaskDefinition definition);
  Task(const Task& other);
  Task& operator=(const Task& other);
  Task(Task&&) noexcept = default;
  Task& operator=(Task&&) noexcept = default;
  ~Task();

  const std::string& name() const { return d_.name; }
  const std::string& description() const { return d_.description; }
  const plant::Plant& plant() const { return *d_.plant; }
  double dt() const { return d_.plant->dt(); }
  int state_dim() const { return d_.plant->state_dim(); }
  const ActionSpace& actions() const { return *d_.actions; }
  const Box& initial() const { return *d_.initial; }
  const Region& target() const { return *d_.target; }
  /// The unsafe sets, each a ball, box or half-space (unions given are listed as their members).
  const std::vector<Region>& unsafe() const { return d_.unsafe; }
  bool is_reach_avoid() const { return !d_.unsafe.empty(); }
  /// "reach-avoid" or "reach".
  std::string kind() const { return is_reach_avoid() ? "reach-avoid" : "reach"; }
  int deadline() const { return d_.deadline; }
  const std::vector<int>& deadlines() const { return d_.deadlines; }
  const std::optional<Box>& state_limit() const { return d_.state_limit; }
  const ObservationFeatures& features() const { return d_.features; }
  /// The spec text as stored ("{T}" unexpanded); derived from target and unsafe sets if none was given.
  const std::string& spec_template() const { return d_.spec; }
  /// The spec with "{T}" replaced by `deadline`. @throws InvalidArgument if deadline < 1.
  std::string spec(int deadline) const;
  /// Signal names of the STL spec: x1..xn.
  std::vector<std::string> signal_names() const;
  /// The box state features are scaled by: the bounding box of the initial box and the target's
  /// finite bounds (an infinite bound stretches nothing); a coordinate of zero width gets
  /// half-width 1. Always bounded.
  const Box& observation_box() const { return *observation_box_; }

  /// The definition this task was built from (its plant cloned): to build a variant that differs
  /// in a few fields.
  TaskDefinition definition() const;

  /// True if x is finite and inside the state limit (if any).
  bool within_limits(const Eigen::Ref<const Vector>& x) const;
  /// True if x lies in some unsafe set.
  bool in_unsafe(const Eigen::Ref<const Vector>& x) const;

 private:
  TaskDefinition d_;
  std::optional<Box> observation_box_;
};

/// The default STL spec of a task's sets: F[1,{T}](in target) and G[1,{T}](outside each unsafe set).
/// A ball is sqrt((x1 - c1)^2 + ...) <= r (> r outside), a box the comparisons of its finite
/// bounds (x1 >= l & x1 <= h; outside x1 < l | x1 > h), a half-space a1*x1 + ... <= b (> b
/// outside), a union its members' conditions in parentheses joined by | (inside) or & (outside).
/// The robustness of each condition is positive inside (outside) and negative outside (inside).
std::string derived_spec(const Region& target, const std::vector<Region>& unsafe);

}  // namespace dsrl::task
