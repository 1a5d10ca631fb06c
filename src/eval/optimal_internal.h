#pragma once
// What the three parts of the optimal-rate bracket share: the convex relaxation of linear plants
// (optimal_relaxation.cpp, the upper bound and the QP seeds), the shooting witness search
// (optimal_shooting.cpp, the lower bound) and the driver that runs them per state
// (optimal.cpp).

#include <chrono>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include "dsrl/core/random.h"
#include "dsrl/core/sets.h"
#include "dsrl/env/env.h"
#include "dsrl/eval/optimal.h"
#include "dsrl/plant/plant.h"
#include "dsrl/task/task.h"

namespace dsrl::eval::detail {

using Clock = std::chrono::steady_clock;

constexpr double kInfinity = std::numeric_limits<double>::infinity();

// The shooting search aims at the inner 80 % of the target (and the relaxation's seeds at the
// centre, or, for a set without one, at least 20 % of its scale inside it).
constexpr double kTargetDepth = 0.8;

// A length scale of one set (not a union), for margins and for normalising distances: the
// reach threshold of a set with a centre (a ball's radius, a bounded box's smallest half-width);
// a ball over chosen coordinates' radius; otherwise, and for a point-like box, the half-width of
// the task's observation box along what the set bounds (the coordinates with a finite bound; the
// normal of a half-space; for a polytope the narrowest of its rows and finite widths); for an
// expression set, in g's units, a quarter of g's spread over the observation box's centre and
// face centres (1 if g is constant there). Always > 0.
double set_scale(const Region& member, const task::Task& task);

// ---- relaxation (optimal_relaxation.cpp) ------------------------------------------------------

// Convex relaxation for linear plants: x_k = Ad^k s0 + sum_j Ad^(k-1-j) Bd u_j is affine in the
// actions, so min over the action box of the gap between x_k and the target is a convex QP.
class LinearRelaxation {
 public:
  LinearRelaxation(const plant::LinearPlant& plant, const task::Task& task, int deadline,
                   const Vector& s0);

  // The first k in 1..T at which the target cannot be ruled out; 0 if every k is certified.
  // Adds the QP iterations spent to *iterations.
  int first_unrefuted_step(int* iterations) const;

  // Actions that bring x_k as close to the centre of the target's `member` (an index into
  // members()) as the box allows, then hold it there greedily (one-step QP per step) until the
  // deadline. A set without a centre is aimed at a margin inside its faces.
  std::vector<Vector> seed(int k, int member, const plant::LinearPlant& plant) const;

 private:
  // True if no action sequence puts x_k in the half-space (exact, up to rounding tolerance).
  bool half_space_unreachable(const HalfSpace& space, int k) const;
  // G_k with columns [Ad^(k-1) Bd, ..., Bd] so that x_k = free_k + G_k [u_0; ...; u_(k-1)].
  Matrix steering(int k) const;
  Vector box_low(int k) const { return lo_.replicate(k, 1); }
  Vector box_high(int k) const { return hi_.replicate(k, 1); }

  const task::Task& task_;
  int deadline_;
  int n_, m_;
  std::vector<Vector> free_;      // Ad^k s0
  std::vector<Matrix> powers_b_;  // Ad^k Bd
  Vector lo_, hi_;
};

// ---- shooting (optimal_shooting.cpp) ----------------------------------------------------------

// Shooting: the action sequence is the decision variable (scaled to z in [-1, 1]); the cost is a
// sum of squared hinges that is zero exactly when the state at the aimed step is inside the
// target with a margin and every state 1..T keeps a margin from every unsafe set and the limits.
class Shooter {
 public:
  // `reached`: the episode has reached the target before s0, so the search only keeps it safe
  // (aim at step no_aim(): no target hinge) and a rollout is deadline-safe without a reach.
  Shooter(const task::Task& task, int deadline, const Vector& s0, bool reached = false);

  int size() const { return T_ * m_; }
  bool reached() const { return reached_; }
  // The aimed step that switches the target hinge off.
  int no_aim() const { return T_ + 1; }
  int deadline() const { return T_; }
  const plant::LinearPlant* linear() const { return linear_; }

  // Actions (deadline entries) scaled to z, clamped to [-1, 1].
  Vector to_z(const std::vector<Vector>& actions) const;

  // Rolls z out (filling x_) and returns the cost for aiming at step k; +inf if the plant diverged.
  double rollout(const Vector& z, int k);

  // Gradient in z of the cost of the last rollout, by the adjoint recursion over the step
  // Jacobians (exact for linear plants, forward differences of plant::step otherwise).
  void gradient(int k, Vector& grad);

  // Whether the last rollout's states are deadline-safe (the search's own cheap test; witnesses
  // are confirmed by replay_deadline_safe).
  bool last_rollout_deadline_safe() const;
  const std::vector<Vector>& last_actions() const { return u_; }

  // The cost of state x at step j when aiming at step k: the target hinge at j == k, a lighter
  // one after it (staying in the target is not required, but it keeps plants that can escape to
  // infinity bounded until the deadline), and at every step the unsafe and limit hinges. A union
  // target's hinge is that of the member x is relatively closest to; a union of unsafe sets is a
  // hinge per member.
  double state_cost(const Vector& x, int j, int k, Vector* gradient);

  // A seed for plants without a QP: a greedy closed-loop rollout that at each step picks, among
  // candidate actions (the grid {-1, 0, 1}^m of the scaled box, or its centre and axes when m is
  // large, plus `extra` random ones), the one whose hold over `lookahead` steps ends closest to
  // the target's centre (for a set without one: deepest inside it) without touching an unsafe set
  // or the limits.
  Vector greedy_seed(int lookahead, int extra, Rng& rng);

 private:
  // The cost of state x_j when aiming at step k; with `gradient`, its gradient in x_j too.
  double stage_cost(int j, int k, Vector* gradient) { return state_cost(x_[j], j, k, gradient); }
  void step_jacobians();
  // How far x is from the target for greedy_seed, relative to the target's size.
  double aim_cost(const Vector& x);

  struct Member {
    const Region* set;
    double scale;  // set_scale
  };

  const task::Task& task_;
  std::unique_ptr<plant::Plant> plant_;
  const plant::LinearPlant* linear_;
  int T_, n_, m_;
  bool reached_;
  Vector center_, half_;
  std::vector<Vector> x_, u_;
  std::vector<Matrix> jac_x_, jac_u_;
  std::vector<Member> target_, unsafe_;
  Vector sd_grad_;
};

struct StartOutcome {
  bool success = false;
  int iterations = 0;
};

// Projected gradient with Barzilai-Borwein steps and Armijo backtracking from z, aiming at step k.
// Every accepted iterate's trajectory is tested; the first deadline-safe one that also passes the
// environment replay (for a reached shooter: a replay that stays safe) ends the search, filling
// *witness and *reach_step.
StartOutcome descend(Shooter& shooter, const task::Task& task, const Vector& s0, Vector z, int k,
                     int max_iterations, Clock::time_point deadline_time,
                     std::vector<Vector>* witness, std::optional<int>* reach_step);

// ---- the search's starts (optimal.cpp) --------------------------------------------------------

// @throws InvalidArgument naming the first limit < 1.
void check_budget(const SearchBudget& budget);
// When a search with this budget must stop (time_point::max() without a wall-clock limit).
Clock::time_point stop_time(const SearchBudget& budget);

// Starts as (aimed step, initial z), tried in order, then random ones aimed in [k_random_low, T].
struct Starts {
  std::vector<std::pair<int, Vector>> seeds;
  int k_random_low = 1;
};

// The structured starts from the shooter's s0. Linear plants (not reached): QP seeds aimed at the
// first steps the relaxation allows, result.first_relaxed_step set and, if the relaxation
// certifies every step, result.status = unreachable and no seeds. Otherwise greedy rollouts
// (reached shooters aim nowhere).
Starts structured_starts(Shooter& shooter, const task::Task& task, const Vector& s0, Rng& rng,
                         PointResult& result);

// Runs the starts, then random ones, until a witness (result.status = witness, actions,
// reach_step) or the budget's end; adds the starts and iterations spent to result.
void run_starts(Shooter& shooter, const task::Task& task, const Vector& s0, const Starts& starts,
                Rng& rng, const SearchBudget& budget, Clock::time_point stop, PointResult& result);

// The environment witness replays play: env::Env's judging of reach, collisions and failures on
// plain observations; the reward (ds unless a discrete task needs ds-pac) is not read.
env::Env judging_env(const task::Task& task, int deadline,
                     reward::RewardKind reward = reward::RewardKind::ds);

// The episode from s0 under `actions` (deadline entries) with env::Env's semantics, already
// reached: true if no state 1..deadline is unsafe or outside the limits.
bool replay_stays_safe(const task::Task& task, int deadline, const Vector& s0,
                       const std::vector<Vector>& actions);

}  // namespace dsrl::eval::detail
