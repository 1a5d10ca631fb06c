#pragma once
// Sets of states, the shapes tasks are made of: axis-aligned boxes (bounded, or with infinite
// bounds), Euclidean balls (over all coordinates or chosen ones), half-spaces a·x <= b, polytopes
// A x <= b, sets {x : g(x) <= 0} of a predicate g, and unions of these. All are immutable values
// checked on construction.

#include <Eigen/Core>
#include <initializer_list>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "dsrl/core/random.h"

namespace dsrl {

using Vector = Eigen::VectorXd;
using Matrix = Eigen::MatrixXd;

/// A vector from its entries: make_vector({1.0, 2.0}).
Vector make_vector(std::initializer_list<double> values);

/// An axis-aligned box {x : low <= x <= high}. low == high in a coordinate is allowed (a point).
/// Boxes made by the constructor are bounded; with_infinite_bounds also makes unbounded ones
/// (low = -inf or high = +inf in a coordinate drops that face), for targets and unsafe sets.
class Box {
 public:
  /// A bounded box. @throws InvalidArgument naming `what` if the sizes differ, a bound is not
  /// finite, the box is empty (some low > high) or it has dimension 0.
  Box(Vector low, Vector high, std::string_view what = "box");

  /// A box whose low entries may be -inf and high entries +inf (all of them: the whole space).
  /// @throws InvalidArgument naming `what` if the sizes differ, the dimension is 0, a bound is NaN,
  /// a low entry is +inf or a high entry -inf (an empty box), or some low > high.
  static Box with_infinite_bounds(Vector low, Vector high, std::string_view what = "box");

  int dim() const { return static_cast<int>(low_.size()); }
  const Vector& low() const { return low_; }
  const Vector& high() const { return high_; }
  /// True if every bound is finite.
  bool is_bounded() const { return bounded_; }
  /// Precondition: is_bounded().
  Vector center() const;
  /// Half the width per coordinate: +inf where a bound is infinite.
  Vector half_width() const { return 0.5 * (high_ - low_); }
  bool contains(const Eigen::Ref<const Vector>& x) const;
  /// Euclidean distance from x to the box (0 inside); exact also for unbounded boxes.
  double distance(const Eigen::Ref<const Vector>& x) const;
  /// Uniform sample; writes dim() values into x. Precondition: is_bounded().
  void sample(Rng& rng, Eigen::Ref<Vector> x) const;

 private:
  Box(Vector low, Vector high, std::string_view what, bool allow_infinite);
  Vector low_;
  Vector high_;
  bool bounded_ = true;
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

/// A closed half-space {x : a·x <= b}.
class HalfSpace {
 public:
  /// @throws InvalidArgument naming `what` if a is empty, not finite, zero or of a length that
  /// overflows, or b is not finite.
  HalfSpace(Vector a, double b, std::string_view what = "half-space");

  int dim() const { return static_cast<int>(a_.size()); }
  const Vector& a() const { return a_; }
  double b() const { return b_; }
  bool contains(const Eigen::Ref<const Vector>& x) const;
  /// (a·x - b) / ||a||: the exact signed Euclidean distance to the boundary plane.
  double signed_distance(const Eigen::Ref<const Vector>& x) const;

 private:
  Vector a_;
  double b_;
  double norm_;
};

/// A closed ball over chosen coordinates, {x : ||x_D - c|| <= radius} with x_D the coordinates
/// `dims` of x (0-based, in the order given; c has one entry per coordinate of dims): any value in
/// the other coordinates, a cylinder of the whole state space.
class CoordinateBall {
 public:
  /// @throws InvalidArgument naming `what` if dims is empty, repeats a coordinate or names one
  /// outside 0..state_dim-1, if center has not one entry per coordinate of dims, or if the radius
  /// is not > 0 or a value is not finite.
  CoordinateBall(std::vector<int> dims, Vector center, double radius, int state_dim,
                 std::string_view what = "ball");

  int dim() const { return state_dim_; }
  const std::vector<int>& dims() const { return dims_; }
  const Vector& center() const { return center_; }
  double radius() const { return radius_; }
  bool contains(const Eigen::Ref<const Vector>& x) const;
  /// ||x_D - c|| - radius: the exact signed Euclidean distance (the other coordinates do not count).
  double signed_distance(const Eigen::Ref<const Vector>& x) const;

 private:
  std::vector<int> dims_;
  Vector center_;
  double radius_;
  int state_dim_;
};

/// A closed polytope {x : A x <= b} (one row of A per constraint; it may be unbounded, and it
/// may be empty: then no state is in it).
class Polytope {
 public:
  /// @throws InvalidArgument naming `what` if A has no rows or columns, b has not one entry per
  /// row, a value is not finite, or a row of A is zero or so large that its length overflows.
  Polytope(Matrix A, Vector b, std::string_view what = "polytope");

  int dim() const { return static_cast<int>(A_.cols()); }
  const Matrix& A() const { return A_; }
  const Vector& b() const { return b_; }
  bool contains(const Eigen::Ref<const Vector>& x) const;
  /// max_i (a_i·x - b_i) / ||a_i||: inside, minus the exact distance to the boundary; outside, a
  /// lower bound on the Euclidean distance to the polytope (exact where the nearest point lies
  /// inside one facet); its sign is exact.
  double signed_distance(const Eigen::Ref<const Vector>& x) const;

 private:
  Matrix A_;
  Vector b_;
  Vector row_norms_;
};

/// A function g of the state, for sets {x : g(x) <= 0} written as text (the task module parses
/// them). Implementations are immutable and value() may be called from several threads at once.
class StatePredicate {
 public:
  virtual ~StatePredicate() = default;
  /// The dimension of the states it takes.
  virtual int dim() const = 0;
  /// g(x); NaN where g is not defined.
  virtual double value(const Eigen::Ref<const Vector>& x) const = 0;
  /// The text it was made from, as written.
  virtual const std::string& text() const = 0;
  /// The state coordinates (0-based, increasing) g depends on.
  virtual const std::vector<int>& coordinates() const = 0;
};

/// The set {x : g(x) <= 0} of a predicate g. A state where g is not a number is outside.
class ExpressionSet {
 public:
  /// @throws InvalidArgument naming `what` if predicate is null or takes states of dimension 0.
  explicit ExpressionSet(std::shared_ptr<const StatePredicate> predicate,
                         std::string_view what = "expression set");

  int dim() const { return predicate_->dim(); }
  const StatePredicate& predicate() const { return *predicate_; }
  const std::string& text() const { return predicate_->text(); }
  bool contains(const Eigen::Ref<const Vector>& x) const;
  /// g(x) itself, in g's own units (not a Euclidean distance): positive exactly outside, <= 0
  /// inside; +inf where g is not a number.
  double signed_distance(const Eigen::Ref<const Vector>& x) const;

 private:
  std::shared_ptr<const StatePredicate> predicate_;
};

/// A target or unsafe set: a ball, a box (possibly unbounded), a half-space, a ball over chosen
/// coordinates, a polytope, an expression set, or a union of these.
///
/// Distances. signed_distance is positive outside and negative inside: exact for a ball
/// (||x - c|| - r), a ball over chosen coordinates (||x_D - c|| - r), a box and a half-space; for
/// a polytope exact inside and a lower bound outside (Polytope::signed_distance); for an
/// expression set the value g(x) (its sign exact, not a Euclidean distance); for a union the
/// minimum over its members (outside, the smallest member distance; inside, minus the largest
/// depth in a single member). distance_to_center is the d(s) of the shaping rewards: ||x - c|| for
/// a set with a centre (a ball or a bounded box, c its centre), and max(0, signed_distance) for a
/// set without one (a box with an infinite bound, a half-space, a ball over chosen coordinates, a
/// polytope, an expression set, a union): the Euclidean distance from x to the set, 0 inside,
/// except for a polytope (a lower bound on it) and an expression set (max(0, g(x))).
/// reach_threshold is Eq. 19's mu, the d(s) below which a state counts as reached: a ball's radius,
/// a bounded box's smallest half-width, and 0 for sets without a centre (d(s) <= 0 exactly on the
/// set).
class Region {
 public:
  enum class Kind { ball, box, half_space, coordinate_ball, polytope, expression, set_union };

  Region(Ball ball);       // NOLINT(google-explicit-constructor): a ball is a region
  /// @throws InvalidArgument if every bound of the box is infinite (the whole space).
  Region(Box box);         // NOLINT(google-explicit-constructor)
  Region(HalfSpace space);  // NOLINT(google-explicit-constructor)
  Region(CoordinateBall ball);  // NOLINT(google-explicit-constructor)
  Region(Polytope polytope);    // NOLINT(google-explicit-constructor)
  Region(ExpressionSet set);    // NOLINT(google-explicit-constructor)

  /// The union of `members`; members that are unions are replaced by their own members, and a
  /// single member is returned as itself. @throws InvalidArgument naming `what` if there are no
  /// members or their dimensions differ.
  static Region union_of(std::vector<Region> members, std::string_view what = "union");

  Kind kind() const;
  bool is_ball() const { return kind() == Kind::ball; }
  bool is_box() const { return kind() == Kind::box; }
  bool is_half_space() const { return kind() == Kind::half_space; }
  bool is_coordinate_ball() const { return kind() == Kind::coordinate_ball; }
  bool is_polytope() const { return kind() == Kind::polytope; }
  bool is_expression() const { return kind() == Kind::expression; }
  bool is_union() const { return kind() == Kind::set_union; }
  /// @throws InvalidArgument unless is_ball().
  const Ball& ball() const;
  /// @throws InvalidArgument unless is_box().
  const Box& box() const;
  /// @throws InvalidArgument unless is_half_space().
  const HalfSpace& half_space() const;
  /// @throws InvalidArgument unless is_coordinate_ball().
  const CoordinateBall& coordinate_ball() const;
  /// @throws InvalidArgument unless is_polytope().
  const Polytope& polytope() const;
  /// @throws InvalidArgument unless is_expression().
  const ExpressionSet& expression() const;
  /// The sets this one is the union of (none of them a union): a union's members, or the region
  /// itself.
  std::span<const Region> members() const;
  /// False if some member is an expression set: then distance and signed_distance are not
  /// Euclidean (nor bounds on the Euclidean distance), and bounds that need a distance do not hold.
  bool has_euclidean_distance() const;

  /// A box containing the set (infinite where the set is unbounded or no bound is known): the box
  /// itself, a ball's bounding box, a half-space's (finite only on the axis of an axis-aligned
  /// one), a ball over chosen coordinates c ± r on those coordinates, a polytope's from its
  /// axis-aligned rows (the smallest box when every row is axis-aligned), the whole space for an
  /// expression set.
  const Box& bounding_box() const { return bounding_box_; }
  int dim() const { return bounding_box_.dim(); }

  bool contains(const Eigen::Ref<const Vector>& x) const;
  /// True for a ball and a bounded box: the sets whose d(s) is the distance to a centre.
  bool has_center() const { return center_.size() > 0; }
  /// The reference point c of d(s) = ||s - c||: the ball's or box's centre.
  /// @throws InvalidArgument unless has_center().
  const Vector& center() const;
  /// d(s) of the shaping rewards (see the class comment).
  double distance_to_center(const Eigen::Ref<const Vector>& x) const;
  /// Euclidean distance from x to the set, 0 inside.
  double distance(const Eigen::Ref<const Vector>& x) const;
  /// Positive outside, negative inside (see the class comment).
  double signed_distance(const Eigen::Ref<const Vector>& x) const;
  /// The reach threshold mu of Eq. 19 (see the class comment).
  double reach_threshold() const;
  /// The largest d(s) over a bounded box: exact for a ball, a box, a half-space, a ball over
  /// chosen coordinates and a polytope (d is convex, so the maximum is at a corner); for a union
  /// an upper bound, the smallest of its members' maxima. @throws InvalidArgument if the box is
  /// unbounded or its dimension differs, or if the set has an expression member (no bound on g).
  double max_distance_to_center(const Box& box) const;

 private:
  Region(std::vector<Region> members, Box bounding_box);
  // monostate: a union (members_).
  std::variant<std::monostate, Ball, Box, HalfSpace, CoordinateBall, Polytope, ExpressionSet> shape_;
  std::vector<Region> members_;
  Box bounding_box_;
  Vector center_;  // empty for sets without a centre
};

/// "ball", "box", "half-space", "ball over chosen coordinates", "polytope", "expression set",
/// "union".
std::string to_string(Region::Kind kind);

}  // namespace dsrl
