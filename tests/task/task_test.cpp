#include "dsrl/task/task.h"

#include <gtest/gtest.h>

#include <numbers>

#include "dsrl/core/error.h"
#include "dsrl/task/registry.h"

namespace dsrl::task {
namespace {

TEST(BuiltinTasks, MatchDesignTable) {
  const Task motor = builtin_task("dcmotor");
  EXPECT_EQ(motor.state_dim(), 3);
  EXPECT_DOUBLE_EQ(motor.dt(), 0.1);
  EXPECT_FALSE(motor.actions().is_discrete());
  EXPECT_DOUBLE_EQ(motor.actions().bounds().high()[0], 10.0);
  EXPECT_EQ(motor.deadlines(), (std::vector<int>{15, 20, 30}));
  EXPECT_TRUE(motor.is_reach_avoid());
  EXPECT_DOUBLE_EQ(motor.target().ball().radius(), 0.5);
  EXPECT_DOUBLE_EQ(motor.target().ball().center()[0], std::numbers::pi / 2);
  EXPECT_DOUBLE_EQ(motor.unsafe()[0].ball().center()[0], std::numbers::pi / 4);
  EXPECT_DOUBLE_EQ(motor.initial().low()[2], -10.0);

  const Task discrete = builtin_task("dcmotor-discrete");
  EXPECT_DOUBLE_EQ(discrete.dt(), 0.05);
  EXPECT_EQ(discrete.actions().size(), 6);
  EXPECT_EQ(discrete.deadline(), 100);
  EXPECT_DOUBLE_EQ(discrete.initial().high()[2], 1.0);

  const Task attitude = builtin_task("attitude");
  EXPECT_EQ(attitude.state_dim(), 6);
  EXPECT_EQ(attitude.actions().dim(), 3);
  EXPECT_TRUE(attitude.is_reach_avoid());
  EXPECT_FALSE(builtin_task("attitude-reach").is_reach_avoid());
  EXPECT_TRUE(attitude.state_limit().has_value());

  const Task chain = builtin_task("chain:7");
  EXPECT_EQ(chain.actions().size(), 2);
  EXPECT_TRUE(chain.target().contains(Vector::Constant(1, 7.0)));
  EXPECT_FALSE(chain.target().contains(Vector::Constant(1, 6.0)));

  const Task pendulum = builtin_task("pendulum");
  EXPECT_EQ(pendulum.deadline(), 200);
  EXPECT_DOUBLE_EQ(pendulum.dt(), 0.05);
}

TEST(BuiltinTasks, UnknownNameListsTheKnownOnes) {
  try {
    builtin_task("dc-motor");
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("dcmotor-discrete"), std::string::npos);
  }
  EXPECT_THROW(builtin_task("chain:0"), InvalidArgument);
  EXPECT_THROW(builtin_task("chain:x"), InvalidArgument);
}

TEST(Task, DerivedSpecNamesTargetAndUnsafeSetsWithDeadline) {
  const Task motor = builtin_task("dcmotor");
  EXPECT_EQ(motor.spec(20),
            "F[1,20](sqrt((x1 - 1.5707963267948966)^2 + x2^2 + x3^2) <= 0.5) & "
            "G[1,20](sqrt((x1 - 0.7853981633974483)^2 + x2^2 + x3^2) > 0.2)");
  EXPECT_EQ(builtin_task("chain").spec(5), "F[1,5](x1 >= 3 & x1 <= 3)");
  EXPECT_EQ(motor.signal_names(), (std::vector<std::string>{"x1", "x2", "x3"}));
}

TEST(Task, ObservationBoxCoversInitialAndTargetWithUnitWidthForPoints) {
  const Task chain = builtin_task("chain");
  EXPECT_DOUBLE_EQ(chain.observation_box().low()[0], 0.0);
  EXPECT_DOUBLE_EQ(chain.observation_box().high()[0], 3.0);
  const Task motor = builtin_task("dcmotor");
  EXPECT_DOUBLE_EQ(motor.observation_box().low()[1], -1.0);
  EXPECT_DOUBLE_EQ(motor.observation_box().high()[0], std::numbers::pi);
}

TEST(Task, CopiesAreIndependentAndEqual) {
  const Task a = builtin_task("attitude");
  Task b = a;
  EXPECT_NE(&a.plant(), &b.plant());
  EXPECT_EQ(b.name(), "attitude");
  b = builtin_task("dcmotor");
  EXPECT_EQ(b.state_dim(), 3);
}

TEST(Task, LimitsAndUnsafeMembership) {
  const Task attitude = builtin_task("attitude");
  EXPECT_TRUE(attitude.within_limits(Vector::Zero(6)));
  EXPECT_FALSE(attitude.within_limits(Vector::Constant(6, 11.0)));
  Vector bad = Vector::Zero(6);
  bad[2] = NAN;
  EXPECT_FALSE(attitude.within_limits(bad));
  Vector x = Vector::Zero(6);
  x[2] = 0.2;
  EXPECT_TRUE(attitude.in_unsafe(x));
  x[2] = 0.6;
  EXPECT_FALSE(attitude.in_unsafe(x));
}

}  // namespace
}  // namespace dsrl::task
