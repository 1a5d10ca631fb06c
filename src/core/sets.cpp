#include "dsrl/core/sets.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "dsrl/core/error.h"

namespace dsrl {

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

// The largest ||x - point|| over a bounded box: distance is convex, so the maximum is at a
// corner, and the coordinates separate.
double max_distance_to_point(const Box& box, const Vector& point) {
  double sum = 0.0;
  for (int i = 0; i < box.dim(); ++i) {
    const double far = std::max(std::abs(box.low()[i] - point[i]), std::abs(box.high()[i] - point[i]));
    sum += far * far;
  }
  return std::sqrt(sum);
}

// The largest Euclidean distance to `set` (a box) over the bounded box `over`: the squared
// distance is a sum of per-coordinate convex terms, each largest at an end of its interval.
double max_distance_to_box(const Box& set, const Box& over) {
  double sum = 0.0;
  for (int i = 0; i < set.dim(); ++i) {
    auto excess = [&](double t) { return std::max({set.low()[i] - t, 0.0, t - set.high()[i]}); };
    const double far = std::max(excess(over.low()[i]), excess(over.high()[i]));
    sum += far * far;
  }
  return std::sqrt(sum);
}

// The same for a half-space: a·x is largest at the corner that follows the signs of a.
double max_distance_to_half_space(const HalfSpace& set, const Box& over) {
  double largest = 0.0;
  for (int i = 0; i < set.dim(); ++i) {
    largest += std::max(set.a()[i] * over.low()[i], set.a()[i] * over.high()[i]);
  }
  return std::max(0.0, (largest - set.b()) / set.a().norm());
}

// The largest max(0, ||x_D - c|| - r) over a bounded box: the coordinates separate as for a ball.
double max_distance_to_coordinate_ball(const CoordinateBall& ball, const Box& over) {
  double sum = 0.0;
  for (std::size_t k = 0; k < ball.dims().size(); ++k) {
    const int i = ball.dims()[k];
    const double c = ball.center()[static_cast<Eigen::Index>(k)];
    const double far = std::max(std::abs(over.low()[i] - c), std::abs(over.high()[i] - c));
    sum += far * far;
  }
  return std::max(0.0, std::sqrt(sum) - ball.radius());
}

// The largest max(0, max_i (a_i·x - b_i) / ||a_i||) over a bounded box: a maximum of linear
// functions, each largest at the corner that follows the signs of its row.
double max_distance_to_polytope(const Polytope& set, const Box& over) {
  double largest = 0.0;
  for (Eigen::Index r = 0; r < set.A().rows(); ++r) {
    double top = 0.0;
    for (Eigen::Index i = 0; i < set.A().cols(); ++i) {
      top += std::max(set.A()(r, i) * over.low()[i], set.A()(r, i) * over.high()[i]);
    }
    largest = std::max(largest, (top - set.b()[r]) / set.A().row(r).norm());
  }
  return largest;
}

Box ball_bounding_box(const Ball& ball) {
  const Vector r = Vector::Constant(ball.dim(), ball.radius());
  return Box(ball.center() - r, ball.center() + r);
}

// Finite only on the axis of a half-space with a single nonzero coefficient.
Box half_space_bounding_box(const HalfSpace& space) {
  Vector low = Vector::Constant(space.dim(), -kInfinity);
  Vector high = Vector::Constant(space.dim(), kInfinity);
  Eigen::Index axis = -1;
  for (Eigen::Index i = 0; i < space.a().size(); ++i) {
    if (space.a()[i] == 0.0) continue;
    if (axis >= 0) return Box::with_infinite_bounds(low, high);
    axis = i;
  }
  const double bound = space.b() / space.a()[axis];
  if (space.a()[axis] > 0) {
    high[axis] = bound;
  } else {
    low[axis] = bound;
  }
  return Box::with_infinite_bounds(low, high);
}

Box coordinate_ball_bounding_box(const CoordinateBall& ball) {
  Vector low = Vector::Constant(ball.dim(), -kInfinity);
  Vector high = Vector::Constant(ball.dim(), kInfinity);
  for (std::size_t k = 0; k < ball.dims().size(); ++k) {
    const int i = ball.dims()[k];
    low[i] = ball.center()[static_cast<Eigen::Index>(k)] - ball.radius();
    high[i] = ball.center()[static_cast<Eigen::Index>(k)] + ball.radius();
  }
  return Box::with_infinite_bounds(low, high);
}

// The intersection of the boxes of its axis-aligned rows (a row with one nonzero coefficient).
Box polytope_bounding_box(const Polytope& set) {
  Vector low = Vector::Constant(set.dim(), -kInfinity);
  Vector high = Vector::Constant(set.dim(), kInfinity);
  for (Eigen::Index r = 0; r < set.A().rows(); ++r) {
    const Box row = half_space_bounding_box(HalfSpace(set.A().row(r).transpose(), set.b()[r]));
    low = low.cwiseMax(row.low());
    high = high.cwiseMin(row.high());
  }
  // An empty polytope whose axis-aligned rows cross gets a box of zero width there.
  high = high.cwiseMax(low);
  return Box::with_infinite_bounds(low, high);
}

Box union_bounding_box(const std::vector<Region>& members) {
  Vector low = members.front().bounding_box().low();
  Vector high = members.front().bounding_box().high();
  for (const Region& member : members) {
    low = low.cwiseMin(member.bounding_box().low());
    high = high.cwiseMax(member.bounding_box().high());
  }
  return Box::with_infinite_bounds(low, high);
}

}  // namespace

Vector make_vector(std::initializer_list<double> values) {
  Vector x(static_cast<Eigen::Index>(values.size()));
  Eigen::Index i = 0;
  for (double value : values) x[i++] = value;
  return x;
}

// ---- Box --------------------------------------------------------------------------------------

Box::Box(Vector low, Vector high, std::string_view what) : Box(std::move(low), std::move(high), what, false) {}

Box Box::with_infinite_bounds(Vector low, Vector high, std::string_view what) {
  return Box(std::move(low), std::move(high), what, true);
}

Box::Box(Vector low, Vector high, std::string_view what, bool allow_infinite)
    : low_(std::move(low)), high_(std::move(high)) {
  require(low_.size() > 0, fmt::format("{}: dimension must be at least 1", what));
  require(low_.size() == high_.size(),
          fmt::format("{}: low has {} entries but high has {}", what, low_.size(), high_.size()));
  for (Eigen::Index i = 0; i < low_.size(); ++i) {
    if (allow_infinite) {
      require(!std::isnan(low_[i]) && !std::isnan(high_[i]),
              fmt::format("{}: bounds must be numbers (entry {} is nan)", what, i + 1));
      require(low_[i] != kInfinity,
              fmt::format("{}: low[{}] = inf leaves the box empty (use -inf for no lower bound)", what, i + 1));
      require(high_[i] != -kInfinity,
              fmt::format("{}: high[{}] = -inf leaves the box empty (use inf for no upper bound)", what, i + 1));
    } else {
      require(std::isfinite(low_[i]) && std::isfinite(high_[i]),
              fmt::format("{}: bounds must be finite (entry {})", what, i + 1));
    }
    require(low_[i] <= high_[i],
            fmt::format("{}: empty box, low[{}] = {} > high[{}] = {}", what, i + 1, low_[i], i + 1,
                        high_[i]));
  }
  bounded_ = low_.allFinite() && high_.allFinite();
}

Vector Box::center() const {
  DSRL_ASSERT(bounded_);
  return 0.5 * (low_ + high_);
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
  DSRL_ASSERT(bounded_);
  DSRL_ASSERT(x.size() == low_.size());
  for (Eigen::Index i = 0; i < x.size(); ++i) x[i] = rng.uniform(low_[i], high_[i]);
}

// ---- Ball, HalfSpace --------------------------------------------------------------------------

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

HalfSpace::HalfSpace(Vector a, double b, std::string_view what) : a_(std::move(a)), b_(b) {
  require(a_.size() > 0, fmt::format("{}: a must have at least 1 entry", what));
  require(a_.allFinite(), fmt::format("{}: a must be finite", what));
  require(std::isfinite(b_), fmt::format("{}: b must be finite (got {})", what, b_));
  norm_ = a_.norm();
  require(norm_ > 0.0, fmt::format("{}: a must not be zero", what));
  require(std::isfinite(norm_), fmt::format("{}: a is too large (its length overflows)", what));
}

bool HalfSpace::contains(const Eigen::Ref<const Vector>& x) const {
  DSRL_ASSERT(x.size() == a_.size());
  return a_.dot(x) <= b_;
}

double HalfSpace::signed_distance(const Eigen::Ref<const Vector>& x) const {
  DSRL_ASSERT(x.size() == a_.size());
  return (a_.dot(x) - b_) / norm_;
}

// ---- CoordinateBall, Polytope, ExpressionSet ---------------------------------------------------

CoordinateBall::CoordinateBall(std::vector<int> dims, Vector center, double radius, int state_dim,
                               std::string_view what)
    : dims_(std::move(dims)), center_(std::move(center)), radius_(radius), state_dim_(state_dim) {
  require(!dims_.empty(), fmt::format("{}: dims must name at least one coordinate", what));
  std::vector<bool> seen(static_cast<std::size_t>(std::max(state_dim_, 0)), false);
  for (std::size_t k = 0; k < dims_.size(); ++k) {
    const int i = dims_[k];
    require(i >= 0 && i < state_dim_,
            fmt::format("{}: dims[{}] = {} is not a state coordinate 1..{}", what, k + 1, i + 1, state_dim_));
    require(!seen[static_cast<std::size_t>(i)], fmt::format("{}: dims names coordinate {} twice", what, i + 1));
    seen[static_cast<std::size_t>(i)] = true;
  }
  require(center_.size() == static_cast<Eigen::Index>(dims_.size()),
          fmt::format("{}: center has {} entries but dims names {} coordinates", what, center_.size(),
                      dims_.size()));
  require(center_.allFinite(), fmt::format("{}: center must be finite", what));
  require(std::isfinite(radius) && radius > 0, fmt::format("{}: radius must be > 0 (got {})", what, radius));
}

namespace {

// ||x_D - c||^2 of a ball over chosen coordinates.
double squared_offset(const CoordinateBall& ball, const Eigen::Ref<const Vector>& x) {
  DSRL_ASSERT(x.size() == ball.dim());
  double sum = 0.0;
  for (std::size_t k = 0; k < ball.dims().size(); ++k) {
    const double d = x[ball.dims()[k]] - ball.center()[static_cast<Eigen::Index>(k)];
    sum += d * d;
  }
  return sum;
}

}  // namespace

bool CoordinateBall::contains(const Eigen::Ref<const Vector>& x) const {
  return squared_offset(*this, x) <= radius_ * radius_;
}

double CoordinateBall::signed_distance(const Eigen::Ref<const Vector>& x) const {
  return std::sqrt(squared_offset(*this, x)) - radius_;
}

Polytope::Polytope(Matrix A, Vector b, std::string_view what) : A_(std::move(A)), b_(std::move(b)) {
  require(A_.rows() > 0 && A_.cols() > 0, fmt::format("{}: A must have at least one row and column", what));
  require(b_.size() == A_.rows(),
          fmt::format("{}: b has {} entries but A has {} rows", what, b_.size(), A_.rows()));
  require(A_.allFinite(), fmt::format("{}: A must be finite", what));
  require(b_.allFinite(), fmt::format("{}: b must be finite", what));
  row_norms_ = A_.rowwise().norm();
  for (Eigen::Index r = 0; r < A_.rows(); ++r) {
    require(row_norms_[r] > 0.0, fmt::format("{}: row {} of A is zero", what, r + 1));
    require(std::isfinite(row_norms_[r]),
            fmt::format("{}: row {} of A is too large (its length overflows)", what, r + 1));
  }
}

bool Polytope::contains(const Eigen::Ref<const Vector>& x) const {
  DSRL_ASSERT(x.size() == A_.cols());
  for (Eigen::Index r = 0; r < A_.rows(); ++r) {
    if (!(A_.row(r).dot(x) <= b_[r])) return false;
  }
  return true;
}

double Polytope::signed_distance(const Eigen::Ref<const Vector>& x) const {
  DSRL_ASSERT(x.size() == A_.cols());
  double largest = -kInfinity;
  for (Eigen::Index r = 0; r < A_.rows(); ++r) {
    largest = std::max(largest, (A_.row(r).dot(x) - b_[r]) / row_norms_[r]);
  }
  return largest;
}

ExpressionSet::ExpressionSet(std::shared_ptr<const StatePredicate> predicate, std::string_view what)
    : predicate_(std::move(predicate)) {
  require(predicate_ != nullptr, fmt::format("{}: no predicate", what));
  require(predicate_->dim() > 0, fmt::format("{}: the predicate takes no state", what));
}

bool ExpressionSet::contains(const Eigen::Ref<const Vector>& x) const {
  DSRL_ASSERT(x.size() == dim());
  return predicate_->value(x) <= 0.0;  // false for NaN
}

double ExpressionSet::signed_distance(const Eigen::Ref<const Vector>& x) const {
  DSRL_ASSERT(x.size() == dim());
  const double g = predicate_->value(x);
  return std::isnan(g) ? kInfinity : g;
}

// ---- Region -----------------------------------------------------------------------------------

Region::Region(Ball ball)
    : shape_(std::move(ball)),
      bounding_box_(ball_bounding_box(std::get<Ball>(shape_))),
      center_(std::get<Ball>(shape_).center()) {}

Region::Region(Box box) : shape_(std::move(box)), bounding_box_(std::get<Box>(shape_)) {
  const Box& b = std::get<Box>(shape_);
  require(b.low().array().isFinite().any() || b.high().array().isFinite().any(),
          "a box with every bound infinite is the whole space, not a set to reach or avoid");
  if (b.is_bounded()) center_ = b.center();
}

Region::Region(HalfSpace space)
    : shape_(std::move(space)), bounding_box_(half_space_bounding_box(std::get<HalfSpace>(shape_))) {}

Region::Region(CoordinateBall ball)
    : shape_(std::move(ball)), bounding_box_(coordinate_ball_bounding_box(std::get<CoordinateBall>(shape_))) {}

Region::Region(Polytope polytope)
    : shape_(std::move(polytope)), bounding_box_(polytope_bounding_box(std::get<Polytope>(shape_))) {}

Region::Region(ExpressionSet set)
    : shape_(std::move(set)),
      bounding_box_(Box::with_infinite_bounds(Vector::Constant(std::get<ExpressionSet>(shape_).dim(), -kInfinity),
                                              Vector::Constant(std::get<ExpressionSet>(shape_).dim(), kInfinity))) {}

Region::Region(std::vector<Region> members, Box bounding_box)
    : shape_(std::monostate{}), members_(std::move(members)), bounding_box_(std::move(bounding_box)) {}

Region Region::union_of(std::vector<Region> members, std::string_view what) {
  require(!members.empty(), fmt::format("{}: a union needs at least one set", what));
  const int dim = members.front().dim();
  std::vector<Region> flat;
  for (std::size_t i = 0; i < members.size(); ++i) {
    Region& member = members[i];
    require(member.dim() == dim, fmt::format("{}: set {} has dimension {} but set 1 has {}", what,
                                             i + 1, member.dim(), dim));
    if (member.is_union()) {
      flat.insert(flat.end(), member.members_.begin(), member.members_.end());
    } else {
      flat.push_back(std::move(member));
    }
  }
  if (flat.size() == 1) return std::move(flat.front());
  Box bounds = union_bounding_box(flat);
  return Region(std::move(flat), std::move(bounds));
}

std::string to_string(Region::Kind kind) {
  switch (kind) {
    case Region::Kind::ball: return "ball";
    case Region::Kind::box: return "box";
    case Region::Kind::half_space: return "half-space";
    case Region::Kind::coordinate_ball: return "ball over chosen coordinates";
    case Region::Kind::polytope: return "polytope";
    case Region::Kind::expression: return "expression set";
    case Region::Kind::set_union: return "union";
  }
  return "union";
}

Region::Kind Region::kind() const {
  switch (shape_.index()) {
    case 1: return Kind::ball;
    case 2: return Kind::box;
    case 3: return Kind::half_space;
    case 4: return Kind::coordinate_ball;
    case 5: return Kind::polytope;
    case 6: return Kind::expression;
    default: return Kind::set_union;
  }
}

namespace {

// The shape held, or a one-line error naming what the region is instead.
template <class T, class Shape>
const T& shape_as(const Shape& shape, Region::Kind kind, const char* name) {
  if (!std::holds_alternative<T>(shape)) {
    throw InvalidArgument(fmt::format("region: a {} is not a {}", to_string(kind), name));
  }
  return std::get<T>(shape);
}

}  // namespace

const Ball& Region::ball() const { return shape_as<Ball>(shape_, kind(), "ball"); }
const Box& Region::box() const { return shape_as<Box>(shape_, kind(), "box"); }
const HalfSpace& Region::half_space() const { return shape_as<HalfSpace>(shape_, kind(), "half-space"); }
const CoordinateBall& Region::coordinate_ball() const {
  return shape_as<CoordinateBall>(shape_, kind(), "ball over chosen coordinates");
}
const Polytope& Region::polytope() const { return shape_as<Polytope>(shape_, kind(), "polytope"); }
const ExpressionSet& Region::expression() const { return shape_as<ExpressionSet>(shape_, kind(), "expression set"); }

bool Region::has_euclidean_distance() const {
  const auto all = members();
  return std::none_of(all.begin(), all.end(), [](const Region& m) { return m.is_expression(); });
}

std::span<const Region> Region::members() const {
  if (is_union()) return members_;
  return std::span<const Region>(this, 1);
}

const Vector& Region::center() const {
  if (!has_center()) {
    throw InvalidArgument(fmt::format("region: a {} has no centre",
                                      is_box() ? "box with an infinite bound" : to_string(kind())));
  }
  return center_;
}

bool Region::contains(const Eigen::Ref<const Vector>& x) const {
  DSRL_ASSERT(x.size() == dim());
  switch (kind()) {
    case Kind::ball: return std::get<Ball>(shape_).contains(x);
    case Kind::box: return std::get<Box>(shape_).contains(x);
    case Kind::half_space: return std::get<HalfSpace>(shape_).contains(x);
    case Kind::coordinate_ball: return std::get<CoordinateBall>(shape_).contains(x);
    case Kind::polytope: return std::get<Polytope>(shape_).contains(x);
    case Kind::expression: return std::get<ExpressionSet>(shape_).contains(x);
    case Kind::set_union: break;
  }
  return std::any_of(members_.begin(), members_.end(), [&](const Region& m) { return m.contains(x); });
}

double Region::distance_to_center(const Eigen::Ref<const Vector>& x) const {
  DSRL_ASSERT(x.size() == dim());
  return has_center() ? (x - center_).norm() : distance(x);
}

double Region::distance(const Eigen::Ref<const Vector>& x) const {
  DSRL_ASSERT(x.size() == dim());
  switch (kind()) {
    case Kind::ball: {
      const Ball& ball = std::get<Ball>(shape_);
      return std::max(0.0, (x - ball.center()).norm() - ball.radius());
    }
    case Kind::box: return std::get<Box>(shape_).distance(x);
    case Kind::half_space:
    case Kind::coordinate_ball:
    case Kind::polytope:
    case Kind::expression: return std::max(0.0, signed_distance(x));
    case Kind::set_union: break;
  }
  double nearest = kInfinity;
  for (const Region& member : members_) nearest = std::min(nearest, member.distance(x));
  return nearest;
}

double Region::signed_distance(const Eigen::Ref<const Vector>& x) const {
  DSRL_ASSERT(x.size() == dim());
  switch (kind()) {
    case Kind::ball: {
      const Ball& ball = std::get<Ball>(shape_);
      return (x - ball.center()).norm() - ball.radius();
    }
    case Kind::box: {
      const Box& box = std::get<Box>(shape_);
      if (!box.contains(x)) return box.distance(x);
      double depth = kInfinity;
      for (Eigen::Index i = 0; i < x.size(); ++i) {
        depth = std::min({depth, x[i] - box.low()[i], box.high()[i] - x[i]});
      }
      return -depth;
    }
    case Kind::half_space: return std::get<HalfSpace>(shape_).signed_distance(x);
    case Kind::coordinate_ball: return std::get<CoordinateBall>(shape_).signed_distance(x);
    case Kind::polytope: return std::get<Polytope>(shape_).signed_distance(x);
    case Kind::expression: return std::get<ExpressionSet>(shape_).signed_distance(x);
    case Kind::set_union: break;
  }
  double nearest = kInfinity;
  for (const Region& member : members_) nearest = std::min(nearest, member.signed_distance(x));
  return nearest;
}

double Region::reach_threshold() const {
  if (is_ball()) return ball().radius();
  if (is_box() && box().is_bounded()) return box().half_width().minCoeff();
  return 0.0;
}

double Region::max_distance_to_center(const Box& over) const {
  require(over.is_bounded(), "max_distance_to_center: the box must be bounded");
  require(over.dim() == dim(),
          fmt::format("max_distance_to_center: box has dimension {}, the set {}", over.dim(), dim()));
  require(has_euclidean_distance(),
          "max_distance_to_center: an expression set's d(s) = max(0, g(s)) has no bound over a box");
  if (has_center()) return max_distance_to_point(over, center_);
  double smallest = kInfinity;
  for (const Region& member : members()) {
    // A member's own d is its distance to the set, whether or not it has a centre.
    double far = 0.0;
    switch (member.kind()) {
      case Kind::ball:
        far = std::max(0.0, max_distance_to_point(over, member.ball().center()) - member.ball().radius());
        break;
      case Kind::box: far = max_distance_to_box(member.box(), over); break;
      case Kind::half_space: far = max_distance_to_half_space(member.half_space(), over); break;
      case Kind::coordinate_ball: far = max_distance_to_coordinate_ball(member.coordinate_ball(), over); break;
      case Kind::polytope: far = max_distance_to_polytope(member.polytope(), over); break;
      case Kind::expression:
      case Kind::set_union: DSRL_ASSERT(false); break;
    }
    smallest = std::min(smallest, far);
  }
  return smallest;
}

}  // namespace dsrl
