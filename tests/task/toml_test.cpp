#include "dsrl/task/toml.h"

#include <gtest/gtest.h>

#include "dsrl/core/error.h"
#include "dsrl/task/registry.h"

namespace dsrl::task {
namespace {

const char* kDoubleIntegrator = R"toml(
name = "double-integrator"
description = "push a cart to the origin"
dt = 0.1
deadline = 25
[plant]
type = "linear"
time = "continuous"
A = [[0, 1], [0, 0]]
B = [[0], [1]]
[actions]
low = [-1.0]
high = [1.0]
[initial]
low = [-2.5, -0.5]
high = [-0.5, 0.5]
[target]
center = [0.0, 0.0]
radius = 0.2
[[unsafe]]
center = [-0.3, 0.25]
radius = 0.1
[limits]
low = [-10, -10]
high = [10, 10]
)toml";

TEST(TaskToml, ReadsTheDesignExample) {
  const Task task = task_from_toml(kDoubleIntegrator);
  EXPECT_EQ(task.name(), "double-integrator");
  EXPECT_EQ(task.deadline(), 25);
  EXPECT_EQ(task.state_dim(), 2);
  EXPECT_EQ(task.unsafe().size(), 1u);
  // ZOH of the double integrator: Ad = [[1, dt], [0, 1]], Bd = [dt^2/2, dt].
  const auto& linear = dynamic_cast<const plant::LinearPlant&>(task.plant());
  EXPECT_NEAR(linear.Ad()(0, 1), 0.1, 1e-15);
  EXPECT_NEAR(linear.Bd()(0, 0), 0.005, 1e-15);
  EXPECT_NEAR(linear.Bd()(1, 0), 0.1, 1e-15);
}

TEST(TaskToml, OdePlantFromExpressions) {
  const Task task = task_from_toml(R"toml(
name = "pendulum-ode"
dt = 0.05
deadline = 40
spec = "F[1,{T}](abs(x1) < 0.1)"
[plant]
type = "ode"
rhs = ["x2", "-sin(x1) + u1"]
substeps = 4
[actions]
set = [[-1.0], [0.0], [1.0]]
[initial]
low = [-0.5, 0]
high = [0.5, 0]
[target]
low = [-0.1, -0.1]
high = [0.1, 0.1]
)toml");
  EXPECT_TRUE(task.actions().is_discrete());
  EXPECT_EQ(task.plant().kind(), "expression-ode");
  EXPECT_EQ(task.spec(40), "F[1,40](abs(x1) < 0.1)");
}

TEST(TaskToml, EveryBuiltinPrintsTomlThatReadsBackToTheSameText) {
  for (const std::string& name : builtin_task_names()) {
    const std::string text = task_to_toml(builtin_task(name));
    const std::string again = task_to_toml(task_from_toml(text, name));
    EXPECT_EQ(text, again) << name;
  }
  const std::string text = task_to_toml(task_from_toml(kDoubleIntegrator));
  EXPECT_EQ(text, task_to_toml(task_from_toml(text)));
}

TEST(TaskToml, BuiltinDynamicsSurviveTheRoundTrip) {
  const Task coded = builtin_task("attitude");
  const Task parsed = task_from_toml(task_to_toml(coded));
  Vector x = Vector::LinSpaced(6, -0.5, 0.5), a(6), b(6);
  const Vector u = Vector::Constant(3, 0.7);
  coded.plant().step(x, u, a);
  parsed.plant().step(x, u, b);
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-12);
}

struct BadTask {
  const char* what;
  std::string text;
  const char* expected_fragment;
};

std::string replace(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

TEST(TaskToml, RejectsEachBadInputNamingTheField) {
  const std::string base = kDoubleIntegrator;
  const std::vector<BadTask> cases = {
      {"radius <= 0", replace(base, "radius = 0.2", "radius = 0"), "target: radius must be > 0"},
      {"negative radius", replace(base, "radius = 0.1", "radius = -1"), "unsafe[1]: radius must be > 0"},
      {"deadline < 1", replace(base, "deadline = 25", "deadline = 0"), "deadline must be >= 1"},
      {"missing deadline", replace(base, "deadline = 25", ""), "deadline is missing"},
      {"fractional deadline", replace(base, "deadline = 25", "deadline = 2.5"), "deadline must be a whole number"},
      {"empty box", replace(base, "high = [-0.5, 0.5]", "high = [-3.5, 0.5]"), "initial: empty box"},
      {"wrong A shape", replace(base, "A = [[0, 1], [0, 0]]", "A = [[0, 1, 0], [0, 0, 0]]"), "plant.A must be square"},
      {"ragged A", replace(base, "A = [[0, 1], [0, 0]]", "A = [[0, 1], [0]]"), "plant.A row 2 has 1 entries"},
      {"B rows", replace(base, "B = [[0], [1]]", "B = [[0], [1], [2]]"), "plant.B has 3 rows"},
      {"missing field", replace(base, "[target]\ncenter = [0.0, 0.0]\nradius = 0.2\n", ""), "target is missing"},
      {"target dimension", replace(base, "center = [0.0, 0.0]", "center = [0.0, 0.0, 0.0]"), "target has dimension 3"},
      {"action dimension", replace(base, "low = [-1.0]\nhigh = [1.0]", "low = [-1.0, -1]\nhigh = [1.0, 1]"), "actions have dimension 2"},
      {"unknown key", replace(base, "radius = 0.2", "raduis = 0.2"), "target.raduis is not a known key"},
      {"string for number", replace(base, "dt = 0.1", "dt = \"fast\""), "dt must be a number"},
      {"non-positive dt", replace(base, "dt = 0.1", "dt = -0.1"), "dt must be > 0"},
      {"plant type", replace(base, "type = \"linear\"", "type = \"quadratic\""), "plant.type must be"},
      {"time kind", replace(base, "time = \"continuous\"", "time = \"later\""), "plant.time must be"},
      {"ball and box", replace(base, "radius = 0.2", "radius = 0.2\nlow = [0, 0]"), "not both"},
      {"initial outside limits", replace(base, "low = [-10, -10]", "low = [-1, -10]"), "inside the limits"},
      {"bad rhs", R"toml(name = "x"
dt = 0.1
deadline = 5
[plant]
type = "ode"
rhs = ["x2 +", "x1"]
[actions]
low = [-1]
high = [1]
[initial]
low = [0, 0]
high = [1, 1]
[target]
center = [0, 0]
radius = 1
)toml", "plant.rhs[1]"},
  };
  for (const BadTask& bad : cases) {
    try {
      task_from_toml(bad.text, "bad.toml");
      ADD_FAILURE() << bad.what << ": no error";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(bad.expected_fragment), std::string::npos)
          << bad.what << ": " << e.what();
    }
  }
}

TEST(TaskToml, SyntaxErrorReportsTheLine) {
  try {
    task_from_toml("name = \"x\"\ndt = 0.1\ndeadline = = 3\n", "broken.toml");
    FAIL();
  } catch (const ParseError& e) {
    EXPECT_EQ(e.line(), 3);
    EXPECT_NE(std::string(e.what()).find("broken.toml:3"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace dsrl::task
