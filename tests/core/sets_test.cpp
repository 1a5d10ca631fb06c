#include "dsrl/core/sets.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "dsrl/core/error.h"

namespace dsrl {
namespace {

Vector v(std::initializer_list<double> values) { return make_vector(values); }

TEST(Box, RejectsEmptyMismatchedAndNonFinite) {
  EXPECT_THROW(Box(v({0, 1}), v({1})), InvalidArgument);
  EXPECT_THROW(Box(v({0, 2}), v({1, 1}), "initial"), InvalidArgument);
  EXPECT_THROW(Box(v({0}), v({INFINITY})), InvalidArgument);
  EXPECT_THROW(Box(Vector(0), Vector(0)), InvalidArgument);
  try {
    Box(v({0, 2}), v({1, 1}), "initial");
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("initial"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("empty"), std::string::npos);
  }
}

TEST(Box, ContainsDistanceAndSampling) {
  const Box box(v({0, -1}), v({2, 1}));
  EXPECT_TRUE(box.contains(v({2, 1})));
  EXPECT_FALSE(box.contains(v({2.1, 0})));
  EXPECT_DOUBLE_EQ(box.distance(v({1, 0})), 0.0);
  EXPECT_DOUBLE_EQ(box.distance(v({5, 5})), 5.0);  // (3, 4) outside the corner
  Rng rng(0);
  Vector x(2);
  for (int i = 0; i < 1000; ++i) {
    box.sample(rng, x);
    EXPECT_TRUE(box.contains(x));
  }
}

TEST(Ball, RejectsNonPositiveRadius) {
  EXPECT_THROW(Ball(v({0}), 0.0), InvalidArgument);
  EXPECT_THROW(Ball(v({0}), -1.0, "target"), InvalidArgument);
}

TEST(Region, BallDistancesAndThreshold) {
  const Region target(Ball(v({1, 0}), 0.5));
  EXPECT_TRUE(target.contains(v({1.5, 0})));
  EXPECT_FALSE(target.contains(v({1.5, 0.01})));
  EXPECT_DOUBLE_EQ(target.distance_to_center(v({4, 4})), 5.0);
  EXPECT_DOUBLE_EQ(target.signed_distance(v({4, 4})), 4.5);
  EXPECT_DOUBLE_EQ(target.signed_distance(v({1, 0})), -0.5);
  EXPECT_DOUBLE_EQ(target.reach_threshold(), 0.5);
}

TEST(Region, BoxDistancesAndThreshold) {
  const Region unsafe(Box(v({0, 0}), v({2, 4})));
  EXPECT_DOUBLE_EQ(unsafe.distance_to_center(v({1, 2})), 0.0);
  EXPECT_DOUBLE_EQ(unsafe.signed_distance(v({0.5, 2})), -0.5);
  EXPECT_DOUBLE_EQ(unsafe.signed_distance(v({5, 8})), 5.0);
  EXPECT_DOUBLE_EQ(unsafe.reach_threshold(), 1.0);
}


constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(Box, InfiniteBoundsOnlyWhenAsked) {
  EXPECT_THROW(Box(v({1.6, -kInf}), v({kInf, kInf}), "unsafe"), InvalidArgument);
  const Box above = Box::with_infinite_bounds(v({1.6, -kInf}), v({kInf, kInf}), "unsafe");
  EXPECT_FALSE(above.is_bounded());
  EXPECT_TRUE(Box(v({0}), v({1})).is_bounded());
  EXPECT_TRUE(above.contains(v({1.6, -1e300})));
  EXPECT_FALSE(above.contains(v({1.59, 0})));
  EXPECT_DOUBLE_EQ(above.distance(v({1.0, 1e300})), 0.6);
  EXPECT_DOUBLE_EQ(above.distance(v({7.0, 3.0})), 0.0);
  EXPECT_EQ(above.half_width()[0], kInf);
  // A whole-space box is a valid Box (the bounding box of a half-space), never NaN inside.
  const Box everything = Box::with_infinite_bounds(v({-kInf}), v({kInf}));
  EXPECT_DOUBLE_EQ(everything.distance(v({5})), 0.0);
}

TEST(Box, InfiniteBoundsThatWouldEmptyTheBoxAreRejected) {
  const std::vector<std::pair<std::pair<Vector, Vector>, const char*>> cases = {
      {{v({kInf}), v({kInf})}, "low[1] = inf"},
      {{v({-kInf}), v({-kInf})}, "high[1] = -inf"},
      {{v({NAN}), v({1})}, "nan"},
      {{v({2, 0}), v({1, kInf})}, "empty box"},
      {{v({0}), v({1, 2})}, "low has 1 entries but high has 2"},
  };
  for (const auto& [bounds, fragment] : cases) {
    try {
      Box::with_infinite_bounds(bounds.first, bounds.second, "target");
      ADD_FAILURE() << fragment << ": no error";
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).rfind("target: ", 0), 0u) << e.what();
    }
  }
}

TEST(HalfSpace, ValuesByHandAndBadInput) {
  const HalfSpace h(v({3, 4}), 5);  // 3 x1 + 4 x2 <= 5, ||a|| = 5
  EXPECT_TRUE(h.contains(v({0, 0})));
  EXPECT_TRUE(h.contains(v({3, -1})));  // on the plane
  EXPECT_FALSE(h.contains(v({3, -0.99})));
  EXPECT_DOUBLE_EQ(h.signed_distance(v({3, 4})), 4.0);  // (25 - 5) / 5
  EXPECT_DOUBLE_EQ(h.signed_distance(v({0, 0})), -1.0);
  EXPECT_THROW(HalfSpace(v({0, 0}), 1), InvalidArgument);
  EXPECT_THROW(HalfSpace(v({1, NAN}), 1), InvalidArgument);
  EXPECT_THROW(HalfSpace(v({1}), kInf), InvalidArgument);
  EXPECT_THROW(HalfSpace(Vector(0), 1), InvalidArgument);
  EXPECT_THROW(HalfSpace(v({1e200, 1e200}), 1), InvalidArgument);
}

TEST(Region, UnboundedBoxByHand) {
  // "Position above 1.6": x1 >= 1.6, any velocity.
  const Region above(Box::with_infinite_bounds(v({1.6, -kInf}), v({kInf, kInf})));
  EXPECT_TRUE(above.is_box());
  EXPECT_FALSE(above.has_center());
  EXPECT_DOUBLE_EQ(above.signed_distance(v({1.0, 7.0})), 0.6);
  EXPECT_DOUBLE_EQ(above.signed_distance(v({2.0, -3.0})), -0.4);
  EXPECT_DOUBLE_EQ(above.distance_to_center(v({1.0, 7.0})), 0.6);  // no centre: distance to the set
  EXPECT_DOUBLE_EQ(above.distance_to_center(v({2.0, 0.0})), 0.0);
  EXPECT_DOUBLE_EQ(above.reach_threshold(), 0.0);
  EXPECT_EQ(above.bounding_box().low()[0], 1.6);
  EXPECT_EQ(above.bounding_box().high()[1], kInf);
  // A band 0.9 <= x1 <= 1.1 with any x2: the depth is to the nearer finite face.
  const Region band(Box::with_infinite_bounds(v({0.9, -kInf}), v({1.1, kInf})));
  EXPECT_NEAR(band.signed_distance(v({1.05, 1e6})), -0.05, 1e-15);
  EXPECT_THROW(Region(Box::with_infinite_bounds(v({-kInf}), v({kInf}))), InvalidArgument);
  // Asking a set for what it does not have is an error, not a crash.
  try {
    above.center();
    ADD_FAILURE() << "an unbounded box has no centre";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "region: a box with an infinite bound has no centre");
  }
  EXPECT_THROW(above.ball(), InvalidArgument);
  EXPECT_THROW(above.half_space(), InvalidArgument);
  EXPECT_NO_THROW(above.box());
}

TEST(Region, BallsAndBoundedBoxesKeepTheirCentre) {
  const Region ball(Ball(v({1, 0}), 0.5));
  const Region box(Box(v({0, 0}), v({2, 4})));
  EXPECT_TRUE(ball.has_center());
  EXPECT_TRUE(box.has_center());
  EXPECT_EQ(ball.center(), v({1, 0}));
  EXPECT_EQ(box.center(), v({1, 2}));
  EXPECT_EQ(box.members().size(), 1u);
  EXPECT_EQ(&box.members()[0], &box);
  EXPECT_DOUBLE_EQ(box.distance(v({1, 2})), 0.0);
  EXPECT_DOUBLE_EQ(box.distance_to_center(v({4, 2})), 3.0);
}

TEST(Region, HalfSpaceByHand) {
  const Region below(HalfSpace(v({1, 1}), 2));  // x1 + x2 <= 2
  EXPECT_TRUE(below.is_half_space());
  EXPECT_FALSE(below.has_center());
  EXPECT_NEAR(below.signed_distance(v({2, 2})), std::sqrt(2.0), 1e-15);
  EXPECT_NEAR(below.distance_to_center(v({2, 2})), std::sqrt(2.0), 1e-15);
  EXPECT_DOUBLE_EQ(below.distance_to_center(v({0, 0})), 0.0);
  EXPECT_DOUBLE_EQ(below.reach_threshold(), 0.0);
  // Not axis-aligned: unbounded everywhere. Axis-aligned: one finite face.
  EXPECT_EQ(below.bounding_box().high()[0], kInf);
  const Region left(HalfSpace(v({0, -2}), 3));  // x2 >= -1.5
  EXPECT_EQ(left.bounding_box().low()[1], -1.5);
  EXPECT_EQ(left.bounding_box().high()[1], kInf);
  EXPECT_EQ(left.bounding_box().low()[0], -kInf);
}

TEST(Region, UnionByHand) {
  const Region u = Region::union_of(
      {Region(Ball(v({0, 0}), 1)), Region(HalfSpace(v({-1, 0}), -3))}, "target");  // ball or x1 >= 3
  EXPECT_TRUE(u.is_union());
  EXPECT_EQ(u.members().size(), 2u);
  EXPECT_FALSE(u.has_center());
  EXPECT_TRUE(u.contains(v({0.5, 0.5})));
  EXPECT_TRUE(u.contains(v({10, 100})));
  EXPECT_FALSE(u.contains(v({2, 0})));
  EXPECT_DOUBLE_EQ(u.signed_distance(v({2, 0})), 1.0);     // 1 to either member
  EXPECT_DOUBLE_EQ(u.signed_distance(v({2.5, 0})), 0.5);   // nearer the half-space
  EXPECT_DOUBLE_EQ(u.signed_distance(v({0, 0})), -1.0);    // the ball's depth
  EXPECT_DOUBLE_EQ(u.distance_to_center(v({2.5, 0})), 0.5);
  EXPECT_DOUBLE_EQ(u.reach_threshold(), 0.0);
  EXPECT_EQ(u.bounding_box().low(), v({-1, -kInf}));
  EXPECT_EQ(u.bounding_box().high(), v({kInf, kInf}));
  // Unions flatten; a union of one set is that set.
  const Region nested = Region::union_of({u, Region(Box(v({5, 5}), v({6, 6})))});
  EXPECT_EQ(nested.members().size(), 3u);
  const Region single = Region::union_of({Region(Ball(v({0}), 1))});
  EXPECT_TRUE(single.is_ball());
  EXPECT_THROW(Region::union_of({}), InvalidArgument);
  EXPECT_THROW(Region::union_of({Region(Ball(v({0}), 1)), Region(Ball(v({0, 0}), 1))}), InvalidArgument);
}

// ---- property tests against a brute-force check ---------------------------------------------

// A 2-D set described independently of Region, with its own membership test.
struct Shape {
  enum Kind { ball, box, half_space } kind;
  Vector p, q;  // ball: centre, (radius); box: low, high; half-space: a, (b)
  double r = 0;

  bool inside(const Vector& x) const {
    switch (kind) {
      case ball: return (x - p).squaredNorm() <= r * r;
      case box: return x[0] >= p[0] && x[0] <= q[0] && x[1] >= p[1] && x[1] <= q[1];
      case half_space: return p[0] * x[0] + p[1] * x[1] <= r;
    }
    return false;
  }
  Region region() const {
    switch (kind) {
      case ball: return Region(Ball(p, r));
      case box: return Region(Box::with_infinite_bounds(p, q));
      case half_space: return Region(HalfSpace(p, r));
    }
    return Region(Ball(p, 1));
  }
};

// Fat sets (radius, width >= 0.5) meeting the middle of the grid below; boxes drop each bound
// with probability 0.3.
Shape random_shape(Rng& rng) {
  Shape s{static_cast<Shape::Kind>(rng.uniform_index(3)), Vector(2), Vector(2)};
  if (s.kind == Shape::ball) {
    s.p << rng.uniform(-1.5, 1.5), rng.uniform(-1.5, 1.5);
    s.r = rng.uniform(0.5, 1.5);
  } else if (s.kind == Shape::box) {
    do {
      for (int i = 0; i < 2; ++i) {
        s.p[i] = rng.uniform(-1.5, 0.5);
        s.q[i] = s.p[i] + rng.uniform(0.5, 2.0);
        if (rng.uniform() < 0.3) s.p[i] = -kInf;
        if (rng.uniform() < 0.3) s.q[i] = kInf;
      }
    } while (!s.p.array().isFinite().any() && !s.q.array().isFinite().any());
  } else {
    const double angle = rng.uniform(0, 2 * std::numbers::pi), scale = rng.uniform(0.5, 3.0);
    s.p << scale * std::cos(angle), scale * std::sin(angle);
    s.r = s.p[0] * rng.uniform(-1, 1) + s.p[1] * rng.uniform(-1, 1);
  }
  return s;
}

// The grid [-4, 4]^2 with spacing h. Queries stay in [-2.5, 2.5]^2, so a nearest point closer
// than 1.4 is inside the grid; it is then within 2h of a grid point of the same side.
constexpr double kH = 0.04;
constexpr double kTolerance = 2 * kH;
constexpr double kReach = 1.4;

std::vector<Vector> grid() {
  std::vector<Vector> points;
  for (int i = 0; i <= 200; ++i)
    for (int j = 0; j <= 200; ++j) points.push_back(v({-4 + i * kH, -4 + j * kH}));
  return points;
}

// The distance from x to the nearest grid point with inside(g) == side.
template <typename Inside>
double nearest(const std::vector<Vector>& points, const Vector& x, const Inside& inside, bool side) {
  double best = kInf;
  for (const Vector& g : points) {
    if (inside(g) == side) best = std::min(best, (g - x).norm());
  }
  return best;
}

// |sd| is the true distance to the other side, which is at most the grid's and, when that is
// close, at least the grid's minus the tolerance.
void expect_matches_grid(double sd, double brute, const std::string& what) {
  EXPECT_LE(std::abs(sd), brute + 1e-12) << what;
  if (brute <= kReach) {
    EXPECT_GE(std::abs(sd), brute - kTolerance) << what;
  }
}

TEST(RegionProperty, MembershipAndSignedDistanceOfBallsBoxesAndHalfSpacesMatchBruteForce) {
  const std::vector<Vector> points = grid();
  Rng rng(2024);
  for (int set = 0; set < 24; ++set) {
    const Shape shape = random_shape(rng);
    const Region region = shape.region();
    auto inside = [&](const Vector& x) { return shape.inside(x); };
    for (int query = 0; query < 40; ++query) {
      const Vector x = v({rng.uniform(-2.5, 2.5), rng.uniform(-2.5, 2.5)});
      const std::string what = fmt::format("set {} (kind {}) at ({}, {})", set, static_cast<int>(shape.kind), x[0], x[1]);
      const bool in = shape.inside(x);
      ASSERT_EQ(region.contains(x), in) << what;
      const double sd = region.signed_distance(x);
      EXPECT_EQ(sd <= 0, in) << what;
      expect_matches_grid(sd, nearest(points, x, inside, !in), what);
      EXPECT_DOUBLE_EQ(region.distance(x), std::max(0.0, sd)) << what;
      if (!region.has_center()) {
        EXPECT_DOUBLE_EQ(region.distance_to_center(x), region.distance(x)) << what;
      }
    }
  }
}

TEST(RegionProperty, UnionsAreTheirMembersCombined) {
  const std::vector<Vector> points = grid();
  Rng rng(77);
  for (int set = 0; set < 16; ++set) {
    std::vector<Shape> shapes(2 + rng.uniform_index(2));
    std::vector<Region> members;
    for (Shape& shape : shapes) {
      shape = random_shape(rng);
      members.push_back(shape.region());
    }
    const Region u = Region::union_of(members);
    auto inside = [&](const Vector& x) {
      return std::any_of(shapes.begin(), shapes.end(), [&](const Shape& s) { return s.inside(x); });
    };
    for (int query = 0; query < 40; ++query) {
      const Vector x = v({rng.uniform(-2.5, 2.5), rng.uniform(-2.5, 2.5)});
      const std::string what = fmt::format("union {} at ({}, {})", set, x[0], x[1]);
      const bool in = inside(x);
      ASSERT_EQ(u.contains(x), in) << what;
      const double sd = u.signed_distance(x);
      EXPECT_EQ(sd <= 0, in) << what;
      double smallest = kInf;
      for (const Region& member : members) smallest = std::min(smallest, member.signed_distance(x));
      EXPECT_EQ(sd, smallest) << what;
      if (!in) {
        // Outside, the minimum over members is the exact distance to the union.
        expect_matches_grid(sd, nearest(points, x, inside, true), what);
      } else {
        // Inside, minus the largest depth in one member: at most the depth in the union.
        EXPECT_LE(-sd, nearest(points, x, inside, false) + 1e-12) << what;
      }
      EXPECT_DOUBLE_EQ(u.distance_to_center(x), std::max(0.0, sd)) << what;
    }
  }
}

TEST(RegionProperty, MaxDistanceOverABoxIsExactForOneSetAndAnUpperBoundForAUnion) {
  Rng rng(5);
  for (int set = 0; set < 30; ++set) {
    // Reserved: GCC 12 warns falsely (-Wstringop-overflow) on the variant's move when this vector
    // grows from one element.
    std::vector<Region> members;
    members.reserve(2);
    members.push_back(random_shape(rng).region());
    if (set % 3 == 2) members.push_back(random_shape(rng).region());
    const Region region = Region::union_of(members);
    const double x0 = rng.uniform(-3, 2), y0 = rng.uniform(-3, 2);
    const Box over(v({x0, y0}), v({x0 + rng.uniform(0, 2), y0 + rng.uniform(0, 2)}));
    double brute = 0;  // a grid with the corners on it
    for (int i = 0; i <= 40; ++i) {
      for (int j = 0; j <= 40; ++j) {
        const Vector x = over.low() + (over.high() - over.low()).cwiseProduct(v({i / 40.0, j / 40.0}));
        brute = std::max(brute, region.distance_to_center(x));
      }
    }
    const double bound = region.max_distance_to_center(over);
    EXPECT_GE(bound, brute - 1e-12) << set;
    if (!region.is_union()) {
      EXPECT_NEAR(bound, brute, 1e-12) << set;
    }
  }
  const Region ball(Ball(v({0, 0}), 1));
  EXPECT_DOUBLE_EQ(ball.max_distance_to_center(Box(v({3, 4}), v({3, 4}))), 5.0);  // to the centre
  EXPECT_THROW(ball.max_distance_to_center(Box(v({0}), v({1}))), InvalidArgument);
  EXPECT_THROW(ball.max_distance_to_center(Box::with_infinite_bounds(v({0, 0}), v({1, kInf}))),
               InvalidArgument);
}

}  // namespace
}  // namespace dsrl
