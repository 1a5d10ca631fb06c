// The sets users write beyond balls, boxes and half-spaces: a ball over chosen coordinates, a
// polytope A x <= b and an expression set g(x) <= 0. Hand-worked cases first, then properties
// against a brute-force membership check written from the definitions.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "dsrl/core/error.h"
#include "dsrl/core/random.h"
#include "dsrl/core/sets.h"

namespace dsrl {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

Vector v(std::initializer_list<double> values) { return make_vector(values); }

// A predicate from a C++ function (the task module makes them from text).
class FunctionPredicate final : public StatePredicate {
 public:
  FunctionPredicate(int dim, std::vector<int> coordinates, std::function<double(const Vector&)> g)
      : dim_(dim), coordinates_(std::move(coordinates)), g_(std::move(g)) {}
  int dim() const override { return dim_; }
  double value(const Eigen::Ref<const Vector>& x) const override { return g_(Vector(x)); }
  const std::string& text() const override { return text_; }
  const std::vector<int>& coordinates() const override { return coordinates_; }

 private:
  int dim_;
  std::vector<int> coordinates_;
  std::function<double(const Vector&)> g_;
  std::string text_ = "g";
};

Region expression(int dim, std::vector<int> coordinates, std::function<double(const Vector&)> g) {
  return Region(ExpressionSet(std::make_shared<FunctionPredicate>(dim, std::move(coordinates), std::move(g))));
}

TEST(CoordinateBall, DiscInXYAnyHeading) {
  // The disc of radius 0.6 around (2, 0) in (x1, x2) of a three-state car.
  const Region disc(CoordinateBall({0, 1}, v({2, 0}), 0.6, 3));
  EXPECT_EQ(disc.kind(), Region::Kind::coordinate_ball);
  EXPECT_TRUE(disc.contains(v({2.59, 0, 100})));
  EXPECT_TRUE(disc.contains(v({2, 0.5, -3})));
  // 0.67 m from the centre is outside (the box approximation of the issue counted it).
  EXPECT_FALSE(disc.contains(v({2 + 0.67, 0, 0})));
  EXPECT_DOUBLE_EQ(disc.signed_distance(v({5, 4, 9})), 5.0 - 0.6);
  EXPECT_DOUBLE_EQ(disc.signed_distance(v({2, 0, 9})), -0.6);
  EXPECT_FALSE(disc.has_center());
  EXPECT_DOUBLE_EQ(disc.reach_threshold(), 0.0);
  EXPECT_DOUBLE_EQ(disc.distance_to_center(v({2, 0.3, 7})), 0.0);
  EXPECT_DOUBLE_EQ(disc.distance_to_center(v({2, 1.6, 7})), 1.0);
  EXPECT_DOUBLE_EQ(disc.bounding_box().low()[0], 1.4);
  EXPECT_DOUBLE_EQ(disc.bounding_box().high()[1], 0.6);
  EXPECT_EQ(disc.bounding_box().high()[2], kInf);
  // d over [0, 3] x [0, 1] x [-1, 1]: farthest corner (0, 1): sqrt(4 + 1) - 0.6.
  EXPECT_DOUBLE_EQ(disc.max_distance_to_center(Box(v({0, 0, -1}), v({3, 1, 1}))), std::sqrt(5.0) - 0.6);
  // The coordinates keep their written order: centre (0, 2) over (x2, x1).
  const Region swapped(CoordinateBall({1, 0}, v({0, 2}), 0.6, 3));
  EXPECT_TRUE(swapped.contains(v({2.5, 0.2, 0})));
}

TEST(CoordinateBall, RejectsBadDims) {
  EXPECT_THROW(CoordinateBall({}, Vector(0), 1.0, 3), InvalidArgument);
  EXPECT_THROW(CoordinateBall({0, 0}, v({1, 1}), 1.0, 3), InvalidArgument);
  EXPECT_THROW(CoordinateBall({0, 3}, v({1, 1}), 1.0, 3), InvalidArgument);
  EXPECT_THROW(CoordinateBall({0, 1}, v({1}), 1.0, 3), InvalidArgument);
  EXPECT_THROW(CoordinateBall({0}, v({1}), 0.0, 3), InvalidArgument);
  try {
    CoordinateBall({0, 4}, v({1, 1}), 1.0, 3, "target");
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("target: dims[2] = 5"), std::string::npos) << e.what();
  }
}

TEST(Polytope, TriangleDistancesAndBounds) {
  // x1 >= 0, x2 >= 0, x1 + x2 <= 2.
  const Region triangle(Polytope((Matrix(3, 2) << -1, 0, 0, -1, 1, 1).finished(), v({0, 0, 2})));
  EXPECT_TRUE(triangle.contains(v({0, 0})));
  EXPECT_TRUE(triangle.contains(v({1, 1})));
  EXPECT_FALSE(triangle.contains(v({1.01, 1})));
  // Inside: minus the distance to the nearest facet: (0.5, 0.5) is 0.5 from two legs.
  EXPECT_DOUBLE_EQ(triangle.signed_distance(v({0.5, 0.5})), -0.5);
  // Outside beyond the hypotenuse, nearest point inside that facet: exact.
  EXPECT_DOUBLE_EQ(triangle.signed_distance(v({2, 2})), 2.0 / std::sqrt(2.0));
  // Outside beyond a vertex: a lower bound (true distance to (0, 0) from (-3, -4) is 5).
  EXPECT_DOUBLE_EQ(triangle.signed_distance(v({-3, -4})), 4.0);
  EXPECT_DOUBLE_EQ(triangle.distance(v({-3, -4})), 4.0);
  // Bounding box from the axis-aligned rows only.
  EXPECT_DOUBLE_EQ(triangle.bounding_box().low()[0], 0.0);
  EXPECT_EQ(triangle.bounding_box().high()[0], kInf);
  // d over [3, 4] x [3, 4]: the largest row excess, (8 - 2) / sqrt(2).
  EXPECT_DOUBLE_EQ(triangle.max_distance_to_center(Box(v({3, 3}), v({4, 4}))), 6.0 / std::sqrt(2.0));
  const Region square(Polytope((Matrix(4, 2) << 1, 0, -1, 0, 0, 1, 0, -1).finished(), v({1, 1, 2, 0})));
  EXPECT_DOUBLE_EQ(square.bounding_box().low()[0], -1.0);
  EXPECT_DOUBLE_EQ(square.bounding_box().high()[1], 2.0);
}

TEST(Polytope, RejectsBadInput) {
  EXPECT_THROW(Polytope(Matrix(0, 2), Vector(0)), InvalidArgument);
  EXPECT_THROW(Polytope((Matrix(1, 2) << 1, 0).finished(), v({1, 2})), InvalidArgument);
  EXPECT_THROW(Polytope((Matrix(2, 2) << 1, 0, 0, 0).finished(), v({1, 2})), InvalidArgument);
  EXPECT_THROW(Polytope((Matrix(1, 2) << 1, kInf).finished(), v({1})), InvalidArgument);
  EXPECT_THROW(Polytope((Matrix(1, 2) << 1, 0).finished(), v({std::nan("")})), InvalidArgument);
}

TEST(ExpressionSet, ValueIsTheSignedDistance) {
  const Region disc = expression(2, {0, 1}, [](const Vector& x) { return (x[0] - 3) * (x[0] - 3) + x[1] * x[1] - 0.25; });
  EXPECT_TRUE(disc.contains(v({3.5, 0})));
  EXPECT_FALSE(disc.contains(v({3.5, 0.01})));
  EXPECT_DOUBLE_EQ(disc.signed_distance(v({3, 0})), -0.25);
  EXPECT_DOUBLE_EQ(disc.signed_distance(v({3, 1})), 0.75);
  EXPECT_DOUBLE_EQ(disc.distance_to_center(v({3, 1})), 0.75);
  EXPECT_FALSE(disc.has_euclidean_distance());
  EXPECT_EQ(disc.bounding_box().low()[0], -kInf);
  EXPECT_THROW(disc.max_distance_to_center(Box(v({0, 0}), v({1, 1}))), InvalidArgument);
  // Not a number: outside, at an infinite distance.
  const Region root = expression(1, {0}, [](const Vector& x) { return std::sqrt(x[0]) - 1; });
  EXPECT_FALSE(root.contains(v({-1})));
  EXPECT_EQ(root.signed_distance(v({-1})), kInf);
  EXPECT_THROW(ExpressionSet(nullptr), InvalidArgument);
  const Region with = Region::union_of({disc, Region(Ball(v({0, 0}), 1))});
  EXPECT_FALSE(with.has_euclidean_distance());
  EXPECT_TRUE(Region(Ball(v({0, 0}), 1)).has_euclidean_distance());
}

// ---- properties against brute force ----------------------------------------------------------

struct Case {
  Region region;
  std::function<bool(const Vector&)> member;  // written from the definition, independently
};

Case random_coordinate_ball(Rng& rng, int n) {
  std::vector<int> dims;
  for (int i = 0; i < n; ++i) {
    if (rng.uniform() < 0.6) dims.push_back(i);
  }
  if (dims.empty()) dims.push_back(static_cast<int>(rng.uniform_index(static_cast<std::uint64_t>(n))));
  if (dims.size() > 1 && rng.uniform() < 0.5) std::swap(dims.front(), dims.back());
  Vector c(static_cast<Eigen::Index>(dims.size()));
  for (Eigen::Index k = 0; k < c.size(); ++k) c[k] = rng.uniform(-1, 1);
  const double r = rng.uniform(0.2, 1.5);
  auto member = [dims, c, r](const Vector& x) {
    double sum = 0;
    for (std::size_t k = 0; k < dims.size(); ++k) sum += std::pow(x[dims[k]] - c[static_cast<Eigen::Index>(k)], 2);
    return sum <= r * r;
  };
  return {Region(CoordinateBall(dims, c, r, n)), member};
}

Case random_polytope(Rng& rng, int n) {
  const int rows = 1 + static_cast<int>(rng.uniform_index(5));
  Matrix A(rows, n);
  Vector b(rows);
  for (int r = 0; r < rows; ++r) {
    for (int i = 0; i < n; ++i) A(r, i) = rng.uniform() < 0.25 ? 0.0 : rng.uniform(-2, 2);
    if (A.row(r).norm() == 0) A(r, 0) = 1;
    b[r] = rng.uniform(-0.5, 1.5);
  }
  auto member = [A, b](const Vector& x) {
    for (Eigen::Index r = 0; r < A.rows(); ++r) {
      double dot = 0;
      for (Eigen::Index i = 0; i < A.cols(); ++i) dot += A(r, i) * x[i];
      if (dot > b[r]) return false;
    }
    return true;
  };
  return {Region(Polytope(A, b)), member};
}

Case random_expression(Rng& rng, int n) {
  const Vector c = Vector::NullaryExpr(n, [&](Eigen::Index) { return rng.uniform(-1, 1); });
  const Vector w = Vector::NullaryExpr(n, [&](Eigen::Index) { return rng.uniform(0.2, 2); });
  const double level = rng.uniform(0.1, 1.5);
  std::vector<int> all;
  for (int i = 0; i < n; ++i) all.push_back(i);
  // A weighted quadratic level set, or a weighted sup-norm ball.
  if (rng.uniform() < 0.5) {
    auto g = [c, w, level](const Vector& x) { return (w.array() * (x - c).array().square()).sum() - level; };
    return {expression(n, all, g), [g](const Vector& x) { return g(x) <= 0; }};
  }
  auto g = [c, w, level](const Vector& x) { return (w.array() * (x - c).array().abs()).maxCoeff() - level; };
  return {expression(n, all, g), [g](const Vector& x) { return g(x) <= 0; }};
}

Case random_case(Rng& rng, int n) {
  switch (rng.uniform_index(3)) {
    case 0: return random_coordinate_ball(rng, n);
    case 1: return random_polytope(rng, n);
    default: return random_expression(rng, n);
  }
}

TEST(SetKindsProperty, MembershipAndSignsAgreeWithBruteForce) {
  Rng rng(2412);
  int inside = 0, outside = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const int n = 1 + static_cast<int>(rng.uniform_index(4));
    const Case c = random_case(rng, n);
    const Box& bounds = c.region.bounding_box();
    for (int q = 0; q < 50; ++q) {
      Vector x(n);
      for (int i = 0; i < n; ++i) x[i] = rng.uniform(-3, 3);
      const bool in = c.member(x);
      ASSERT_EQ(c.region.contains(x), in) << to_string(c.region.kind());
      const double sd = c.region.signed_distance(x);
      if (in) {
        EXPECT_LE(sd, 0.0);
        EXPECT_EQ(c.region.distance(x), 0.0);
        EXPECT_TRUE(bounds.contains(x)) << to_string(c.region.kind());
      } else {
        EXPECT_GT(sd, 0.0);
        EXPECT_GT(c.region.distance(x), 0.0);
      }
      (in ? inside : outside) += 1;
    }
  }
  EXPECT_GT(inside, 2000);
  EXPECT_GT(outside, 2000);
}

// The Euclidean claims: a ball over chosen coordinates is exact; a polytope's signed distance is
// exact inside and a lower bound outside, checked against points drawn in the set.
TEST(SetKindsProperty, DistancesBoundTheBruteForceDistance) {
  Rng rng(77);
  for (int trial = 0; trial < 150; ++trial) {
    const int n = 1 + static_cast<int>(rng.uniform_index(3));
    const Case c = rng.uniform() < 0.5 ? random_coordinate_ball(rng, n) : random_polytope(rng, n);
    std::vector<Vector> in_set;
    for (int k = 0; k < 4000; ++k) {
      Vector y(n);
      for (int i = 0; i < n; ++i) y[i] = rng.uniform(-4, 4);
      if (c.member(y)) in_set.push_back(y);
    }
    for (int q = 0; q < 20; ++q) {
      Vector x(n);
      for (int i = 0; i < n; ++i) x[i] = rng.uniform(-3, 3);
      if (c.member(x)) continue;
      const double d = c.region.distance(x);
      for (const Vector& y : in_set) ASSERT_LE(d, (x - y).norm() + 1e-12) << to_string(c.region.kind());
    }
    if (c.region.is_coordinate_ball() && !in_set.empty()) {
      // Exact: the nearest drawn point is close to the claimed distance when many are drawn in.
      const CoordinateBall& ball = c.region.coordinate_ball();
      Vector x = Vector::Zero(n);
      x[ball.dims().front()] = ball.center()[0] + ball.radius() + 1.0;
      for (std::size_t k = 1; k < ball.dims().size(); ++k) x[ball.dims()[k]] = ball.center()[static_cast<Eigen::Index>(k)];
      EXPECT_DOUBLE_EQ(c.region.distance(x), 1.0);
    }
  }
}

TEST(SetKindsProperty, MaxDistanceOverABoxBoundsEveryPoint) {
  Rng rng(5);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 1 + static_cast<int>(rng.uniform_index(3));
    const Case c = rng.uniform() < 0.5 ? random_coordinate_ball(rng, n) : random_polytope(rng, n);
    Vector low(n), high(n);
    for (int i = 0; i < n; ++i) {
      low[i] = rng.uniform(-3, 2);
      high[i] = low[i] + rng.uniform(0.1, 2);
    }
    const Box box(low, high);
    const double far = c.region.max_distance_to_center(box);
    Vector x(n);
    for (int k = 0; k < 200; ++k) {
      box.sample(rng, x);
      ASSERT_LE(c.region.distance_to_center(x), far + 1e-12);
    }
  }
}

TEST(SetKindsProperty, UnionsOfNewKindsAreInSomeMember) {
  Rng rng(31);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 1 + static_cast<int>(rng.uniform_index(3));
    const Case a = random_case(rng, n), b = random_case(rng, n);
    const Region both = Region::union_of({a.region, b.region});
    for (int q = 0; q < 30; ++q) {
      Vector x(n);
      for (int i = 0; i < n; ++i) x[i] = rng.uniform(-3, 3);
      const bool in = a.member(x) || b.member(x);
      ASSERT_EQ(both.contains(x), in);
      EXPECT_EQ(both.signed_distance(x) <= 0.0, in);
    }
  }
}

}  // namespace
}  // namespace dsrl
