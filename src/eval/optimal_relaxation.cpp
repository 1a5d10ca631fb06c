// The upper bound of the optimal-rate bracket for linear plants, and the QP seeds of the witness
// search (optimal_internal.h).

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <span>

#include "dsrl/core/error.h"
#include "optimal_internal.h"

namespace dsrl::eval::detail {

namespace {

// The gap f(x) of one set whose sublevel set {f <= threshold} is that set: ||x_D - c||^2 <= r^2
// for a ball (D all coordinates) or a ball over chosen coordinates D, dist(x, box)^2 <= 0 for a box
// (infinite bounds clamp nothing), dist(x, half-space)^2 <= 0 for a half-space, and for a polytope
// the mean over its rows of dist(x, row's half-space)^2 <= 0 (convex, zero exactly on the
// polytope; the mean keeps its gradient's Lipschitz constant at most 2, as for the others). The
// aims of the seeds are gaps too: the squared distance to the centre of a set that has one, else
// to the set shrunk by a margin. An expression set has no convex gap (of() is not called on it).
struct TargetGap {
  enum class Shape { sphere, box, half_space, polytope };
  Shape shape = Shape::sphere;
  Vector point;           // sphere: the centre (on dims)
  std::vector<int> dims;  // sphere: its coordinates; empty: all
  double radius2 = 0;     // sphere: the threshold r^2 (0 when aiming at the centre)
  Vector low, high;       // box
  Vector a;               // half-space a·x <= b
  double b = 0, a_norm2 = 1;
  Matrix A;               // polytope A x <= bs, rows scaled to unit length
  Vector bs;

  static TargetGap of(const Region& set) {
    TargetGap gap;
    switch (set.kind()) {
      case Region::Kind::ball:
        gap.point = set.ball().center();
        gap.radius2 = set.ball().radius() * set.ball().radius();
        break;
      case Region::Kind::coordinate_ball:
        gap.point = set.coordinate_ball().center();
        gap.dims = set.coordinate_ball().dims();
        gap.radius2 = set.coordinate_ball().radius() * set.coordinate_ball().radius();
        break;
      case Region::Kind::box:
        gap.shape = Shape::box;
        gap.low = set.box().low();
        gap.high = set.box().high();
        break;
      case Region::Kind::half_space:
        gap.shape = Shape::half_space;
        gap.a = set.half_space().a();
        gap.b = set.half_space().b();
        gap.a_norm2 = gap.a.squaredNorm();
        break;
      case Region::Kind::polytope: {
        gap.shape = Shape::polytope;
        const Vector norms = set.polytope().A().rowwise().norm();
        gap.A = norms.cwiseInverse().asDiagonal() * set.polytope().A();
        gap.bs = set.polytope().b().cwiseQuotient(norms);
        break;
      }
      case Region::Kind::expression:
      case Region::Kind::set_union: DSRL_ASSERT(false);
    }
    return gap;
  }

  // Where seeds aim: the centre, or `depth` inside every finite face (a box narrower than 2 depth
  // in a coordinate is aimed at its middle there).
  static TargetGap aim(const Region& set, double depth) {
    TargetGap gap;
    if (set.has_center()) {
      gap.point = set.center();
      return gap;
    }
    gap = of(set);
    if (gap.shape == Shape::sphere) {
      gap.radius2 = 0.0;
    } else if (gap.shape == Shape::half_space) {
      gap.b -= depth * std::sqrt(gap.a_norm2);
    } else if (gap.shape == Shape::polytope) {
      gap.bs.array() -= depth;
    } else {
      for (Eigen::Index i = 0; i < gap.low.size(); ++i) {
        const double low = gap.low[i] + depth, high = gap.high[i] - depth;
        if (low <= high) {
          gap.low[i] = low;
          gap.high[i] = high;
        } else {
          gap.low[i] = gap.high[i] = 0.5 * (gap.low[i] + gap.high[i]);
        }
      }
    }
    return gap;
  }

  double threshold() const { return shape == Shape::sphere ? radius2 : 0.0; }
  double value(const Vector& x, Vector& gradient) const {
    if (shape == Shape::half_space) {
      const double excess = std::max(0.0, a.dot(x) - b);
      gradient = (2.0 * excess / a_norm2) * a;
      return excess * excess / a_norm2;
    }
    if (shape == Shape::polytope) {
      const Vector excess = (A * x - bs).cwiseMax(0.0);
      const double rows = static_cast<double>(A.rows());
      gradient = (2.0 / rows) * (A.transpose() * excess);
      return excess.squaredNorm() / rows;
    }
    if (shape == Shape::sphere && !dims.empty()) {
      gradient = Vector::Zero(x.size());
      for (std::size_t k = 0; k < dims.size(); ++k) {
        gradient[dims[k]] = x[dims[k]] - point[static_cast<Eigen::Index>(k)];
      }
    } else if (shape == Shape::sphere) {
      gradient = x - point;
    } else {
      gradient = x - x.cwiseMax(low).cwiseMin(high);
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

}  // namespace

LinearRelaxation::LinearRelaxation(const plant::LinearPlant& plant, const task::Task& task,
                                   int deadline, const Vector& s0)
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

Matrix LinearRelaxation::steering(int k) const {
  Matrix G(n_, k * m_);
  for (int j = 0; j < k; ++j) G.middleCols(j * m_, m_) = powers_b_[k - 1 - j];
  return G;
}

bool LinearRelaxation::half_space_unreachable(const HalfSpace& space, int k) const {
  // min over the action box of a·(free_k + G_k u) = a·free_k + sum_i min(c_i lo_i, c_i hi_i),
  // c = G_k' a: a linear constraint over a box, decided exactly. The tolerance covers the rounding
  // between this sum and the plant's own step-by-step simulation.
  const Vector c = steering(k).transpose() * space.a();
  const Vector lo = box_low(k), hi = box_high(k);
  const double free = space.a().dot(free_[k]);
  double lowest = free, scale = std::abs(free) + std::abs(space.b());
  for (Eigen::Index i = 0; i < c.size(); ++i) {
    lowest += std::min(c[i] * lo[i], c[i] * hi[i]);
    scale += std::abs(c[i]) * std::max(std::abs(lo[i]), std::abs(hi[i]));
  }
  return lowest > space.b() + 1e-9 * scale + 1e-12;
}

int LinearRelaxation::first_unrefuted_step(int* iterations) const {
  // A union is ruled out at step k only if every member is.
  const std::span<const Region> members = task_.target().members();
  std::vector<TargetGap> gaps;
  // An expression set is not convex in general: no step can be ruled out, which is sound.
  if (!task_.target().has_euclidean_distance()) return 1;
  for (const Region& member : members) gaps.push_back(TargetGap::of(member));
  std::vector<Vector> warm(members.size(), 0.5 * (lo_ + hi_));
  for (int k = 1; k <= deadline_; ++k) {
    for (std::size_t i = 0; i < members.size(); ++i) {
      if (members[i].is_half_space()) {
        if (!half_space_unreachable(members[i].half_space(), k)) return k;
        continue;
      }
      const QpResult r =
          solve_step_qp(steering(k), free_[k], gaps[i], box_low(k), box_high(k), warm[i], 4000, false);
      *iterations += r.iterations;
      if (!r.certified) return k;
      warm[i].resize((k + 1) * m_);
      warm[i].head(k * m_) = r.u;
      warm[i].tail(m_) = 0.5 * (lo_ + hi_);
    }
  }
  return 0;
}

std::vector<Vector> LinearRelaxation::seed(int k, int member, const plant::LinearPlant& plant) const {
  const Region& set = task_.target().members()[static_cast<std::size_t>(member)];
  const TargetGap to_center = TargetGap::aim(set, (1.0 - kTargetDepth) * set_scale(set, task_));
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

}  // namespace dsrl::eval::detail
