#include "dsrl/core/sets.h"

#include <fmt/format.h>

#include <cmath>

#include "dsrl/core/error.h"

namespace dsrl {

Vector make_vector(std::initializer_list<double> values) {
  Vector x(static_cast<Eigen::Index>(values.size()));
  Eigen::Index i = 0;
  for (double value : values) x[i++] = value;
  return x;
}

Box::Box(Vector low, Vector high, std::string_view what) : low_(std::move(low)), high_(std::move(high)) {
  require(low_.size() > 0, fmt::format("{}: dimension must be at least 1", what));
  require(low_.size() == high_.size(),
          fmt::format("{}: low has {} entries but high has {}", what, low_.size(), high_.size()));
  for (Eigen::Index i = 0; i < low_.size(); ++i) {
    require(std::isfinite(low_[i]) && std::isfinite(high_[i]),
            fmt::format("{}: bounds must be finite (entry {})", what, i + 1));
    require(low_[i] <= high_[i],
            fmt::format("{}: empty box, low[{}] = {} > high[{}] = {}", what, i + 1, low_[i], i + 1,
                        high_[i]));
  }
}

bool Box::contains(const Eigen::Ref<const Vector>& x) const {
  DSRL_ASSERT(x.size() == low_.size());
  return ((x.array() >= low_.array()) && (x.array() <= high_.array())).all();
}

double Box::distance(const Eigen::Ref<const Vector>& x) const {
  DSRL_ASSERT(x.size() == low_.size());
  double sum = 0.0;
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const double excess = std::max({low_[i] - x[i], 0.0, x[i] - high_[i]});
    sum += excess * excess;
  }
  return std::sqrt(sum);
}

void Box::sample(Rng& rng, Eigen::Ref<Vector> x) const {
  DSRL_ASSERT(x.size() == low_.size());
  for (Eigen::Index i = 0; i < x.size(); ++i) x[i] = rng.uniform(low_[i], high_[i]);
}

Ball::Ball(Vector center, double radius, std::string_view what)
    : center_(std::move(center)), radius_(radius) {
  require(center_.size() > 0, fmt::format("{}: center must have at least 1 entry", what));
  require(center_.allFinite(), fmt::format("{}: center must be finite", what));
  require(std::isfinite(radius) && radius > 0,
          fmt::format("{}: radius must be > 0 (got {})", what, radius));
}

bool Ball::contains(const Eigen::Ref<const Vector>& x) const {
  DSRL_ASSERT(x.size() == center_.size());
  return (x - center_).squaredNorm() <= radius_ * radius_;
}

Box Region::ball_box(const Ball& ball) {
  const Vector r = Vector::Constant(ball.dim(), ball.radius());
  return Box(ball.center() - r, ball.center() + r);
}

Ball Region::box_ball(const Box& box) { return Ball(box.center(), 1.0); }

const Ball& Region::ball() const {
  DSRL_ASSERT(is_ball_);
  return ball_;
}

bool Region::contains(const Eigen::Ref<const Vector>& x) const {
  return is_ball_ ? ball_.contains(x) : box_.contains(x);
}

double Region::distance_to_center(const Eigen::Ref<const Vector>& x) const {
  DSRL_ASSERT(x.size() == box_.dim());
  return is_ball_ ? (x - ball_.center()).norm() : (x - box_.center()).norm();
}

double Region::signed_distance(const Eigen::Ref<const Vector>& x) const {
  if (is_ball_) return (x - ball_.center()).norm() - ball_.radius();
  if (!box_.contains(x)) return box_.distance(x);
  const Vector depth = (x - box_.low()).cwiseMin(box_.high() - x);
  return -depth.minCoeff();
}

double Region::reach_threshold() const {
  return is_ball_ ? ball_.radius() : box_.half_width().minCoeff();
}

}  // namespace dsrl
