#pragma once
// A deadline-safe shield (docs/SHIELD.md): run-time assurance that keeps the deadline wherever a
// witness exists. It wraps any controller (an env::Policy) and always holds a fallback plan, an
// action sequence that under the task's model is deadline-safe from the current state for the
// steps left. Each step it takes the controller's action if a deadline-safe continuation from the
// successor exists, checked in order of cost: the controller's own rollout from there, the
// fallback shifted by one step, a witness search warm-started from the fallback within a per-step
// budget. Otherwise it applies the fallback's next action (an intervention). So from every initial
// state where the first plan exists, the shielded closed loop is deadline-safe under the model,
// whatever the controller.
//
// The model is the task's plant stepped as env::Env steps it (same clipping, same judgement of
// s_1..s_T). A margin makes the shield's judgement conservative (conservative_task): the target
// shrunk, the unsafe sets grown and the state limit shrunk by it, so that a plant the shield does
// not know exactly still keeps the deadline when its states stay within the margin of the model's.

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "dsrl/core/random.h"
#include "dsrl/env/env.h"
#include "dsrl/env/policy.h"
#include "dsrl/eval/optimal.h"
#include "dsrl/task/task.h"

namespace dsrl::shield {

struct ShieldConfig {
  /// The witness search for the first plan at s_0 (when the caller gives none).
  eval::SearchBudget initial_budget;
  /// The warm-started witness search of a step whose cheaper checks failed.
  eval::SearchBudget step_budget{.max_iterations = 30, .max_starts = 2};
  /// False: no witness searches at all. The first plan is then the caller's, else the controller's
  /// own rollout from s_0 if it is deadline-safe (what the C export does).
  bool search = true;
  /// The shield judges states with conservative_task(task, margin). 0: the task's own sets.
  double margin = 0.0;
};

/// The per-step budget from text, a value as OMPL's termination conditions are: "N" (N gradient
/// iterations per start, 1 start), "Xs" or "Xms" (wall clock per step, the default iterations).
/// @throws InvalidArgument naming --shield-budget if it is not such a value or not > 0.
eval::SearchBudget parse_budget(std::string_view text);

/// The task the shield judges with: the target shrunk by `margin` (its points at least margin
/// inside), every unsafe set grown by it, the state limit shrunk by it. Exact for balls, balls over
/// chosen coordinates, half-spaces and polytopes shrunk, and boxes shrunk; a box grown by margin on
/// every face and a polytope grown by margin on every row contain the exact growth (so the shield
/// is still conservative). The initial box is cut to the shrunk limit (the shield never samples it).
/// margin == 0 returns the task itself.
/// @throws InvalidArgument if margin < 0 or not finite, if a set is an expression set (its g has no
/// Euclidean unit), if the margin empties the target (every member) or the state limit, or leaves
/// no initial state inside the shrunk limit.
task::Task conservative_task(const task::Task& task, double margin);

/// How the shield decided one step.
enum class Check {
  controller,  ///< the controller's own rollout from the successor is deadline-safe
  fallback,    ///< the fallback shifted by one step is deadline-safe from the successor
  search,      ///< a warm-started witness search found a plan from the successor
  rejected,    ///< none: the fallback's next action was applied (an intervention)
  pass,        ///< no guarantee: the controller's action passed through unchecked
};
/// "controller", "fallback", "search", "rejected", "pass".
const char* to_string(Check check);

struct StepDecision {
  /// The plant input the shield applies (the controller's action, or the fallback's next one).
  Vector action;
  Check check = Check::pass;
  bool intervened() const { return check == Check::rejected; }
  double seconds = 0.0;  ///< wall-clock time of the decision, the controller's own call included
  /// The calling thread's CPU time of the decision: what it costs without the waits of a shared
  /// machine.
  double cpu_seconds = 0.0;
};

/// Where the first plan came from.
enum class PlanSource { given, search, controller, none };
/// "given", "search", "controller", "none".
const char* to_string(PlanSource source);

/// One shield around one controller, for one episode at a time. Not thread-safe (one per thread,
/// like the policy it wraps).
class Shield {
 public:
  /// `prototype` fixes the model (task, observation, reward, deadline, clipping); `controller` is
  /// called on the episode's observations (one column at a time) and must outlive the shield.
  /// @throws InvalidArgument for a task with discrete actions (the witness search and the plans
  /// are plant inputs), a budget with a limit < 1 (iterations, starts) or <= 0 (seconds), or what
  /// conservative_task throws for config.margin.
  Shield(const env::Env& prototype, env::Policy& controller, ShieldConfig config);

  const env::Env& model() const { return model_; }
  const task::Task& judge() const { return judge_; }
  const ShieldConfig& config() const { return config_; }

  /// Starts an episode at the state of `episode`, which must be at t = 0 (just reset) and have the
  /// model's dimensions. The first plan: `initial_plan` if given (T inputs, checked), else a witness
  /// search at s_0 (config.search), else the controller's own rollout if it is deadline-safe.
  /// Returns where the plan came from (none: no guarantee, the controller passes through).
  /// @throws InvalidArgument if episode is not at its start or does not fit the model, or if a
  /// given plan has the wrong length or input size or is not deadline-safe from s_0.
  PlanSource reset(const env::Env& episode, Rng& rng,
                   std::optional<std::span<const Vector>> initial_plan = std::nullopt);

  /// Decides the input for the current state of `episode` (the same episode as reset's, stepped
  /// by the inputs this shield returned; under a model mismatch its states may differ from the
  /// model's). The caller applies the returned action to its episode.
  /// @throws InvalidArgument if episode has ended, is not one step past the last decision, or
  /// reset was not called; rethrows what the controller throws.
  const StepDecision& step(const env::Env& episode, Rng& rng);

  /// True while a fallback plan exists (from reset on, unless reset found none).
  bool guaranteed() const { return guaranteed_; }
  /// The fallback: T - t inputs, deadline-safe from the current state (empty without guarantee).
  std::span<const Vector> plan() const;

 private:
  bool judge_last(const env::Env& env, bool& reached) const;
  bool controller_rollout(env::Env& env, int steps, bool reached, std::vector<Vector>& actions);
  bool plan_safe(env::Env& env, std::span<const Vector> plan, bool reached);
  void sync(env::Env& env, const env::Env& episode) const;

  env::Env model_;
  task::Task judge_;
  env::Policy& controller_;
  ShieldConfig config_;
  env::Env trial_, rollout_;
  std::vector<Vector> plan_, candidate_;
  int plan_begin_ = 0;  ///< plan_[plan_begin_..] is the fallback
  int t_ = 0;
  bool reached_ = false;
  bool guaranteed_ = false;
  bool started_ = false;
  Matrix observation_, proposal_;
  StepDecision decision_;
};

}  // namespace dsrl::shield
