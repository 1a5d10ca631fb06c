// The lower bound of the optimal-rate bracket: the shooting witness search (optimal_internal.h).

#include <algorithm>
#include <cmath>

#include "dsrl/core/error.h"
#include "dsrl/eval/optimal.h"
#include "optimal_internal.h"

namespace dsrl::eval::detail {

namespace {

constexpr double kUnsafeMargin = 0.1;    // keep 10 % of an unsafe set's size away from it
constexpr double kLimitMargin = 0.01;    // and 1 % of the limit box's width from its faces
constexpr double kUnsafeWeight = 10.0;
constexpr double kLimitWeight = 10.0;
constexpr double kStayWeight = 0.3;

// Signed distance to one set and its gradient in x (analytic for a ball, a ball over chosen
// coordinates, a half-space and a polytope (its largest row); central differences for a box, whose
// signed distance is piecewise smooth, and for an expression set).
double signed_distance(const Region& region, const Vector& x, Vector& gradient) {
  if (region.is_coordinate_ball()) {
    const CoordinateBall& ball = region.coordinate_ball();
    const double norm = ball.signed_distance(x) + ball.radius();
    gradient = Vector::Zero(x.size());
    if (norm > 0.0) {
      for (std::size_t k = 0; k < ball.dims().size(); ++k) {
        const int i = ball.dims()[k];
        gradient[i] = (x[i] - ball.center()[static_cast<Eigen::Index>(k)]) / norm;
      }
    }
    return norm - ball.radius();
  }
  if (region.is_polytope()) {
    const Polytope& p = region.polytope();
    Eigen::Index row = 0;
    double largest = -kInfinity;
    for (Eigen::Index r = 0; r < p.A().rows(); ++r) {
      const double d = (p.A().row(r).dot(x) - p.b()[r]) / p.A().row(r).norm();
      if (d > largest) {
        largest = d;
        row = r;
      }
    }
    gradient = p.A().row(row).transpose() / p.A().row(row).norm();
    return largest;
  }
  if (region.is_ball()) {
    const Vector diff = x - region.ball().center();
    const double norm = diff.norm();
    gradient = norm > 0.0 ? Vector(diff / norm) : Vector::Zero(x.size());
    return norm - region.ball().radius();
  }
  if (region.is_half_space()) {
    const HalfSpace& space = region.half_space();
    gradient = space.a() / space.a().norm();
    return space.signed_distance(x);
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

}  // namespace

double set_scale(const Region& member, const task::Task& task) {
  DSRL_ASSERT(!member.is_union());
  if (member.has_center() && member.reach_threshold() > 0.0) return member.reach_threshold();
  const Vector half = task.observation_box().half_width();
  if (member.is_half_space()) {
    const Vector& a = member.half_space().a();
    return a.cwiseAbs().dot(half) / a.norm();
  }
  if (member.is_coordinate_ball()) return member.coordinate_ball().radius();
  if (member.is_polytope()) {
    // The narrowest of its rows' sizes as half-spaces and of its finite widths.
    const Polytope& p = member.polytope();
    double scale = kInfinity;
    for (Eigen::Index r = 0; r < p.A().rows(); ++r) {
      scale = std::min(scale, p.A().row(r).transpose().cwiseAbs().dot(half) / p.A().row(r).norm());
    }
    const Box& bounds = member.bounding_box();
    for (int i = 0; i < bounds.dim(); ++i) {
      const double width = 0.5 * (bounds.high()[i] - bounds.low()[i]);
      if (std::isfinite(width) && width > 0.0) scale = std::min(scale, width);
    }
    return scale;
  }
  if (member.is_expression()) {
    // g has its own units: a quarter of its spread over the observation box's centre and the
    // centres of its faces (it only steers the search; witnesses are replayed).
    const Box& box = task.observation_box();
    Vector x = box.center();
    double low = kInfinity, high = -kInfinity;
    auto probe = [&] {
      const double g = member.signed_distance(x);
      if (!std::isfinite(g)) return;
      low = std::min(low, g);
      high = std::max(high, g);
    };
    probe();
    for (int i = 0; i < box.dim(); ++i) {
      for (double end : {box.low()[i], box.high()[i]}) {
        x[i] = end;
        probe();
      }
      x[i] = box.center()[i];
    }
    const double spread = 0.25 * (high - low);
    return std::isfinite(spread) && spread > 0.0 ? spread : 1.0;
  }
  // A box with an infinite bound or no width somewhere (a ball's radius is > 0).
  const Box& box = member.box();
  double scale = kInfinity;
  for (int i = 0; i < box.dim(); ++i) {
    const bool low = std::isfinite(box.low()[i]), high = std::isfinite(box.high()[i]);
    if (!low && !high) continue;
    const double width = 0.5 * (box.high()[i] - box.low()[i]);
    scale = std::min(scale, low && high && width > 0.0 ? width : half[i]);
  }
  DSRL_ASSERT(std::isfinite(scale) && scale > 0.0);
  return scale;
}

Shooter::Shooter(const task::Task& task, int deadline, const Vector& s0, bool reached)
    : task_(task),
      plant_(task.plant().clone()),
      linear_(dynamic_cast<const plant::LinearPlant*>(plant_.get())),
      T_(deadline),
      n_(task.state_dim()),
      m_(task.actions().dim()),
      reached_(reached),
      center_(task.actions().bounds().center()),
      half_(task.actions().bounds().half_width()),
      x_(deadline + 1, Vector::Zero(task.state_dim())),
      u_(deadline, Vector::Zero(task.actions().dim())) {
  x_[0] = s0;
  if (!linear_) {
    jac_x_.assign(T_, Matrix::Zero(n_, n_));
    jac_u_.assign(T_, Matrix::Zero(n_, m_));
  }
  for (const Region& member : task.target().members()) target_.push_back({&member, set_scale(member, task)});
  for (const Region& set : task.unsafe()) {
    for (const Region& member : set.members()) unsafe_.push_back({&member, set_scale(member, task)});
  }
}

Vector Shooter::to_z(const std::vector<Vector>& actions) const {
  Vector z(size());
  for (int j = 0; j < T_; ++j) {
    for (int i = 0; i < m_; ++i)
      z[j * m_ + i] = half_[i] > 0.0 ? (actions[j][i] - center_[i]) / half_[i] : 0.0;
  }
  return z.cwiseMax(-1.0).cwiseMin(1.0);
}

double Shooter::rollout(const Vector& z, int k) {
  double cost = 0.0;
  for (int j = 0; j < T_; ++j) {
    u_[j] = center_ + half_.cwiseProduct(z.segment(j * m_, m_));
    if (plant_->step(x_[j], u_[j], x_[j + 1]) == plant::StepStatus::diverged) return kInfinity;
    cost += stage_cost(j + 1, k, nullptr);
  }
  return std::isfinite(cost) ? cost : kInfinity;
}

void Shooter::gradient(int k, Vector& grad) {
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

bool Shooter::last_rollout_deadline_safe() const {
  bool reached = reached_;
  for (int j = 1; j <= T_; ++j) {
    if (!task_.within_limits(x_[j]) || task_.in_unsafe(x_[j])) return false;
    reached = reached || task_.target().contains(x_[j]);
  }
  return reached;
}

double Shooter::state_cost(const Vector& x, int j, int k, Vector* gradient) {
  double cost = 0.0;
  if (gradient) gradient->setZero(n_);
  if (j >= k) {
    const double weight = j == k ? 1.0 : kStayWeight;
    const Member* aim = &target_.front();
    if (target_.size() > 1) {
      double best = kInfinity;
      for (const Member& member : target_) {
        const double relative =
            (member.set->signed_distance(x) + (1.0 - kTargetDepth) * member.scale) / member.scale;
        if (relative < best) {
          best = relative;
          aim = &member;
        }
      }
    }
    const double mu = aim->scale;
    const double excess = signed_distance(*aim->set, x, sd_grad_) + (1.0 - kTargetDepth) * mu;
    if (excess > 0.0) {
      cost += weight * (excess / mu) * (excess / mu);
      if (gradient) *gradient += (2.0 * weight * excess / (mu * mu)) * sd_grad_;
    }
  }
  for (const Member& unsafe : unsafe_) {
    const double size = unsafe.scale;
    const double shortfall = kUnsafeMargin * size - signed_distance(*unsafe.set, x, sd_grad_);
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

Vector Shooter::greedy_seed(int lookahead, int extra, Rng& rng) {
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
        cost += aim_cost(y) + state_cost(y, 0, 1, nullptr);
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

double Shooter::aim_cost(const Vector& x) {
  double best = kInfinity;
  for (const Member& member : target_) {
    double cost = 0.0;
    if (member.set->has_center()) {
      cost = (x - member.set->center()).squaredNorm() / (member.scale * member.scale);
    } else {
      const double excess =
          std::max(0.0, member.set->signed_distance(x) + (1.0 - kTargetDepth) * member.scale);
      cost = (excess / member.scale) * (excess / member.scale);
    }
    best = std::min(best, cost);
  }
  return best;
}

void Shooter::step_jacobians() {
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

StartOutcome descend(Shooter& shooter, const task::Task& task, const Vector& s0, Vector z, int k,
                     int max_iterations, Clock::time_point deadline_time,
                     std::vector<Vector>* witness, std::optional<int>* reach_step) {
  StartOutcome outcome;
  double cost = shooter.rollout(z, k);
  if (!std::isfinite(cost)) return outcome;
  auto confirmed = [&]() {
    if (!shooter.last_rollout_deadline_safe()) return false;
    const std::vector<Vector> actions = shooter.last_actions();
    if (shooter.reached()) {
      if (!replay_stays_safe(task, shooter.deadline(), s0, actions)) return false;
      *witness = actions;
      reach_step->reset();
      return true;
    }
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

}  // namespace dsrl::eval::detail
