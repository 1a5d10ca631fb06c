#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "dsrl/core/error.h"
#include "dsrl/core/random.h"
#include "reward_internal.h"

namespace dsrl::reward {

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

// F(t) = sum_i (e_i p_i / (t + e_i^2))^2 - 1, the condition on the Lagrange multiplier t of the
// closest boundary point y_i = e_i^2 p_i / (t + e_i^2); strictly decreasing where t > -min e_i^2.
double secular(const Eigen::Ref<const Vector>& p, const Eigen::Ref<const Vector>& e, double t) {
  double sum = 0.0;
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    if (p[i] == 0.0) continue;  // no term (and no 0/0 at t = -e_i^2)
    const double q = e[i] * p[i] / (t + e[i] * e[i]);
    sum += q * q;
  }
  return sum - 1.0;
}

// The root of the decreasing function secular on (low, high) by bisection (to the last bit).
double root(const Eigen::Ref<const Vector>& p, const Eigen::Ref<const Vector>& e, double low,
            double high) {
  for (int k = 0; k < 200; ++k) {
    const double mid = 0.5 * (low + high);
    if (mid <= low || mid >= high) break;
    (secular(p, e, mid) > 0.0 ? low : high) = mid;
  }
  return 0.5 * (low + high);
}

double distance_to_point_on(const Eigen::Ref<const Vector>& p, const Eigen::Ref<const Vector>& e,
                            double t) {
  double sum = 0.0;
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    if (p[i] == 0.0) continue;
    const double y = e[i] * e[i] * p[i] / (t + e[i] * e[i]);
    sum += (p[i] - y) * (p[i] - y);
  }
  return std::sqrt(sum);
}

}  // namespace

double ellipsoid_signed_distance(const Eigen::Ref<const Vector>& p, const Eigen::Ref<const Vector>& e) {
  DSRL_ASSERT(p.size() == e.size() && p.size() >= 1);
  const double gauge = (p.array() / e.array()).square().sum();
  if (gauge == 1.0) return 0.0;
  if (gauge > 1.0) {
    // Outside: t in (0, |e p|], where secular(0) > 0 >= secular(|e p|).
    const double high = (e.array() * p.array()).matrix().norm();
    return distance_to_point_on(p, e, root(p, e, 0.0, high));
  }
  // Inside: t in (-e_min^2, 0). If p has a component on a smallest axis, secular goes to +inf at
  // -e_min^2 and has one root there. Otherwise (Eberly's degenerate case) the root exists only if
  // secular(-e_min^2) >= 0; if not, the closest point leaves the plane p lies in along that axis.
  Eigen::Index j = 0;
  const double e_min = e.minCoeff(&j);
  bool on_min_axis = false;
  for (Eigen::Index i = 0; i < p.size(); ++i) on_min_axis |= e[i] == e_min && p[i] != 0.0;
  const double t_min = -e_min * e_min;
  if (on_min_axis || secular(p, e, t_min) >= 0.0) {
    return -distance_to_point_on(p, e, root(p, e, t_min, 0.0));
  }
  double sum = 0.0, covered = 0.0;
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    if (e[i] == e_min) continue;
    const double y = e[i] * e[i] * p[i] / (e[i] * e[i] - e_min * e_min);
    sum += (p[i] - y) * (p[i] - y);
    covered += (y / e[i]) * (y / e[i]);
  }
  const double y_j = e_min * std::sqrt(std::max(0.0, 1.0 - covered));
  return -std::sqrt(sum + y_j * y_j);
}

std::vector<Vector> probe_points(const Box& box) {
  DSRL_ASSERT(box.is_bounded());
  const int n = box.dim();
  std::vector<Vector> points;
  points.push_back(box.center());
  Vector x(n);
  if (n <= 12) {
    for (std::uint64_t mask = 0; mask < (std::uint64_t{1} << n); ++mask) {
      for (int i = 0; i < n; ++i) x[i] = (mask >> i) & 1U ? box.high()[i] : box.low()[i];
      points.push_back(x);
    }
    return points;
  }
  Rng rng(0x7e1dULL);
  for (int k = 0; k < 4096; ++k) {
    for (int i = 0; i < n; ++i) x[i] = rng.uniform() < 0.5 ? box.low()[i] : box.high()[i];
    points.push_back(x);
  }
  return points;
}

ScaledRegion::ScaledRegion(const Region& region, const Vector& h) : h_(h) {
  require(h.size() == region.dim(), "scaled region: {} scales for a set of dimension {}", h.size(),
          region.dim());
  require(h.allFinite() && (h.array() > 0).all(), "scaled region: scales must be > 0 and finite");
  for (const Region& r : region.members()) {
    Member m;
    m.kind = r.kind();
    switch (r.kind()) {
      case Region::Kind::ball:
        m.center = r.ball().center().cwiseQuotient(h);
        m.semi_axes = Vector::Constant(h.size(), r.ball().radius()).cwiseQuotient(h);
        break;
      case Region::Kind::box:
        m.box.emplace(Box::with_infinite_bounds(r.box().low().cwiseQuotient(h),
                                                r.box().high().cwiseQuotient(h), "scaled box"));
        break;
      case Region::Kind::half_space:
        m.normal = r.half_space().a().cwiseProduct(h);
        m.offset = r.half_space().b();
        m.normal_norm = m.normal.norm();
        break;
      case Region::Kind::coordinate_ball: {
        const CoordinateBall& ball = r.coordinate_ball();
        m.dims = ball.dims();
        const auto k = static_cast<Eigen::Index>(m.dims.size());
        m.center.resize(k);
        m.semi_axes.resize(k);
        m.offset_on_dims.resize(k);
        for (Eigen::Index q = 0; q < k; ++q) {
          const double scale = h[m.dims[static_cast<std::size_t>(q)]];
          m.center[q] = ball.center()[q] / scale;
          m.semi_axes[q] = ball.radius() / scale;
        }
        break;
      }
      case Region::Kind::polytope:
        m.polytope.emplace(r.polytope().A() * h.asDiagonal(), r.polytope().b(), "scaled polytope");
        break;
      case Region::Kind::expression: m.expression.emplace(r.expression()); break;
      case Region::Kind::set_union: DSRL_ASSERT(false); break;
    }
    members_.push_back(std::move(m));
  }
  z_.resize(h.size());
  p_.resize(h.size());
}

double ScaledRegion::ellipsoid(const Member& m, const Eigen::Ref<const Vector>& z) const {
  p_ = z - m.center;
  return ellipsoid_signed_distance(p_, m.semi_axes);
}

double ScaledRegion::signed_distance(const Eigen::Ref<const Vector>& x) const {
  DSRL_ASSERT(x.size() == h_.size());
  z_ = x.cwiseQuotient(h_);
  double nearest = kInfinity;
  for (const Member& m : members_) {
    double d = 0.0;
    switch (m.kind) {
      case Region::Kind::ball: d = ellipsoid(m, z_); break;
      case Region::Kind::box: {
        const Box& box = *m.box;
        if (!box.contains(z_)) {
          d = box.distance(z_);
        } else {
          double depth = kInfinity;
          for (Eigen::Index i = 0; i < z_.size(); ++i)
            depth = std::min({depth, z_[i] - box.low()[i], box.high()[i] - z_[i]});
          d = -depth;
        }
        break;
      }
      case Region::Kind::half_space: d = (m.normal.dot(z_) - m.offset) / m.normal_norm; break;
      case Region::Kind::coordinate_ball:
        for (std::size_t q = 0; q < m.dims.size(); ++q) {
          const auto e = static_cast<Eigen::Index>(q);
          m.offset_on_dims[e] = z_[m.dims[q]] - m.center[e];
        }
        d = ellipsoid_signed_distance(m.offset_on_dims, m.semi_axes);
        break;
      case Region::Kind::polytope: d = m.polytope->signed_distance(z_); break;
      case Region::Kind::expression: d = m.expression->signed_distance(x); break;
      case Region::Kind::set_union: DSRL_ASSERT(false); break;
    }
    nearest = std::min(nearest, d);
  }
  return nearest;
}

}  // namespace dsrl::reward
