#include "dsrl/core/sets.h"

#include <gtest/gtest.h>

#include <cmath>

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

}  // namespace
}  // namespace dsrl
