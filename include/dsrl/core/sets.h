#pragma once
// Sets of states: axis-aligned boxes and Euclidean balls, the shapes tasks are made of.
// Both are immutable values checked on construction.

#include <Eigen/Core>
#include <initializer_list>
#include <string>
#include <string_view>

#include "dsrl/core/random.h"

namespace dsrl {

using Vector = Eigen::VectorXd;
using Matrix = Eigen::MatrixXd;

/// A vector from its entries: make_vector({1.0, 2.0}).
Vector make_vector(std::initializer_list<double> values);

/// An axis-aligned box {x : low <= x <= high}. low == high in a coordinate is allowed (a point).
class Box {
 public:
  /// @throws InvalidArgument naming `what` if the sizes differ, a bound is not finite, the box is
  /// empty (some low > high) or it has dimension 0.
  Box(Vector low, Vector high, std::string_view what = "box");

  int dim() const { return static_cast<int>(low_.size()); }
  const Vector& low() const { return low_; }
  const Vector& high() const { return high_; }
  Vector center() const { return 0.5 * (low_ + high_); }
  Vector half_width() const { return 0.5 * (high_ - low_); }
  bool contains(const Eigen::Ref<const Vector>& x) const;
  /// Euclidean distance from x to the box (0 inside).
  double distance(const Eigen::Ref<const Vector>& x) const;
  /// Uniform sample; writes dim() values into x.
  void sample(Rng& rng, Eigen::Ref<Vector> x) const;

 private:
  Vector low_;
  Vector high_;
};

/// A closed Euclidean ball {x : ||x - center|| <= radius}, radius > 0.
class Ball {
 public:
  /// @throws InvalidArgument naming `what` if radius <= 0 or a value is not finite.
  Ball(Vector center, double radius, std::string_view what = "ball");

  int dim() const { return static_cast<int>(center_.size()); }
  const Vector& center() const { return center_; }
  double radius() const { return radius_; }
  bool contains(const Eigen::Ref<const Vector>& x) const;

 private:
  Vector center_;
  double radius_;
};

/// A ball or a box, as targets and unsafe sets are given.
class Region {
 public:
  Region(Ball ball) : is_ball_(true), ball_(std::move(ball)), box_(ball_box(ball_)) {}  // NOLINT
  Region(Box box) : is_ball_(false), ball_(box_ball(box)), box_(std::move(box)) {}      // NOLINT

  bool is_ball() const { return is_ball_; }
  /// Precondition: is_ball().
  const Ball& ball() const;
  /// The box itself, or for a ball its bounding box.
  const Box& bounding_box() const { return box_; }
  int dim() const { return box_.dim(); }

  bool contains(const Eigen::Ref<const Vector>& x) const;
  /// The reference point c of the distance d(s) = ||s - c|| (DESIGN.md §2): the ball's or box's centre.
  Vector center() const { return is_ball_ ? ball_.center() : box_.center(); }
  double distance_to_center(const Eigen::Ref<const Vector>& x) const;
  /// Signed distance to the set's boundary: positive outside, negative inside. For a ball it is
  /// ||x - c|| - r; for a box the Euclidean distance outside and minus the depth inside.
  double signed_distance(const Eigen::Ref<const Vector>& x) const;
  /// The reach threshold mu of Eq. 19: the ball's radius, or a box's smallest half-width.
  double reach_threshold() const;

 private:
  static Box ball_box(const Ball& ball);
  static Ball box_ball(const Box& box);
  bool is_ball_;
  Ball ball_;  // for a box: a placeholder, never exposed
  Box box_;
};

}  // namespace dsrl
