#include "dsrl/task/toml.h"

#include <gtest/gtest.h>

#include <limits>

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
      {"rhs count", R"toml(name = "unicycle"
dt = 0.1
deadline = 5
[plant]
type = "ode"
rhs = ["cos(x3)", "sin(x3)"]
[actions]
low = [-1]
high = [1]
[initial]
low = [0, 0, 0]
high = [1, 1, 1]
[target]
center = [0, 0, 0]
radius = 1
)toml", "bad.toml: plant.rhs has 2 entries but the state has 3"},
  };
  for (const BadTask& bad : cases) {
    try {
      task_from_toml(bad.text, "bad.toml");
      ADD_FAILURE() << bad.what << ": no error";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(bad.expected_fragment), std::string::npos)
          << bad.what << ": " << e.what();
      EXPECT_EQ(std::string(e.what()).rfind("bad.toml: ", 0), 0u) << bad.what << ": " << e.what();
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


// A mass-spring task: at rest at x1 = 1 by the deadline, the position never above 1.6.
const char* kSpring = R"toml(
name = "spring"
dt = 0.1
deadline = 30
[plant]
type = "ode"
rhs = ["x2", "-x1 - 0.5*x1^3 - 0.4*x2 + u1"]
[actions]
low = [-2]
high = [2]
[initial]
low = [-0.5, -0.2]
high = [0.5, 0.2]
[target]
center = [1.0, 0.0]
radius = 0.1
[[unsafe]]
low = [1.6, -inf]
high = [inf, inf]
)toml";

TEST(TaskToml, InfiniteBoxBoundsReadAndPrintBack) {
  const Task task = task_from_toml(kSpring, "spring.toml");
  ASSERT_EQ(task.unsafe().size(), 1u);
  const Region& above = task.unsafe()[0];
  ASSERT_TRUE(above.is_box());
  EXPECT_EQ(above.box().low()[1], -std::numeric_limits<double>::infinity());
  EXPECT_TRUE(above.contains(make_vector({5.0, 100.0})));
  EXPECT_FALSE(above.contains(make_vector({1.5, 0.0})));
  EXPECT_EQ(task.spec(30), "F[1,30](sqrt((x1 - 1)^2 + x2^2) <= 0.1) & G[1,30](x1 < 1.6)");
  const std::string text = task_to_toml(task);
  EXPECT_NE(text.find("[[unsafe]]\nlow = [1.6, -inf]\nhigh = [inf, inf]\n"), std::string::npos) << text;
  EXPECT_EQ(task_to_toml(task_from_toml(text)), text);
}

TEST(TaskToml, EveryFormRoundTrips) {
  // Target forms replace the [target] table; unsafe forms are appended as [[unsafe]] tables.
  const std::string spring = kSpring;
  const std::string ball_target = "[target]\ncenter = [1.0, 0.0]\nradius = 0.1\n";
  struct Form {
    const char* what;
    std::string target;  // empty: keep the ball
    std::string unsafe;
    Region::Kind target_kind;
    std::size_t unsafe_count;
  };
  const std::vector<Form> forms = {
      {"half-space target", "[target]\na = [1, 1]\nb = 0.5\n", "", Region::Kind::half_space, 1},
      {"unbounded box target", "[target]\nlow = [0.9, -inf]\nhigh = [1.1, inf]\n", "", Region::Kind::box, 1},
      {"union target",
       "[[target]]\ncenter = [1.0, 0.0]\nradius = 0.1\n[[target]]\na = [-1, 0]\nb = -1.2\n"
       "[[target]]\nlow = [-3, -3]\nhigh = [-2, -2]\n",
       "", Region::Kind::set_union, 1},
      {"several unsafe sets", "",
       "[[unsafe]]\na = [0, 1]\nb = -2\n[[unsafe]]\ncenter = [-1, -1]\nradius = 0.2\n"
       "[[unsafe]]\nlow = [-inf, 3]\nhigh = [-4, inf]\n",
       Region::Kind::ball, 4},
      {"a lone [[target]] is that set", "[[target]]\na = [1, 0]\nb = 2\n", "", Region::Kind::half_space, 1},
      {"ball over x1 target", "[target]\ndims = [1]\ncenter = [1.0]\nradius = 0.1\n", "",
       Region::Kind::coordinate_ball, 1},
      {"polytope target", "[target]\nA = [[1, 0], [-1, 0], [0, 1], [1, 1]]\nb = [1.1, -0.9, 0.5, 1.5]\n", "",
       Region::Kind::polytope, 1},
      {"expression target", "[target]\nexpr = \"(x1-1)^2 + x2^2 - 0.01\"\n", "", Region::Kind::expression, 1},
      {"union of the new forms",
       "[[target]]\ndims = [2, 1]\ncenter = [0, 1]\nradius = 0.1\n[[target]]\nA = [[1, 1]]\nb = [-3]\n"
       "[[target]]\nexpr = \"abs(x1 + 2) - 0.3\"\n",
       "", Region::Kind::set_union, 1},
      {"new unsafe forms", "",
       "[[unsafe]]\ndims = [2]\ncenter = [-3]\nradius = 0.5\n[[unsafe]]\nA = [[1, 0], [0, -1]]\nb = [-2, 1]\n"
       "[[unsafe]]\nexpr = \"x1 + x2^2 + 4\"\n",
       Region::Kind::ball, 4},
  };
  for (const Form& form : forms) {
    std::string text = spring + form.unsafe;
    if (!form.target.empty()) text = replace(text, ball_target, form.target);
    const Task task = task_from_toml(text, form.what);
    EXPECT_EQ(task.target().kind(), form.target_kind) << form.what;
    EXPECT_EQ(task.unsafe().size(), form.unsafe_count) << form.what;
    const std::string printed = task_to_toml(task);
    const Task again = task_from_toml(printed, form.what);
    EXPECT_EQ(task_to_toml(again), printed) << form.what;
    EXPECT_EQ(again.spec_template(), task.spec_template()) << form.what;
    // The reloaded sets are the same sets: same membership and distance on probe states.
    Rng rng(3);
    for (int i = 0; i < 200; ++i) {
      const Vector x = make_vector({rng.uniform(-5, 5), rng.uniform(-5, 5)});
      EXPECT_EQ(again.target().contains(x), task.target().contains(x)) << form.what;
      EXPECT_EQ(again.target().signed_distance(x), task.target().signed_distance(x)) << form.what;
      EXPECT_EQ(again.in_unsafe(x), task.in_unsafe(x)) << form.what;
    }
  }
}

TEST(TaskToml, SetErrorsNameTheFileAndTheKey) {
  const std::string spring = kSpring;
  const std::string ball_target = "[target]\ncenter = [1.0, 0.0]\nradius = 0.1\n";
  const std::vector<BadTask> cases = {
      {"infinite initial bound", replace(spring, "high = [0.5, 0.2]", "high = [0.5, inf]"),
       "spring.toml: initial.high[2] must be finite (got inf): initial states are drawn from this box"},
      {"infinite limits", spring + "[limits]\nlow = [-inf, -10]\nhigh = [10, 10]\n",
       "spring.toml: limits.low[1] must be finite"},
      {"infinite action bound", replace(spring, "high = [2]", "high = [inf]"), "spring.toml: actions.high[1] must be finite"},
      {"ragged initial", replace(spring, "low = [-0.5, -0.2]", "low = [-0.5]"),
       "spring.toml: initial.high has 2 entries but initial.low has 1"},
      {"ragged unsafe", replace(spring, "low = [1.6, -inf]", "low = [1.6]"),
       "spring.toml: unsafe[1].high has 2 entries but unsafe[1].low has 1"},
      {"nan bound", replace(spring, "low = [1.6, -inf]", "low = [1.6, nan]"), "spring.toml: unsafe[1].low[2] must be a number"},
      {"whole-space box", replace(spring, "low = [1.6, -inf]", "low = [-inf, -inf]"),
       "spring.toml: unsafe[1] has no finite bound"},
      {"low = inf", replace(spring, "low = [1.6, -inf]\nhigh = [inf, inf]", "low = [inf, -inf]\nhigh = [inf, 5]"),
       "spring.toml: unsafe[1]: low[1] = inf leaves the box empty"},
      {"zero normal", replace(spring, ball_target, "[target]\na = [0, 0]\nb = 1\n"), "spring.toml: target: a must not be zero"},
      {"half-space without b", replace(spring, ball_target, "[target]\na = [1, 0]\n"), "spring.toml: target.b is missing"},
      {"ball and half-space", replace(spring, ball_target, "[target]\na = [1, 0]\nb = 1\nradius = 2\n"),
       "spring.toml: target has the keys of a ball and of a half-space"},
      {"union dimensions", replace(spring, ball_target, "[[target]]\na = [1, 0]\nb = 1\n[[target]]\na = [1]\nb = 1\n"),
       "spring.toml: target[2] has dimension 1 but target[1] has 2"},
      {"union member error", replace(spring, ball_target, "[[target]]\na = [1, 0]\nb = 1\n[[target]]\nradius = -1\ncenter = [0, 0]\n"),
       "spring.toml: target[2]: radius must be > 0"},
      {"dims out of range", replace(spring, ball_target, "[target]\ndims = [1, 3]\ncenter = [1, 0]\nradius = 0.1\n"),
       "spring.toml: target: dims[2] = 3 is not a state coordinate 1..2"},
      {"dims not whole", replace(spring, ball_target, "[target]\ndims = [1.5]\ncenter = [1]\nradius = 0.1\n"),
       "spring.toml: target.dims[1] must be a whole number"},
      {"dims and center", replace(spring, ball_target, "[target]\ndims = [1]\ncenter = [1, 0]\nradius = 0.1\n"),
       "spring.toml: target: center has 2 entries but dims names 1 coordinates"},
      {"polytope columns", replace(spring, ball_target, "[target]\nA = [[1, 0, 0]]\nb = [1]\n"),
       "spring.toml: target.A has 3 columns but the state has 2 coordinates"},
      {"polytope rows", replace(spring, ball_target, "[target]\nA = [[1, 0], [0, 1]]\nb = [1]\n"),
       "spring.toml: target.b has 1 entries but target.A has 2 rows"},
      {"polytope zero row", replace(spring, ball_target, "[target]\nA = [[1, 0], [0, 0]]\nb = [1, 1]\n"),
       "spring.toml: target: row 2 of A is zero"},
      {"b alone", replace(spring, ball_target, "[target]\nb = 1\n"), "spring.toml: target needs center and radius"},
      {"half-space and polytope", replace(spring, ball_target, "[target]\na = [1, 0]\nA = [[1, 0]]\nb = 1\n"),
       "spring.toml: target has the keys of a half-space and of a polytope"},
      {"expression unknown symbol", replace(spring, ball_target, "[target]\nexpr = \"x3^2 - 1\"\n"),
       "spring.toml: target: expr 'x3^2 - 1': "},
      {"expression list", replace(spring, ball_target, "[target]\nexpr = \"x1, x2\"\n"),
       "spring.toml: target: expr 'x1, x2' gives 2 values"},
      {"expression not text", replace(spring, ball_target, "[target]\nexpr = 3\n"),
       "spring.toml: target.expr must be a string"},
      {"target not a table", "target = 3\n" + replace(spring, ball_target, ""),
       "spring.toml: target must be a [target] table"},
      {"union target of wrong dimension", replace(spring, ball_target, "[[target]]\na = [1]\nb = 1\n[[target]]\na = [2]\nb = 1\n"),
       "spring.toml: target has dimension 1 but the plant's state has 2"},
      {"non-finite A", R"toml(name = "x"
dt = 0.1
deadline = 5
[plant]
type = "linear"
A = [[inf]]
B = [[1]]
[actions]
low = [-1]
high = [1]
[initial]
low = [0]
high = [1]
[target]
a = [1]
b = 0
)toml", "spring.toml: plant.A must be finite"},
      {"empty discrete set", replace(spring, "low = [-2]\nhigh = [2]", "set = [[1], [1, 2]]"),
       "spring.toml: actions.set[2] has 2 entries, expected 1"},
  };
  for (const BadTask& bad : cases) {
    try {
      task_from_toml(bad.text, "spring.toml");
      ADD_FAILURE() << bad.what << ": no error";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(bad.expected_fragment), std::string::npos)
          << bad.what << ": " << e.what();
    }
  }
}

}  // namespace
}  // namespace dsrl::task
