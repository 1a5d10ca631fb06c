#include "dsrl/eval/optimal.h"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <mutex>
#include <thread>

#include "dsrl/core/error.h"
#include "dsrl/env/env.h"

namespace dsrl::eval {

namespace {

using Clock = std::chrono::steady_clock;

constexpr double kInfinity = std::numeric_limits<double>::infinity();

void check_budget(const SearchBudget& budget) {
  require(budget.max_iterations >= 1,
          fmt::format("search budget: max_iterations must be >= 1 (got {})", budget.max_iterations));
  require(budget.max_starts >= 1,
          fmt::format("search budget: max_starts must be >= 1 (got {})", budget.max_starts));
  require(budget.max_seconds > 0.0,
          fmt::format("search budget: max_seconds must be > 0 (got {})", budget.max_seconds));
}

void check_task(const task::Task& task) {
  require(!task.actions().is_discrete(),
          fmt::format("optimal: task '{}' has discrete actions; the bracket needs a box of "
                      "actions (use the discrete witness search for discrete tasks)",
                      task.name()));
}

int resolve_deadline(const task::Task& task, int deadline) {
  require(deadline >= 0, fmt::format("optimal: deadline must be >= 1 (got {})", deadline));
  return deadline == 0 ? task.deadline() : deadline;
}

// ---------------------------------------------------------------------------------------------
// Convex relaxation for linear plants: x_k = Ad^k s0 + sum_j Ad^(k-1-j) Bd u_j is affine in the
// actions, so min over the action box of the gap between x_k and the target is a convex QP.

// The gap f(x) whose sublevel set {f <= threshold} is the target: ||x - c||^2 <= r^2 for a ball,
// dist(x, box)^2 <= 0 for a box. With to_center, ||x - c||^2 for either (used to build seeds that
// aim at the middle of the target).
struct TargetGap {
  const Region* target = nullptr;
  bool to_center = false;

  double threshold() const {
    if (to_center) return 0.0;
    return target->is_ball() ? target->ball().radius() * target->ball().radius() : 0.0;
  }
  double value(const Vector& x, Vector& gradient) const {
    if (to_center || target->is_ball()) {
      gradient = x - target->center();
    } else {
      const Box& box = target->bounding_box();
      gradient = x - x.cwiseMax(box.low()).cwiseMin(box.high());
    }
    const double v = gradient.squaredNorm();
    gradient *= 2.0;
    return v;
  }
};

struct QpResult {
  Vector u;
  double value = kInfinity;
  bool reachable = false;  ///< value <= threshold at u
  bool certified = false;  ///< a lower bound on the minimum exceeds the threshold
  int iterations = 0;
};

// FISTA on min over u in [lo, hi] of gap(G u + h), with the Frank-Wolfe lower bound
// f(u) + min_{v in box} grad(u)' (v - u) <= min f as the unreachability certificate (valid
// because f is convex). Stops early on either decision unless `minimise` asks for the minimiser.
QpResult solve_step_qp(const Matrix& G, const Vector& h, const TargetGap& gap, const Vector& lo,
                       const Vector& hi, const Vector& start, int max_iterations, bool minimise) {
  const Eigen::SelfAdjointEigenSolver<Matrix> eig(G * G.transpose(), Eigen::EigenvaluesOnly);
  double lipschitz = 2.0 * eig.eigenvalues().maxCoeff();
  if (!(lipschitz > 1e-300)) lipschitz = 1.0;
  const double threshold = gap.threshold();
  const double tolerance = 1e-9 * threshold + 1e-12;

  QpResult result;
  Vector u = start.cwiseMax(lo).cwiseMin(hi);
  Vector y = u;
  Vector x(h.size()), gx(h.size()), grad(u.size()), u_next(u.size());
  double t = 1.0;
  double previous_value = kInfinity;
  auto evaluate = [&](const Vector& at) {
    x.noalias() = G * at;
    x += h;
    const double v = gap.value(x, gx);
    grad.noalias() = G.transpose() * gx;
    return v;
  };
  for (int it = 0; it < max_iterations; ++it) {
    result.iterations = it + 1;
    evaluate(y);
    u_next = (y - grad / lipschitz).cwiseMax(lo).cwiseMin(hi);
    const double t_next = 0.5 * (1.0 + std::sqrt(1.0 + 4.0 * t * t));
    y = u_next + ((t - 1.0) / t_next) * (u_next - u);
    u = u_next;
    t = t_next;
    if (it % 5 == 4 || it + 1 == max_iterations) {
      const double v = evaluate(u);
      double lower = v;
      for (Eigen::Index i = 0; i < u.size(); ++i)
        lower += std::min(grad[i] * (lo[i] - u[i]), grad[i] * (hi[i] - u[i]));
      result.value = v;
      result.reachable = v <= threshold;
      result.certified = lower > threshold + tolerance;
      if (!minimise && (result.reachable || result.certified)) break;
      if (minimise && v - lower <= 1e-12 * (1.0 + v)) break;
      // Adaptive restart (O'Donoghue & Candes): momentum that increases f is dropped.
      if (v > previous_value) {
        y = u;
        t = 1.0;
      }
      previous_value = v;
    }
  }
  result.u = u;
  return result;
}

class LinearRelaxation {
 public:
  LinearRelaxation(const plant::LinearPlant& plant, const task::Task& task, int deadline,
                   const Vector& s0)
      : task_(task), deadline_(deadline), n_(plant.state_dim()), m_(plant.action_dim()) {
    const Matrix& Ad = plant.Ad();
    const Matrix& Bd = plant.Bd();
    free_.resize(deadline + 1);
    powers_b_.resize(deadline);
    free_[0] = s0;
    Matrix p = Bd;
    for (int k = 1; k <= deadline; ++k) {
      free_[k] = Ad * free_[k - 1];
      powers_b_[k - 1] = p;  // Ad^(k-1) Bd
      p = Ad * p;
    }
    lo_ = task.actions().bounds().low();
    hi_ = task.actions().bounds().high();
  }

  // G_k with columns [Ad^(k-1) Bd, ..., Bd] so that x_k = free_k + G_k [u_0; ...; u_(k-1)].
  Matrix steering(int k) const {
    Matrix G(n_, k * m_);
    for (int j = 0; j < k; ++j) G.middleCols(j * m_, m_) = powers_b_[k - 1 - j];
    return G;
  }
  Vector box_low(int k) const { return lo_.replicate(k, 1); }
  Vector box_high(int k) const { return hi_.replicate(k, 1); }

  // The first k in 1..T at which the target cannot be ruled out; 0 if every k is certified.
  int first_unrefuted_step(int* iterations) const {
    const TargetGap gap{&task_.target(), false};
    Vector warm = 0.5 * (lo_ + hi_);
    for (int k = 1; k <= deadline_; ++k) {
      const QpResult r =
          solve_step_qp(steering(k), free_[k], gap, box_low(k), box_high(k), warm, 4000, false);
      *iterations += r.iterations;
      if (!r.certified) return k;
      warm.resize((k + 1) * m_);
      warm.head(k * m_) = r.u;
      warm.tail(m_) = 0.5 * (lo_ + hi_);
    }
    return 0;
  }

  // Actions that bring x_k as close to the target's centre as the box allows, then hold it there
  // greedily (one-step QP per step) until the deadline.
  std::vector<Vector> seed(int k, const plant::LinearPlant& plant) const {
    const TargetGap to_center{&task_.target(), true};
    const Vector mid = 0.5 * (lo_ + hi_);
    const QpResult r = solve_step_qp(steering(k), free_[k], to_center, box_low(k), box_high(k),
                                     mid.replicate(k, 1), 2000, true);
    std::vector<Vector> actions(deadline_, mid);
    for (int j = 0; j < k; ++j) actions[j] = r.u.segment(j * m_, m_);
    Vector x = free_[k] + steering(k) * r.u;
    for (int j = k; j < deadline_; ++j) {
      const Vector h = plant.Ad() * x;
      const QpResult one = solve_step_qp(plant.Bd(), h, to_center, lo_, hi_, mid, 200, true);
      actions[j] = one.u;
      x = h + plant.Bd() * one.u;
    }
    return actions;
  }

 private:
  const task::Task& task_;
  int deadline_;
  int n_, m_;
  std::vector<Vector> free_;      // Ad^k s0
  std::vector<Matrix> powers_b_;  // Ad^k Bd
  Vector lo_, hi_;
};

// ---------------------------------------------------------------------------------------------
// Shooting: the action sequence is the decision variable (scaled to z in [-1, 1]); the cost is a
// sum of squared hinges that is zero exactly when the state at the aimed step is inside the
// target with a margin and every state 1..T keeps a margin from every unsafe set and the limits.

constexpr double kTargetDepth = 0.8;     // aim at the inner 80 % of the target
constexpr double kUnsafeMargin = 0.1;    // keep 10 % of an unsafe set's size away from it
constexpr double kLimitMargin = 0.01;    // and 1 % of the limit box's width from its faces
constexpr double kUnsafeWeight = 10.0;
constexpr double kLimitWeight = 10.0;
constexpr double kStayWeight = 0.3;

// Signed distance to a region and its gradient in x (analytic for a ball, central differences
// for a box, whose signed distance is piecewise smooth).
double signed_distance(const Region& region, const Vector& x, Vector& gradient) {
  if (region.is_ball()) {
    const Vector diff = x - region.ball().center();
    const double norm = diff.norm();
    gradient = norm > 0.0 ? Vector(diff / norm) : Vector::Zero(x.size());
    return norm - region.ball().radius();
  }
  gradient.resize(x.size());
  Vector probe = x;
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const double h = 1e-7 * std::max(1.0, std::abs(x[i]));
    probe[i] = x[i] + h;
    const double up = region.signed_distance(probe);
    probe[i] = x[i] - h;
    const double down = region.signed_distance(probe);
    probe[i] = x[i];
    gradient[i] = (up - down) / (2.0 * h);
  }
  return region.signed_distance(x);
}

class Shooter {
 public:
  Shooter(const task::Task& task, int deadline, const Vector& s0)
      : task_(task),
        plant_(task.plant().clone()),
        linear_(dynamic_cast<const plant::LinearPlant*>(plant_.get())),
        T_(deadline),
        n_(task.state_dim()),
        m_(task.actions().dim()),
        center_(task.actions().bounds().center()),
        half_(task.actions().bounds().half_width()),
        x_(deadline + 1, Vector::Zero(task.state_dim())),
        u_(deadline, Vector::Zero(task.actions().dim())) {
    x_[0] = s0;
    if (!linear_) {
      jac_x_.assign(T_, Matrix::Zero(n_, n_));
      jac_u_.assign(T_, Matrix::Zero(n_, m_));
    }
  }

  int size() const { return T_ * m_; }
  int deadline() const { return T_; }
  const plant::LinearPlant* linear() const { return linear_; }

  Vector to_z(const std::vector<Vector>& actions) const {
    Vector z(size());
    for (int j = 0; j < T_; ++j) {
      for (int i = 0; i < m_; ++i)
        z[j * m_ + i] = half_[i] > 0.0 ? (actions[j][i] - center_[i]) / half_[i] : 0.0;
    }
    return z.cwiseMax(-1.0).cwiseMin(1.0);
  }
  std::vector<Vector> actions(const Vector& z) const {
    std::vector<Vector> out(T_);
    for (int j = 0; j < T_; ++j) out[j] = center_ + half_.cwiseProduct(z.segment(j * m_, m_));
    return out;
  }

  // Rolls z out (filling x_) and returns the cost for aiming at step k; +inf if the plant diverged.
  double rollout(const Vector& z, int k) {
    double cost = 0.0;
    for (int j = 0; j < T_; ++j) {
      u_[j] = center_ + half_.cwiseProduct(z.segment(j * m_, m_));
      if (plant_->step(x_[j], u_[j], x_[j + 1]) == plant::StepStatus::diverged) return kInfinity;
      cost += stage_cost(j + 1, k, nullptr);
    }
    return std::isfinite(cost) ? cost : kInfinity;
  }

  // Gradient in z of the cost of the last rollout, by the adjoint recursion over the step
  // Jacobians (exact for linear plants, forward differences of plant::step otherwise).
  void gradient(int k, Vector& grad) {
    grad.resize(size());
    if (!linear_) step_jacobians();
    Vector lambda(n_), stage(n_);
    stage_cost(T_, k, &lambda);
    for (int j = T_ - 1; j >= 0; --j) {
      const Matrix& B = linear_ ? linear_->Bd() : jac_u_[j];
      grad.segment(j * m_, m_) = half_.cwiseProduct(B.transpose() * lambda);
      if (j >= 1) {
        const Matrix& A = linear_ ? linear_->Ad() : jac_x_[j];
        stage_cost(j, k, &stage);
        lambda = stage + A.transpose() * lambda;
      }
    }
  }

  // Whether the last rollout's states are deadline-safe (the search's own cheap test; witnesses
  // are confirmed by replay_deadline_safe).
  bool last_rollout_deadline_safe() const {
    bool reached = false;
    for (int j = 1; j <= T_; ++j) {
      if (!task_.within_limits(x_[j]) || task_.in_unsafe(x_[j])) return false;
      reached = reached || task_.target().contains(x_[j]);
    }
    return reached;
  }
  const std::vector<Vector>& last_actions() const { return u_; }

 private:
  // The cost of state x_j when aiming at step k; with `gradient`, its gradient in x_j too.
  double stage_cost(int j, int k, Vector* gradient) { return state_cost(x_[j], j, k, gradient); }

 public:
  // The cost of state x at step j when aiming at step k: the target hinge at j == k, a lighter
  // one after it (staying in the target is not required, but it keeps plants that can escape to
  // infinity bounded until the deadline), and at every step the unsafe and limit hinges.
  double state_cost(const Vector& x, int j, int k, Vector* gradient) {
    double cost = 0.0;
    if (gradient) gradient->setZero(n_);
    if (j >= k) {
      const double weight = j == k ? 1.0 : kStayWeight;
      const Region& target = task_.target();
      const double mu = target.reach_threshold();
      const double excess = signed_distance(target, x, sd_grad_) + (1.0 - kTargetDepth) * mu;
      if (excess > 0.0) {
        cost += weight * (excess / mu) * (excess / mu);
        if (gradient) *gradient += (2.0 * weight * excess / (mu * mu)) * sd_grad_;
      }
    }
    for (const Region& unsafe : task_.unsafe()) {
      const double size = unsafe.reach_threshold();
      const double shortfall = kUnsafeMargin * size - signed_distance(unsafe, x, sd_grad_);
      if (shortfall > 0.0) {
        cost += kUnsafeWeight * (shortfall / size) * (shortfall / size);
        if (gradient) *gradient -= (2.0 * kUnsafeWeight * shortfall / (size * size)) * sd_grad_;
      }
    }
    if (const auto& limit = task_.state_limit()) {
      for (int i = 0; i < n_; ++i) {
        const double width = std::max(limit->high()[i] - limit->low()[i], 1e-12);
        const double over = x[i] - (limit->high()[i] - kLimitMargin * width);
        const double under = (limit->low()[i] + kLimitMargin * width) - x[i];
        const double excess = std::max(over, under);
        if (excess > 0.0) {
          cost += kLimitWeight * (excess / width) * (excess / width);
          if (gradient)
            (*gradient)[i] += (over > under ? 1.0 : -1.0) * 2.0 * kLimitWeight * excess /
                              (width * width);
        }
      }
    }
    return cost;
  }

  // A seed for plants without a QP: a greedy closed-loop rollout that at each step picks, among
  // candidate actions (the grid {-1, 0, 1}^m of the scaled box, or its centre and axes when m is
  // large, plus `extra` random ones), the one whose hold over `lookahead` steps ends closest to
  // the target's centre without touching an unsafe set or the limits.
  Vector greedy_seed(int lookahead, int extra, Rng& rng) {
    std::vector<Vector> candidates;
    if (m_ <= 4) {
      int count = 1;
      for (int i = 0; i < m_; ++i) count *= 3;
      for (int c = 0; c < count; ++c) {
        Vector z(m_);
        for (int i = 0, code = c; i < m_; ++i, code /= 3) z[i] = (code % 3) - 1.0;
        candidates.push_back(z);
      }
    } else {
      candidates.push_back(Vector::Zero(m_));
      for (int i = 0; i < m_; ++i) {
        for (double sign : {-1.0, 1.0}) {
          candidates.push_back(Vector::Zero(m_));
          candidates.back()[i] = sign;
        }
      }
    }
    const size_t fixed = candidates.size();
    candidates.resize(fixed + extra, Vector(m_));
    const Vector& c_target = task_.target().center();
    const double mu = task_.target().reach_threshold();
    Vector z = Vector::Zero(size());
    Vector x = x_[0], y(n_), next(n_), u(m_);
    for (int j = 0; j < T_; ++j) {
      for (size_t e = fixed; e < candidates.size(); ++e)
        for (int i = 0; i < m_; ++i) candidates[e][i] = rng.uniform(-1.0, 1.0);
      double best_cost = kInfinity;
      Vector best = Vector::Zero(m_);
      for (const Vector& candidate : candidates) {
        u = center_ + half_.cwiseProduct(candidate);
        y = x;
        double cost = 0.0;
        for (int l = 0; l < lookahead && std::isfinite(cost); ++l) {
          if (plant_->step(y, u, next) == plant::StepStatus::diverged) {
            cost = kInfinity;
            break;
          }
          y = next;
          cost += (y - c_target).squaredNorm() / (mu * mu) + state_cost(y, 0, 1, nullptr);
        }
        if (cost < best_cost) {
          best_cost = cost;
          best = candidate;
        }
      }
      z.segment(j * m_, m_) = best;
      u = center_ + half_.cwiseProduct(best);
      if (plant_->step(x, u, next) == plant::StepStatus::diverged) break;
      x = next;
    }
    return z;
  }

 private:
  void step_jacobians() {
    Vector xp(n_), up(m_), next(n_);
    for (int j = 0; j < T_; ++j) {
      for (int i = 0; i < n_; ++i) {
        const double h = 1e-6 * std::max(1.0, std::abs(x_[j][i]));
        xp = x_[j];
        xp[i] += h;
        const bool ok = plant_->step(xp, u_[j], next) == plant::StepStatus::ok;
        jac_x_[j].col(i) = ok ? Vector((next - x_[j + 1]) / h) : Vector::Zero(n_);
      }
      for (int i = 0; i < m_; ++i) {
        const double h = 1e-6 * std::max(1.0, std::abs(u_[j][i]));
        up = u_[j];
        up[i] += h;
        const bool ok = plant_->step(x_[j], up, next) == plant::StepStatus::ok;
        jac_u_[j].col(i) = ok ? Vector((next - x_[j + 1]) / h) : Vector::Zero(n_);
      }
    }
  }

  const task::Task& task_;
  std::unique_ptr<plant::Plant> plant_;
  const plant::LinearPlant* linear_;
  int T_, n_, m_;
  Vector center_, half_;
  std::vector<Vector> x_, u_;
  std::vector<Matrix> jac_x_, jac_u_;
  Vector sd_grad_;
};

struct StartOutcome {
  bool success = false;
  int iterations = 0;
};

// Projected gradient with Barzilai-Borwein steps and Armijo backtracking from z, aiming at step k.
// Every accepted iterate's trajectory is tested; the first deadline-safe one that also passes the
// environment replay ends the search.
StartOutcome descend(Shooter& shooter, const task::Task& task, const Vector& s0, Vector z, int k,
                     int max_iterations, Clock::time_point deadline_time,
                     std::vector<Vector>* witness, std::optional<int>* reach_step) {
  StartOutcome outcome;
  double cost = shooter.rollout(z, k);
  if (!std::isfinite(cost)) return outcome;
  auto confirmed = [&]() {
    if (!shooter.last_rollout_deadline_safe()) return false;
    const std::vector<Vector> actions = shooter.last_actions();
    const auto reach = replay_deadline_safe(task, shooter.deadline(), s0, actions);
    if (!reach) return false;
    *witness = actions;
    *reach_step = reach;
    return true;
  };
  if (confirmed()) {
    outcome.success = true;
    return outcome;
  }
  Vector grad, grad_next, z_next;
  shooter.gradient(k, grad);
  double alpha = 1.0 / std::max(grad.lpNorm<Eigen::Infinity>(), 1e-12);
  for (int it = 0; it < max_iterations; ++it) {
    outcome.iterations = it + 1;
    if (Clock::now() > deadline_time) break;
    bool accepted = false;
    double cost_next = kInfinity;
    for (int backtrack = 0; backtrack < 30; ++backtrack) {
      z_next = (z - alpha * grad).cwiseMax(-1.0).cwiseMin(1.0);
      const double decrease = grad.dot(z_next - z);
      if ((z_next - z).lpNorm<Eigen::Infinity>() < 1e-12) break;
      cost_next = shooter.rollout(z_next, k);
      if (cost_next <= cost + 1e-4 * decrease) {
        accepted = true;
        break;
      }
      alpha *= 0.25;
    }
    if (!accepted) break;  // projected-stationary point: a local minimum of the penalty
    if (confirmed()) {
      outcome.success = true;
      return outcome;
    }
    shooter.gradient(k, grad_next);
    const Vector s = z_next - z;
    const Vector y = grad_next - grad;
    const double sy = s.dot(y);
    alpha = sy > 1e-300 ? std::clamp(s.squaredNorm() / sy, 1e-8, 1e4) : std::min(4.0 * alpha, 1e4);
    z.swap(z_next);
    grad.swap(grad_next);
    cost = cost_next;
    if (cost <= 0.0) break;  // every hinge satisfied yet not deadline-safe: nothing left to push
  }
  return outcome;
}

std::string method_text(bool linear) {
  if (linear) {
    return "lo: shooting witness (projected gradient on hinge penalties, QP seeds, random "
           "restarts) replayed through env semantics; hi: convex relaxation ignoring unsafe sets "
           "(box-constrained QP per k <= T, Frank-Wolfe certificate)";
  }
  return "lo: shooting witness (projected gradient, finite-difference step Jacobians + adjoint, "
         "random restarts) replayed through env semantics; hi: 1 (no sound bound for nonlinear "
         "plants)";
}

}  // namespace

SearchBudget SearchBudget::combine(const SearchBudget& other) const {
  return {std::min(max_iterations, other.max_iterations), std::min(max_starts, other.max_starts),
          std::min(max_seconds, other.max_seconds)};
}

std::string to_string(PointStatus status) {
  switch (status) {
    case PointStatus::witness: return "witness";
    case PointStatus::unreachable: return "unreachable";
    case PointStatus::undecided: return "undecided";
  }
  return "undecided";
}

std::optional<int> replay_deadline_safe(const task::Task& task, int deadline, const Vector& s0,
                                        const std::vector<Vector>& actions) {
  require(deadline >= 1, fmt::format("replay: deadline must be >= 1 (got {})", deadline));
  require(static_cast<int>(actions.size()) >= deadline,
          fmt::format("replay: {} actions for deadline {}", actions.size(), deadline));
  env::EnvConfig config;
  config.reward = reward::RewardKind::ds;
  config.observation = env::ObservationKind::plain;
  config.deadline = deadline;
  env::Env env(task, config);
  env.reset(s0);
  for (int j = 0; j < deadline && !env.episode_done(); ++j) {
    require(actions[j].size() == task.actions().dim(),
            fmt::format("replay: action {} has {} entries, the task takes {}", j + 1,
                        actions[j].size(), task.actions().dim()));
    env.step(actions[j]);
  }
  const env::EpisodeSummary& summary = env.summary();
  if (!summary.deadline_safe) return std::nullopt;
  return summary.reach_step;
}

PointResult bracket_point(const task::Task& task, int deadline, const Vector& s0, Rng& rng,
                          const SearchBudget& budget) {
  check_task(task);
  check_budget(budget);
  deadline = resolve_deadline(task, deadline);
  require(s0.size() == task.state_dim() && s0.allFinite(),
          fmt::format("optimal: initial state must have {} finite entries", task.state_dim()));
  const Clock::time_point stop =
      std::isfinite(budget.max_seconds)
          ? Clock::now() + std::chrono::duration_cast<Clock::duration>(
                               std::chrono::duration<double>(budget.max_seconds))
          : Clock::time_point::max();

  PointResult result;
  result.initial_state = s0;
  Shooter shooter(task, deadline, s0);

  // Starts: (aimed step k, initial actions). Linear plants get QP seeds aimed at the first steps
  // the relaxation allows; every plant gets the box centre and then random sequences.
  std::vector<std::pair<int, Vector>> seeds;
  int k_first = 1;
  if (const plant::LinearPlant* linear = shooter.linear()) {
    const LinearRelaxation relaxation(*linear, task, deadline, s0);
    k_first = relaxation.first_unrefuted_step(&result.iterations);
    result.first_relaxed_step = k_first;
    if (k_first == 0) {
      result.status = PointStatus::unreachable;
      return result;
    }
    std::vector<int> aims = {k_first, std::min(deadline, k_first + 2), deadline,
                             (k_first + deadline) / 2};
    for (size_t i = 0; i < aims.size(); ++i) {
      if (std::find(aims.begin(), aims.begin() + static_cast<long>(i), aims[i]) !=
          aims.begin() + static_cast<long>(i))
        continue;
      seeds.emplace_back(aims[i], shooter.to_z(relaxation.seed(aims[i], *linear)));
    }
  } else {
    seeds.emplace_back(deadline, shooter.greedy_seed(1, 0, rng));
    seeds.emplace_back(std::max(1, (2 * deadline + 2) / 3), shooter.greedy_seed(3, 0, rng));
    seeds.emplace_back(std::max(1, deadline / 2), shooter.greedy_seed(5, 0, rng));
  }
  const int k_random_low = shooter.linear() ? k_first : std::max(1, deadline / 3);

  for (int start = 0; start < budget.max_starts; ++start) {
    if (Clock::now() > stop) break;
    int k = 0;
    Vector z;
    if (start < static_cast<int>(seeds.size())) {
      k = seeds[start].first;
      z = seeds[start].second;
    } else {
      k = k_random_low + static_cast<int>(rng.uniform_index(deadline - k_random_low + 1));
      if (shooter.linear()) {
        z.resize(shooter.size());
        for (Eigen::Index i = 0; i < z.size(); ++i) z[i] = rng.uniform(-1.0, 1.0);
      } else {
        // Random sequences mostly diverge on plants that escape in finite time; randomised
        // greedy rollouts stay bounded and still differ from start to start.
        z = shooter.greedy_seed(1 + static_cast<int>(rng.uniform_index(6)), 8, rng);
      }
    }
    ++result.starts;
    const StartOutcome outcome = descend(shooter, task, s0, z, k, budget.max_iterations, stop,
                                         &result.actions, &result.reach_step);
    result.iterations += outcome.iterations;
    if (outcome.success) {
      result.status = PointStatus::witness;
      return result;
    }
  }
  return result;
}

OptimalResult optimal_bracket(const task::Task& task, const OptimalConfig& config) {
  check_task(task);
  check_budget(config.budget);
  require(config.points >= 1, fmt::format("optimal: points must be >= 1 (got {})", config.points));
  require(config.threads >= 1,
          fmt::format("optimal: threads must be >= 1 (got {})", config.threads));
  const int deadline = resolve_deadline(task, config.deadline);

  Rng master(config.seed);
  std::vector<Vector> states(config.points, Vector(task.state_dim()));
  for (Vector& s : states) task.initial().sample(master, s);
  std::vector<Rng> generators;
  generators.reserve(config.points);
  for (int i = 0; i < config.points; ++i) generators.push_back(master.split());

  OptimalResult result;
  result.task = task.name();
  result.deadline = deadline;
  result.points = config.points;
  result.per_point.resize(config.points);
  std::atomic<int> next{0};
  std::exception_ptr failure;
  std::mutex failure_mutex;
  auto worker = [&]() {
    try {
      for (int i = next++; i < config.points; i = next++) {
        result.per_point[i] = bracket_point(task, deadline, states[i], generators[i], config.budget);
      }
    } catch (...) {
      const std::lock_guard<std::mutex> lock(failure_mutex);
      if (!failure) failure = std::current_exception();
      next = config.points;
    }
  };
  const int threads = std::min(config.threads, config.points);
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);

  for (const PointResult& p : result.per_point) {
    result.witnesses += p.status == PointStatus::witness;
    result.certified_unreachable += p.status == PointStatus::unreachable;
  }
  const double n = config.points;
  result.p_star_lo = result.witnesses / n;
  result.p_star_hi = 1.0 - result.certified_unreachable / n;
  result.ci95 = {
      wilson_interval(result.witnesses, config.points, config.confidence).lo,
      wilson_interval(config.points - result.certified_unreachable, config.points,
                      config.confidence)
          .hi};
  result.method = method_text(dynamic_cast<const plant::LinearPlant*>(&task.plant()) != nullptr);
  return result;
}

}  // namespace dsrl::eval
