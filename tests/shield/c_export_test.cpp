// The C shield (shield/c_export.h) against dsrl itself: the expressions against muparser, the plant
// step against plant::Plant::step, the set tests against core/sets.h, and the shield's guarantee
// replayed in env::Env. Every C file is compiled with gcc -std=c99 -Wall -Wextra -pedantic -Werror.

#include "dsrl/shield/c_export.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <sstream>

#include "controller/support.h"
#include "dsrl/controller/formats.h"
#include "dsrl/controller/network_policy.h"
#include "dsrl/core/error.h"
#include "dsrl/controller/sac_export.h"
#include "dsrl/eval/witness.h"
#include "dsrl/plant/expression_c.h"
#include "dsrl/plant/plant.h"
#include "dsrl/shield/shielded_episodes.h"
#include "dsrl/task/registry.h"
#include "dsrl/task/toml.h"

namespace dsrl::shield {
namespace {

using controller::testing::TempDir;
using controller::testing::read_text;
using controller::testing::run;
using controller::testing::write_text;

const std::string kCompiler = "gcc -std=c99 -O2 -Wall -Wextra -pedantic -Werror";

std::string compile(const TempDir& dir, const std::string& source, const std::string& program) {
  const std::string log = dir.file(program + ".log");
  const std::string command = kCompiler + " -I'" + dir.path().string() + "' '" + source + "' -lm -o '" + dir.file(program) + "'";
  EXPECT_EQ(run(command, log), 0) << command << "\n" << read_text(log);
  return dir.file(program);
}

// Runs `program` on `input`; its output as numbers (printf's %a and decimals, nan and inf too).
std::vector<double> run_numbers(const TempDir& dir, const std::string& program, const std::string& input) {
  write_text(dir.file("input.txt"), input);
  const std::string out = dir.file("output.txt");
  EXPECT_EQ(run("'" + program + "' < '" + dir.file("input.txt") + "'", out), 0) << read_text(out);
  std::istringstream in(read_text(out));
  std::vector<double> values;
  for (std::string token; in >> token;) values.push_back(std::strtod(token.c_str(), nullptr));
  return values;
}

std::string hex(double x) { return fmt::format("{:a} ", x); }

bool same_bits(double a, double b) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b);
  return a == b;
}

// ---- Expressions ---------------------------------------------------------------------------

TEST(ExpressionToC, GivesMuparsersValuesBitForBit) {
  // Every construct of muparser's default grammar that task files may use, and the byte code's
  // optimisations (folded constants, x*c + d, x^2..x^4 as products).
  const std::vector<std::string> expressions = {
      "0.25*(u1 + x2*x3)",
      "-x1^2 + x2^3 - x3^4 + (x1 + x2)^3 + abs(x1)^0.5 + x1^5",
      "2*x1*3 + x2/4 - 5 + 0.1*x3*3 + 3*x1 + 2*x1 - x1 + x1",
      "0.5*(u1 + 3) / 7 + 4*(2*x2) / 3",
      "sin(x1)*cos(x2) + tan(x3)",
      "asin(x1/10) + acos(x2/10) + atan(x3)",
      "sinh(x1) + cosh(x2) + tanh(x3)",
      "asinh(x1) + acosh(abs(x2) + 1) + atanh(x3/10)",
      "log(abs(x1) + 1) + ln(abs(x2) + 1) + log2(abs(x3) + 1) + log10(abs(x1) + 2)",
      "exp(x1/3) + sqrt(abs(x2)) + sqrt(x3)",
      "sign(x1) + rint(x2) + abs(x3) + sign(0*x1)",
      "sum(x1, x2, x3) + avg(x1, u1) + min(x1, x2, x3) - max(u1, u2, x1) + min(x1)",
      "x1 > 0 ? x2 : (x3 < 1 ? u1 : -u2)",
      "(x1 <= x2) + (x1 >= x3) + (x1 != x2) + (x1 == x1) + (x1 < 0 && x2 > 0) + (x1 > 1 || x3 < -1)",
      "_pi*x1 + _e - +x2 - -x3",
      "x1 + 2^3^2 + 1/0*0",
      "7",
      "u2",
  };
  TempDir dir;
  std::string source = "#include <math.h>\n#include <stdio.h>\n";
  for (std::size_t k = 0; k < expressions.size(); ++k) {
    source += plant::expression_to_c(expressions[k], 3, 2, fmt::format("f{}", k), "test");
  }
  source += "int main(void) {\n  double x[3], u[2];\n  for (;;) {\n    int i;\n"
            "    for (i = 0; i < 3; ++i) if (scanf(\"%lf\", &x[i]) != 1) return 0;\n"
            "    for (i = 0; i < 2; ++i) if (scanf(\"%lf\", &u[i]) != 1) return 0;\n";
  for (std::size_t k = 0; k < expressions.size(); ++k) source += fmt::format("    printf(\"%a \", f{}(x, u));\n", k);
  source += "    printf(\"\\n\");\n  }\n}\n";
  write_text(dir.file("expr.c"), source);
  const std::string program = compile(dir, dir.file("expr.c"), "expr");

  Rng rng(11);
  std::vector<Vector> xs, us;
  std::string input;
  for (int p = 0; p < 400; ++p) {
    Vector x(3), u(2);
    for (int i = 0; i < 3; ++i) x[i] = p < 40 ? std::round(rng.uniform(-2, 2)) : rng.uniform(-3, 3);
    for (int i = 0; i < 2; ++i) u[i] = rng.uniform(-2, 2);
    for (int i = 0; i < 3; ++i) input += hex(x[i]);
    for (int i = 0; i < 2; ++i) input += hex(u[i]);
    input += "\n";
    xs.push_back(x);
    us.push_back(u);
  }
  const std::vector<double> got = run_numbers(dir, program, input);
  ASSERT_EQ(got.size(), xs.size() * expressions.size());
  for (std::size_t k = 0; k < expressions.size(); ++k) {
    // muparser as the plant evaluates it: the expression as the first right-hand side.
    const plant::ExpressionOdePlant plant({expressions[k], "0", "0"}, 2, 1.0, 1);
    for (std::size_t p = 0; p < xs.size(); ++p) {
      Vector xdot(3);
      plant.rhs(xs[p], us[p], xdot);
      ASSERT_TRUE(same_bits(got[p * expressions.size() + k], xdot[0]))
          << expressions[k] << " at x = " << xs[p].transpose() << ", u = " << us[p].transpose() << ": C "
          << got[p * expressions.size() + k] << ", muparser " << xdot[0];
    }
  }
}

TEST(ExpressionToC, RefusesInOneLine) {
  EXPECT_THROW(plant::expression_to_c("x1 +", 2, 0, "g", "unsafe set 1"), InvalidArgument);
  EXPECT_THROW(plant::expression_to_c("x3", 2, 0, "g", "unsafe set 1"), InvalidArgument);
  EXPECT_THROW(plant::expression_to_c("u1", 2, 0, "g", "unsafe set 1"), InvalidArgument);
  EXPECT_THROW(plant::expression_to_c("x1, x2", 2, 0, "g", "unsafe set 1"), InvalidArgument);
  EXPECT_THROW(plant::expression_to_c("x1", 2, 0, "2g", "unsafe set 1"), InvalidArgument);
  try {
    plant::expression_to_c("x1 + y", 2, 0, "g", "unsafe set 1");
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("unsafe set 1: expr 'x1 + y'"), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
  }
}

// ---- The model: plant step and sets --------------------------------------------------------

controller::ExportedPolicy random_policy(const task::Task& task, env::ObservationKind observation,
                                         reward::RewardKind reward, std::uint64_t seed) {
  env::EnvConfig config;
  config.observation = observation;
  config.reward = reward;
  const env::Env env(task, config);
  const nn::Mlp<float> actor =
      controller::testing::random_actor(env.observation_dim(), env.action_dim(), {16, 16}, seed);
  return controller::export_sac_policy(actor, env);
}

// A program over the exported model: per input line x, u it prints the plant step's status and
// x_next, then in_target, in_unsafe, within_limits and d(s) of x (what the
// observation's memory starts from).
const char* kModelHarness = R"C(
#include <stdio.h>
#include "sh.c"
static double distance(const double x[sh_STATE_DIM]) {
  sh_memory m;
  sh_memory_reset(&m, x);
  return m.previous_distance;
}
int main(void) {
  double x[sh_STATE_DIM], u[sh_ACT_DIM], x_next[sh_STATE_DIM];
  for (;;) {
    int i, ok;
    for (i = 0; i < sh_STATE_DIM; ++i) if (scanf("%lf", &x[i]) != 1) return 0;
    for (i = 0; i < sh_ACT_DIM; ++i) if (scanf("%lf", &u[i]) != 1) return 0;
    ok = sh_plant_step(x, u, x_next);
    printf("%d ", ok);
    for (i = 0; i < sh_STATE_DIM; ++i) printf("%a ", ok ? x_next[i] : 0.0);
    printf("%d %d %d %a\n", sh_in_target(x), sh_in_unsafe(x), sh_within_limits(x), distance(x));
  }
}
)C";

struct ModelCheck {
  int points = 0, mismatched_steps = 0, in_target = 0, in_unsafe = 0, outside = 0;
  double worst_step = 0.0;  // largest |C - dsrl| relative to 1 + |x_next|
};

// Random states around the task's boxes and random inputs (a little outside the box too).
ModelCheck check_model(const task::Task& task, std::uint64_t seed, int points = 300) {
  TempDir dir;
  const controller::ExportedPolicy policy =
      random_policy(task, env::ObservationKind::rmdp_compact, reward::RewardKind::ds, seed);
  write_c(to_c_shield(policy, task, "sh"), dir.path().string());
  write_text(dir.file("model.c"), kModelHarness);
  const std::string program = compile(dir, dir.file("model.c"), "model");
  const int n = task.state_dim(), m = task.actions().dim();
  const Box& around = task.state_limit() ? *task.state_limit() : task.observation_box();
  const Box& actions = task.actions().bounds();
  Rng rng(seed);
  std::vector<Vector> xs, us;
  std::string input;
  for (int p = 0; p < points; ++p) {
    Vector x(n), u(m);
    for (int i = 0; i < n; ++i) x[i] = around.center()[i] + around.half_width()[i] * rng.uniform(-1.2, 1.2);
    for (int i = 0; i < m; ++i) u[i] = actions.center()[i] + actions.half_width()[i] * rng.uniform(-1.1, 1.1);
    for (int i = 0; i < n; ++i) input += hex(x[i]);
    for (int i = 0; i < m; ++i) input += hex(u[i]);
    input += "\n";
    xs.push_back(x);
    us.push_back(u);
  }
  const std::vector<double> got = run_numbers(dir, program, input);
  const std::size_t row = static_cast<std::size_t>(n) + 5;
  EXPECT_EQ(got.size(), xs.size() * row);
  ModelCheck check;
  if (got.size() != xs.size() * row) return check;
  for (std::size_t p = 0; p < xs.size(); ++p) {
    const double* r = &got[p * row];
    Vector next(n);
    const bool ok = task.plant().step(xs[p], us[p], next) == plant::StepStatus::ok;
    ++check.points;
    EXPECT_EQ(r[0] != 0.0, ok) << task.name() << " at " << xs[p].transpose();
    if (ok && r[0] != 0.0) {
      for (int i = 0; i < n; ++i) {
        const double difference = std::abs(r[1 + i] - next[i]) / (1.0 + std::abs(next[i]));
        check.worst_step = std::max(check.worst_step, difference);
        if (r[1 + i] != next[i]) ++check.mismatched_steps;
      }
    }
    const double* sets = r + 1 + n;
    EXPECT_EQ(sets[0] != 0.0, task.target().contains(xs[p])) << task.name() << " at " << xs[p].transpose();
    EXPECT_EQ(sets[1] != 0.0, task.in_unsafe(xs[p])) << task.name() << " at " << xs[p].transpose();
    EXPECT_EQ(sets[2] != 0.0, task.within_limits(xs[p])) << task.name() << " at " << xs[p].transpose();
    const double d = task.target().distance_to_center(xs[p]);
    EXPECT_NEAR(sets[3], d, 1e-12 * (1.0 + d)) << task.name() << " at " << xs[p].transpose();
    check.in_target += task.target().contains(xs[p]);
    check.in_unsafe += task.in_unsafe(xs[p]);
    check.outside += !task.within_limits(xs[p]);
  }
  return check;
}

std::string example(const std::string& file) { return std::string(DSRL_SOURCE_DIR) + "/docs/examples/" + file; }

TEST(CShieldModel, PlantStepIsDsrlsOnBuiltinAndExampleTasks) {
  struct Case {
    std::string task;
    bool linear;
  };
  const std::vector<Case> cases = {
      {"dcmotor", true},
      {"attitude", false},
      {"pendulum", false},
      {example("double-integrator.toml"), true},
      {example("two-mass-spring.toml"), true},
      {example("spring.toml"), false},
      {example("pendulum-swing.toml"), false},
      {example("unicycle.toml"), false},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.task);
    const task::Task task = task::load_task(c.task);
    const ModelCheck check = check_model(task, 5);
    ASSERT_EQ(check.points, 300);
    ::testing::Test::RecordProperty(fmt::format("worst_relative_step_difference_{}", task.name()),
                                    fmt::format("{:.3g}", check.worst_step));
    if (c.linear) {
      // Eigen's matrix-vector product may sum in another order than the C loop.
      EXPECT_LT(check.worst_step, 1e-14);
    } else {
      // The same operations in the same order on the same libm: the same bits.
      EXPECT_EQ(check.mismatched_steps, 0) << "worst relative difference " << check.worst_step;
    }
  }
}

// A 3-state task with a set of every kind, for the set tests.
task::Task all_sets_task(Region target) {
  task::TaskDefinition d;
  d.name = "sets";
  d.plant = std::make_unique<plant::LinearPlant>(Matrix::Zero(3, 3), Matrix::Identity(3, 3), 0.1,
                                                 plant::LinearPlant::Time::continuous);
  d.actions = task::ActionSpace::box(Vector::Constant(3, -1), Vector::Constant(3, 1));
  d.initial = Box(Vector::Constant(3, -0.2), Vector::Constant(3, 0.2));
  d.target = std::move(target);
  const double inf = std::numeric_limits<double>::infinity();
  d.unsafe.push_back(Region(Box(make_vector({1, 1, -3}), make_vector({2, 2, 3}))));
  d.unsafe.push_back(Region(Ball(make_vector({-1.5, 1.5, 0}), 0.7)));
  d.unsafe.push_back(Region(HalfSpace(make_vector({0.5, -1, 0.25}), -2.0)));
  d.unsafe.push_back(Region(CoordinateBall({2, 0}, make_vector({2.5, -2}), 0.6, 3)));
  d.unsafe.push_back(Region(Polytope((Matrix(3, 3) << 1, 1, 0, -1, 0, 0, 0, -1, 0).finished(), make_vector({-1.5, 2.8, 2.8}))));
  d.unsafe.push_back(Region(ExpressionSet(plant::parse_state_predicate("x1*x2 - x3^2 - 2.5", 3, "unsafe"))));
  d.unsafe.push_back(Region::union_of({Region(Box::with_infinite_bounds(make_vector({-inf, -inf, 2.5}),
                                                                        make_vector({inf, inf, inf}))),
                                       Region(Ball(make_vector({0, -2.5, 0}), 0.4))}));
  d.state_limit = Box(Vector::Constant(3, -3), Vector::Constant(3, 3));
  d.deadline = 10;
  return task::Task(std::move(d));
}

TEST(CShieldModel, SetTestsAreCoreMembershipForEverySetKind) {
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<Region> members = {
      Region(Ball(make_vector({0.5, 0, 0}), 0.9)),
      Region(Box(make_vector({-1, -0.5, -2}), make_vector({0, 0.5, 2}))),
      Region(Box::with_infinite_bounds(make_vector({-inf, -0.3, -inf}), make_vector({-2.2, 0.3, inf}))),
      Region(HalfSpace(make_vector({1, 1, 1}), -3.5)),
      Region(CoordinateBall({1}, make_vector({-2.6}), 0.3, 3)),
      Region(Polytope((Matrix(4, 3) << 1, 0, 0, -1, 0, 0, 0, 1, 1, 0, -1, -1).finished(), make_vector({2.5, -1.5, 1, 1}))),
      Region(ExpressionSet(plant::parse_state_predicate("sin(3*x1) + x2^2 - 0.3", 3, "target"))),
  };
  std::vector<Region> targets = members;
  targets.push_back(Region::union_of(members));
  int inside = 0, unsafe = 0, outside = 0;
  for (std::size_t k = 0; k < targets.size(); ++k) {
    SCOPED_TRACE(fmt::format("target {} ({})", k, to_string(targets[k].kind())));
    const ModelCheck check = check_model(all_sets_task(targets[k]), 20 + k, 400);
    EXPECT_EQ(check.points, 400);
    inside += check.in_target;
    unsafe += check.in_unsafe;
    outside += check.outside;
  }
  // The points test both sides of every kind of set.
  EXPECT_GT(inside, 100);
  EXPECT_GT(unsafe, 400);
  EXPECT_GT(outside, 100);
}

// ---- The shield ----------------------------------------------------------------------------

// Per episode: a line "x0 has_plan plan"; prints reset's result, then per step the code and u.
const char* kShieldHarness = R"C(
#include <stdio.h>
#include "sh.h"
static sh_shield s;
static double plan[sh_DEADLINE * sh_ACT_DIM];
int main(void) {
  double x[sh_STATE_DIM], u[sh_ACT_DIM], x_next[sh_STATE_DIM];
  int has_plan, i, t;
  for (;;) {
    for (i = 0; i < sh_STATE_DIM; ++i) if (scanf("%lf", &x[i]) != 1) return 0;
    if (scanf("%d", &has_plan) != 1) return 1;
    for (i = 0; i < (has_plan ? sh_DEADLINE * sh_ACT_DIM : 0); ++i) if (scanf("%lf", &plan[i]) != 1) return 1;
    printf("%d\n", sh_shield_reset(&s, x, has_plan ? plan : NULL));
    for (t = 0; t < sh_DEADLINE; ++t) {
      const int code = sh_shield_step(&s, x, u);
      printf("%d ", code);
      for (i = 0; i < sh_ACT_DIM; ++i) printf("%a ", u[i]);
      printf("\n");
      if (!sh_plant_step(x, u, x_next)) break;
      for (i = 0; i < sh_STATE_DIM; ++i) x[i] = x_next[i];
    }
    printf("%d\n", sh_shield_step(&s, x, u));
  }
}
)C";

struct ShieldEpisode {
  bool guarantee = false;
  std::vector<int> codes;
  std::vector<Vector> actions;
  int end_code = 0;
};

// Runs the compiled shield from each state with its plan (empty: NULL).
std::vector<ShieldEpisode> run_shield(const TempDir& dir, const std::string& program, const task::Task& task,
                                      int deadline, const std::vector<Vector>& states,
                                      const std::vector<std::vector<Vector>>& plans) {
  std::string input;
  for (std::size_t e = 0; e < states.size(); ++e) {
    for (Eigen::Index i = 0; i < states[e].size(); ++i) input += hex(states[e][i]);
    input += plans[e].empty() ? "0" : "1 ";
    for (const Vector& a : plans[e]) {
      for (Eigen::Index i = 0; i < a.size(); ++i) input += hex(a[i]);
    }
    input += "\n";
  }
  const std::vector<double> got = run_numbers(dir, program, input);
  const int m = task.actions().dim();
  std::vector<ShieldEpisode> episodes;
  std::size_t k = 0;
  for (std::size_t e = 0; e < states.size(); ++e) {
    ShieldEpisode episode;
    if (k >= got.size()) break;
    episode.guarantee = got[k++] != 0.0;
    for (int t = 0; t < deadline && k + static_cast<std::size_t>(m) < got.size(); ++t) {
      episode.codes.push_back(static_cast<int>(got[k++]));
      Vector u(m);
      for (int i = 0; i < m; ++i) u[i] = got[k++];
      episode.actions.push_back(u);
    }
    episode.end_code = static_cast<int>(got[k++]);
    episodes.push_back(episode);
  }
  EXPECT_EQ(k, got.size());
  return episodes;
}

// A random controller on task_name's environment and its C shield, compiled with kShieldHarness.
struct CompiledShield {
  task::Task task;
  env::Env env;
  controller::ExportedPolicy policy;
  TempDir dir;
  std::string program;

  CompiledShield(const std::string& task_name, int deadline, env::ObservationKind observation,
                 reward::RewardKind reward, std::uint64_t seed, double margin = 0.0)
      : task(task::load_task(task_name)),
        env(task, env_config(deadline, observation, reward)),
        policy(controller::export_sac_policy(
            controller::testing::random_actor(env.observation_dim(), env.action_dim(), {16}, seed), env)) {
    CShieldOptions options;
    options.margin = margin;
    write_c(to_c_shield(policy, task, "sh", options), dir.path().string());
    write_text(dir.file("shield.c"), kShieldHarness);
    program = compile(dir, dir.file("shield.c") + "' '" + dir.file("sh.c"), "shield");
  }

  static env::EnvConfig env_config(int deadline, env::ObservationKind observation, reward::RewardKind reward) {
    env::EnvConfig config;
    config.observation = observation;
    config.reward = reward;
    if (deadline > 0) config.deadline = deadline;
    return config;
  }
};

// Initial states drawn from the task's box, each with a witness searched on `judge` (empty where
// the search found none).
struct Start {
  Vector x0;
  std::vector<Vector> witness;
};
std::vector<Start> draw_starts(const task::Task& task, const task::Task& judge, int deadline, int states, Rng& rng) {
  std::vector<Start> starts;
  for (int e = 0; e < states; ++e) {
    Vector x0(task.state_dim());
    task.initial().sample(rng, x0);
    eval::WitnessQuery query;
    query.state = x0;
    query.steps_left = deadline;
    const eval::PointResult witness = eval::search_witness(judge, query, rng);
    starts.push_back({x0, witness.status == eval::PointStatus::witness ? witness.actions : std::vector<Vector>{}});
  }
  return starts;
}

// The guarantee in C: from every initial state with a witness, a random controller inside the C
// shield is deadline-safe, judged by env::Env replaying the actions the shield applied.
void check_guarantee(const std::string& task_name, int deadline, env::ObservationKind observation,
                     reward::RewardKind reward, int states, int* interventions, int* accepted) {
  SCOPED_TRACE(task_name);
  CompiledShield c(task_name, deadline, observation, reward, 3);
  deadline = c.env.deadline();
  Rng rng(17);
  std::vector<Vector> x0s;
  std::vector<std::vector<Vector>> plans;
  for (const Start& start : draw_starts(c.task, c.task, deadline, states, rng)) {
    if (start.witness.empty()) continue;
    x0s.push_back(start.x0);
    plans.push_back(start.witness);
  }
  ASSERT_GE(x0s.size(), static_cast<std::size_t>(states / 2)) << "too few witnesses to test the guarantee";
  const std::vector<ShieldEpisode> episodes = run_shield(c.dir, c.program, c.task, deadline, x0s, plans);
  ASSERT_EQ(episodes.size(), x0s.size());
  env::Env env = c.env;
  for (std::size_t e = 0; e < episodes.size(); ++e) {
    const ShieldEpisode& episode = episodes[e];
    EXPECT_TRUE(episode.guarantee) << "the witness from " << x0s[e].transpose() << " is not deadline-safe in C";
    ASSERT_EQ(episode.actions.size(), static_cast<std::size_t>(deadline));
    EXPECT_EQ(episode.end_code, -1);  // a step past the deadline is an error
    env.reset(x0s[e]);
    for (int t = 0; t < deadline && !env.episode_done(); ++t) {
      EXPECT_TRUE(episode.codes[static_cast<std::size_t>(t)] == 0 || episode.codes[static_cast<std::size_t>(t)] == 1);
      *interventions += episode.codes[static_cast<std::size_t>(t)] == 1;
      *accepted += episode.codes[static_cast<std::size_t>(t)] == 0;
      env.step(episode.actions[static_cast<std::size_t>(t)]);
    }
    EXPECT_TRUE(env.summary().deadline_safe) << "shielded episode from " << x0s[e].transpose() << " failed";
  }
}

TEST(CShield, RandomControllerIsDeadlineSafeFromEveryWitnessState) {
  int interventions = 0, accepted = 0;
  check_guarantee("dcmotor", 15, env::ObservationKind::rmdp_compact, reward::RewardKind::ds, 12, &interventions,
                  &accepted);
  check_guarantee(example("double-integrator.toml"), 0, env::ObservationKind::time, reward::RewardKind::ds, 8,
                  &interventions, &accepted);
  check_guarantee(example("unicycle.toml"), 0, env::ObservationKind::rmdp, reward::RewardKind::ds_pac, 4,
                  &interventions, &accepted);
  ::testing::Test::RecordProperty("interventions", interventions);
  ::testing::Test::RecordProperty("accepted", accepted);
  // A random controller needs the shield, and is let through where it is safe.
  EXPECT_GT(interventions, 0);
  EXPECT_GT(accepted, 0);
}

// The C shield against the library's (shield/shield.h) with its searches off, from the same
// initial plans (a witness, or none: the controller's own rollout), on the same network: the same
// decisions step by step, and the same actions to the float precision of the C network.
void check_same_as_library(const std::string& task_name, int deadline, env::ObservationKind observation,
                           reward::RewardKind reward, std::uint64_t seed, int states, int* interventions,
                           int* accepted, int* passed, double* worst_action, double margin = 0.0) {
  SCOPED_TRACE(task_name);
  CompiledShield compiled(task_name, deadline, observation, reward, seed, margin);
  const env::Env& env = compiled.env;
  deadline = env.deadline();
  const std::unique_ptr<env::Policy> library_controller =
      controller::network_policy(std::make_shared<const controller::Network>(compiled.policy.network), env, "test")();
  ShieldConfig library;
  library.search = false;
  library.margin = margin;
  Rng rng(seed);
  std::vector<Vector> x0s;
  std::vector<std::vector<Vector>> plans;
  // Each state twice: with the witness as the first plan, and with none.
  for (const Start& start : draw_starts(compiled.task, conservative_task(compiled.task, margin), deadline, states, rng)) {
    if (!start.witness.empty()) {
      x0s.push_back(start.x0);
      plans.push_back(start.witness);
    }
    x0s.push_back(start.x0);
    plans.emplace_back();
  }
  const std::vector<ShieldEpisode> c = run_shield(compiled.dir, compiled.program, compiled.task, deadline, x0s, plans);
  ASSERT_EQ(c.size(), x0s.size());
  for (std::size_t e = 0; e < x0s.size(); ++e) {
    SCOPED_TRACE(fmt::format("x0 = {} with {}", fmt::join(x0s[e], ", "), plans[e].empty() ? "no plan" : "a witness"));
    const ShieldedEpisode lib =
        plans[e].empty() ? run_shielded(env, *library_controller, x0s[e], library, rng)
                         : run_shielded(env, *library_controller, x0s[e], library, rng, std::span<const Vector>(plans[e]));
    EXPECT_EQ(c[e].guarantee, lib.source != PlanSource::none);
    // The library's episode ends at a collision or failure (only without a guarantee); the C loop
    // goes on to the deadline.
    ASSERT_LE(lib.checks.size(), c[e].codes.size());
    for (std::size_t t = 0; t < lib.checks.size(); ++t) {
      const Check check = lib.checks[t];
      const int expected = check == Check::rejected ? 1 : check == Check::pass ? 2 : 0;
      ASSERT_NE(check, Check::search);
      ASSERT_EQ(c[e].codes[t], expected) << "step " << t << ": the library's check was " << to_string(check);
      const Vector& u = lib.trajectory.actions[t];
      for (Eigen::Index i = 0; i < u.size(); ++i) {
        ASSERT_NEAR(c[e].actions[t][i], u[i], 1e-4 * (1.0 + std::abs(u[i]))) << "step " << t;
        *worst_action = std::max(*worst_action, std::abs(c[e].actions[t][i] - u[i]) / (1.0 + std::abs(u[i])));
      }
      *interventions += expected == 1;
      *accepted += expected == 0;
      *passed += expected == 2;
    }
  }
}

TEST(CShield, TakesTheLibrarysDecisionsWithTheSearchOff) {
  int interventions = 0, accepted = 0, passed = 0;
  double worst = 0.0;
  check_same_as_library("dcmotor", 15, env::ObservationKind::rmdp_compact, reward::RewardKind::ds, 3, 10,
                        &interventions, &accepted, &passed, &worst);
  check_same_as_library("attitude", 15, env::ObservationKind::plain, reward::RewardKind::ds, 4, 3, &interventions,
                        &accepted, &passed, &worst);
  check_same_as_library(example("double-integrator.toml"), 0, env::ObservationKind::time, reward::RewardKind::pbrs, 5,
                        6, &interventions, &accepted, &passed, &worst);
  check_same_as_library(example("unicycle.toml"), 0, env::ObservationKind::rmdp, reward::RewardKind::ds_pac, 6, 3,
                        &interventions, &accepted, &passed, &worst);
  check_same_as_library(example("pendulum-swing.toml"), 0, env::ObservationKind::rmdp_compact, reward::RewardKind::ds,
                        7, 3, &interventions, &accepted, &passed, &worst);
  // With a margin both judge with the conservative task (the witnesses are searched on it).
  check_same_as_library("dcmotor", 15, env::ObservationKind::rmdp_compact, reward::RewardKind::ds, 8, 8,
                        &interventions, &accepted, &passed, &worst, 0.05);
  check_same_as_library(example("two-mass-spring.toml"), 0, env::ObservationKind::time, reward::RewardKind::ds, 9, 4,
                        &interventions, &accepted, &passed, &worst, 0.02);
  ::testing::Test::RecordProperty("interventions", interventions);
  ::testing::Test::RecordProperty("accepted", accepted);
  ::testing::Test::RecordProperty("passed", passed);
  ::testing::Test::RecordProperty("worst_relative_action_difference", fmt::format("{:.3g}", worst));
  EXPECT_GT(interventions, 0);
  EXPECT_GT(accepted, 0);
  EXPECT_GT(passed, 0);
}

TEST(CShield, CompilesForEveryObservationAndRewardItTakes) {
  using env::ObservationKind;
  using reward::RewardKind;
  TempDir dir;
  int compiled = 0;
  for (const std::string& name : {std::string("dcmotor"), std::string("pendulum")}) {
    const task::Task task = task::builtin_task(name);
    for (ObservationKind observation :
         {ObservationKind::plain, ObservationKind::time, ObservationKind::rmdp, ObservationKind::rmdp_compact}) {
      for (RewardKind reward : {RewardKind::ds, RewardKind::ds_pac, RewardKind::pbrs, RewardKind::episodic,
                                RewardKind::distance, RewardKind::native}) {
        if (reward == RewardKind::native && name != "pendulum") continue;
        const bool history = reward == RewardKind::ds || reward == RewardKind::ds_pac ||
                             reward == RewardKind::pbrs || reward == RewardKind::episodic;
        const controller::ExportedPolicy policy = random_policy(task, observation, reward, 2);
        if (observation == ObservationKind::rmdp && !history) {
          EXPECT_THROW(to_c_shield(policy, task, "sh"), InvalidArgument);
          continue;
        }
        for (bool clip : {true, false}) {
          if (!clip && !(observation == ObservationKind::rmdp_compact && reward == RewardKind::ds)) continue;
          SCOPED_TRACE(fmt::format("{} {} {} clip {}", name, env::to_string(observation), reward::to_string(reward), clip));
          CShieldOptions options;
          options.clip_actions = clip;
          write_c(to_c_shield(policy, task, "sh", options), dir.path().string());
          const std::string log = dir.file("cc.log");
          // Compiling alone (-O0 is quicker; the warnings that need -O2 are checked by the others).
          std::string compiler = kCompiler;
          compiler.replace(compiler.find("-O2"), 3, "-O0");
          ASSERT_EQ(run(compiler + " -c '" + dir.file("sh.c") + "' -o '" + dir.file("sh.o") + "'", log), 0)
              << read_text(log);
          ++compiled;
          // Nothing allocates: the only calls out are libm's.
          ASSERT_EQ(run("nm -u '" + dir.file("sh.o") + "'", dir.file("nm.txt")), 0);
          std::istringstream symbols(read_text(dir.file("nm.txt")));
          for (std::string kind, symbol; symbols >> kind >> symbol;) {
            EXPECT_TRUE(symbol == "tanhf" || symbol == "expf" || symbol == "cosf" || symbol == "sinf" ||
                        symbol == "sqrt" || symbol == "sin" || symbol == "cos" || symbol == "fmod")
                << symbol;
          }
        }
      }
    }
  }
  // dcmotor: 4 x 5 pairs, rmdp with distance refused; pendulum: 4 x 6, rmdp with distance and
  // native refused; once more each without clipping.
  EXPECT_EQ(compiled, (4 * 5 - 1) + (4 * 6 - 2) + 2);
}

TEST(CShield, RefusesWhatItCannotWriteInOneLine) {
  const task::Task pendulum = task::builtin_task("pendulum");
  const controller::ExportedPolicy rmdp_native =
      random_policy(pendulum, env::ObservationKind::rmdp, reward::RewardKind::native, 1);
  try {
    to_c_shield(rmdp_native, pendulum, "sh");
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("reward 'native'"), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
  }
  const controller::ExportedPolicy plain = random_policy(pendulum, env::ObservationKind::plain, reward::RewardKind::ds, 1);
  EXPECT_THROW(to_c_shield(plain, pendulum, "2sh"), InvalidArgument);
  EXPECT_THROW(to_c_shield(plain, task::builtin_task("dcmotor"), "sh"), InvalidArgument);
}

}  // namespace
}  // namespace dsrl::shield
