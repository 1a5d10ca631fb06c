#include <algorithm>
#include <cmath>

#include "dsrl/core/error.h"
#include "region_internal.h"
#include "rounding_internal.h"

namespace dsrl::verify {

namespace {

// Relative distance from a ball's boundary within which no decision is made (see the header).
constexpr double kBoundaryMargin = 1e-12;

Relation relate_box_hull(const Box& box, const Vector& lo, const Vector& hi) {
  DSRL_ASSERT(box.dim() == lo.size());
  bool inside = true;
  for (Eigen::Index i = 0; i < lo.size(); ++i) {
    if (hi[i] < box.low()[i] || lo[i] > box.high()[i]) return Relation::disjoint;
    if (lo[i] < box.low()[i] || hi[i] > box.high()[i]) inside = false;
  }
  return inside ? Relation::inside : Relation::unknown;
}

// Bounds on min / max over z of ||x - c||.
std::pair<double, double> ball_distances(const Zonotope& z, const Vector& c, const Vector& lo,
                                         const Vector& hi) {
  double near = 0.0, far = 0.0;
  for (Eigen::Index i = 0; i < lo.size(); ++i) {
    const double gap = std::max({lo[i] - c[i], 0.0, c[i] - hi[i]});
    const double reach = std::max(std::abs(lo[i] - c[i]), std::abs(hi[i] - c[i]));
    near += gap * gap;
    far += reach * reach;
  }
  const int n = static_cast<int>(lo.size());
  double lower = std::sqrt(near) * (1.0 - rounding_gamma(n + 4));
  double upper = inflate(std::sqrt(far), n + 4);
  // Along the direction from c to the centre the zonotope's extent is exact: a separating plane.
  const Vector offset = z.center - c;
  const double d = offset.norm();
  if (d > 0.0) {
    const Vector v = offset / d;
    double spread = z.box.dot(v.cwiseAbs());
    for (Eigen::Index j = 0; j < z.generators.cols(); ++j)
      spread += std::abs(z.generators.col(j).dot(v));
    const int ops = n + static_cast<int>(z.generators.cols()) + 8;
    const double slack = rounding_gamma(ops) * (d + spread) + kTiny;
    lower = std::max(lower, d - spread - slack);
    double sum = d;
    for (Eigen::Index j = 0; j < z.generators.cols(); ++j) sum += z.generators.col(j).norm();
    sum += z.box.norm();
    upper = std::min(upper, inflate(sum, ops));
  } else {
    double sum = 0.0;
    for (Eigen::Index j = 0; j < z.generators.cols(); ++j) sum += z.generators.col(j).norm();
    sum += z.box.norm();
    upper = std::min(upper, inflate(sum, n + static_cast<int>(z.generators.cols()) + 8));
  }
  return {std::max(lower, 0.0), upper};
}

Relation relate_ball(const Ball& ball, const Zonotope& z, const Vector& lo, const Vector& hi) {
  const auto [near, far] = ball_distances(z, ball.center(), lo, hi);
  const double r = ball.radius();
  if (far <= r * (1.0 - kBoundaryMargin)) return Relation::inside;
  if (near >= r * (1.0 + kBoundaryMargin)) return Relation::disjoint;
  return Relation::unknown;
}

Relation relate_half_space(const Vector& a, double b, const Zonotope& z) {
  // a.x over z: a.c +- (sum_j |a.g_j| + |a|.box), exact for the zonotope.
  const double mid = a.dot(z.center);
  double spread = a.cwiseAbs().dot(z.box);
  for (Eigen::Index j = 0; j < z.generators.cols(); ++j) spread += std::abs(a.dot(z.generators.col(j)));
  const double magnitude = a.cwiseAbs().dot(z.center.cwiseAbs() + z.radius()) + std::abs(b);
  const double slack = kBoundaryMargin * magnitude + kTiny;
  if (mid + spread + slack <= b) return Relation::inside;
  if (mid - spread - slack > b) return Relation::disjoint;
  return Relation::unknown;
}

// The zonotope's shadow on the ball's coordinates, related exactly as a ball's.
Relation relate_coordinate_ball(const CoordinateBall& ball, const Zonotope& z, const Vector& lo, const Vector& hi) {
  const auto k = static_cast<Eigen::Index>(ball.dims().size());
  Zonotope shadow;
  shadow.center.resize(k);
  shadow.generators.resize(k, z.generators.cols());
  shadow.box.resize(k);
  Vector shadow_lo(k), shadow_hi(k);
  for (Eigen::Index q = 0; q < k; ++q) {
    const int i = ball.dims()[static_cast<std::size_t>(q)];
    shadow.center[q] = z.center[i];
    shadow.generators.row(q) = z.generators.row(i);
    shadow.box[q] = z.box[i];
    shadow_lo[q] = lo[i];
    shadow_hi[q] = hi[i];
  }
  return relate_ball(Ball(ball.center(), ball.radius()), shadow, shadow_lo, shadow_hi);
}

// Inside every row's half-space: inside; outside one of them: disjoint.
Relation relate_polytope(const Polytope& p, const Zonotope& z) {
  bool inside = true;
  for (Eigen::Index r = 0; r < p.A().rows(); ++r) {
    const Relation row = relate_half_space(p.A().row(r).transpose(), p.b()[r], z);
    if (row == Relation::disjoint) return Relation::disjoint;
    if (row != Relation::inside) inside = false;
  }
  return inside ? Relation::inside : Relation::unknown;
}

template <class R>
Relation relate_region(const R& region, const Zonotope& z, const Vector& lo, const Vector& hi) {
  if (region.is_ball()) return relate_ball(region.ball(), z, lo, hi);
  if constexpr (requires(const R& r) {
                  r.is_box();
                  r.box();
                  r.is_half_space();
                  r.half_space().a();
                  r.is_coordinate_ball();
                  r.is_polytope();
                  r.is_expression();
                  r.members();
                }) {
    if (region.is_box()) return relate_box_hull(region.box(), lo, hi);
    if (region.is_half_space())
      return relate_half_space(region.half_space().a(), region.half_space().b(), z);
    if (region.is_coordinate_ball()) return relate_coordinate_ball(region.coordinate_ball(), z, lo, hi);
    if (region.is_polytope()) return relate_polytope(region.polytope(), z);
    // g(x) <= 0 has no enclosure over a zonotope here: never decided, which is sound.
    if (region.is_expression()) return Relation::unknown;
    bool disjoint = true;
    for (const R& member : region.members()) {
      const Relation r = relate_region(member, z, lo, hi);
      if (r == Relation::inside) return Relation::inside;
      if (r != Relation::disjoint) disjoint = false;
    }
    return disjoint ? Relation::disjoint : Relation::unknown;
  } else {
    // A region that is not a ball is a box, its own bounding box.
    return relate_box_hull(region.bounding_box(), lo, hi);
  }
}

}  // namespace

Relation relate(const Region& region, const Zonotope& z) {
  Vector lo, hi;
  hull(z, lo, hi);
  return relate_region(region, z, lo, hi);
}

Relation relate(const Box& box, const Zonotope& z) {
  Vector lo, hi;
  hull(z, lo, hi);
  return relate_box_hull(box, lo, hi);
}

std::pair<double, double> distance_range(const Zonotope& z, const Vector& c) {
  Vector lo, hi;
  hull(z, lo, hi);
  return ball_distances(z, c, lo, hi);
}

std::pair<double, double> AffineScalar::range() const {
  const double spread = inflate(coef.cwiseAbs().sum(), static_cast<int>(coef.size()) + 1);
  return {down(down(center - spread) + lo), up(up(center + spread) + hi)};
}

AffineScalar constant_scalar(double value, int columns) {
  return {value, Vector::Zero(columns), 0.0, 0.0};
}

namespace {

// Adds the rounding of a combination of `a` and `b` to its interval part.
void cover_rounding(AffineScalar& out, double magnitude, int terms) {
  const double e = rounding_gamma(terms + 2) * magnitude + kTiny;
  out.lo = down(out.lo - e);
  out.hi = up(out.hi + e);
}

Vector padded(const Vector& v, Eigen::Index size) {
  Vector out = Vector::Zero(size);
  out.head(v.size()) = v;
  return out;
}

double magnitude_of(const AffineScalar& a) {
  return std::abs(a.center) + a.coef.cwiseAbs().sum() + std::abs(a.lo) + std::abs(a.hi);
}

}  // namespace

AffineScalar operator+(const AffineScalar& a, const AffineScalar& b) {
  const Eigen::Index p = std::max(a.coef.size(), b.coef.size());
  AffineScalar out{a.center + b.center, padded(a.coef, p) + padded(b.coef, p), down(a.lo + b.lo),
                   up(a.hi + b.hi)};
  cover_rounding(out, magnitude_of(a) + magnitude_of(b), 2);
  return out;
}

AffineScalar operator-(const AffineScalar& a, const AffineScalar& b) {
  const Eigen::Index p = std::max(a.coef.size(), b.coef.size());
  AffineScalar out{a.center - b.center, padded(a.coef, p) - padded(b.coef, p), down(a.lo - b.hi),
                   up(a.hi - b.lo)};
  cover_rounding(out, magnitude_of(a) + magnitude_of(b), 2);
  return out;
}

AffineScalar scaled(const AffineScalar& a, double s) {
  AffineScalar out{s * a.center, s * a.coef, 0.0, 0.0};
  out.lo = s >= 0 ? down(s * a.lo) : down(s * a.hi);
  out.hi = s >= 0 ? up(s * a.hi) : up(s * a.lo);
  cover_rounding(out, std::abs(s) * magnitude_of(a), 1);
  return out;
}

AffineScalar hull_of(const std::vector<AffineScalar>& options) {
  DSRL_ASSERT(!options.empty());
  AffineScalar out = options.front();
  for (std::size_t k = 1; k < options.size(); ++k) {
    // option = first's symbolic part + (its difference from it) + its interval part.
    const AffineScalar& o = options[k];
    const Eigen::Index p = std::max(out.coef.size(), o.coef.size());
    const Vector diff = padded(o.coef, p) - padded(out.coef, p);
    out.coef = padded(out.coef, p);
    const double spread = inflate(diff.cwiseAbs().sum(), static_cast<int>(p) + 1);
    const double shift = o.center - out.center;
    const double e = rounding_gamma(4) * (std::abs(o.center) + std::abs(out.center)) + kTiny;
    out.lo = std::min(out.lo, down(down(shift - spread - e) + o.lo));
    out.hi = std::max(out.hi, up(up(shift + spread + e) + o.hi));
  }
  return out;
}

AffineScalar linearized_distance(const Zonotope& z, const Vector& c) {
  const int p = z.columns();
  const int n = z.dim();
  const Vector offset = z.center - c;
  const double d = offset.norm();
  // R bounds ||x - centre|| over z.
  double spread = z.box.norm();
  for (int j = 0; j < p; ++j) spread += z.generators.col(j).norm();
  const double R = inflate(std::min(spread, z.radius().norm()), n + p + 4);
  const auto [near, far] = distance_range(z, c);
  AffineScalar out;
  if (d > 0.0 && d > 1e-9 * R) {
    const Vector g = offset / d;
    out.center = d;
    out.coef = z.generators.transpose() * g;
    const double box_part = z.box.dot(g.cwiseAbs());
    const double remainder = near > 0.0 ? std::min(2.0 * R, R * R / (2.0 * near)) : 2.0 * R;
    out.lo = -box_part;
    out.hi = box_part + remainder;
  } else {
    out.center = 0.0;
    out.coef = Vector::Zero(p);
    out.lo = 0.0;
    out.hi = far;
  }
  // Rounding of the tangent, and of env's own norm: relative 1e-12 of the largest value.
  const double e = 1e-12 * (d + R + far) + kTiny;
  out.lo = down(out.lo - e);
  out.hi = up(out.hi + e);
  return out;
}

}  // namespace dsrl::verify
