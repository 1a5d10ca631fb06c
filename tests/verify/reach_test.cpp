// The unreachability certificate: a known answer on the integrator, soundness against random
// action sequences on the attitude plant, the expression reader, and errors.

#include "dsrl/verify/reachability/reach.h"

#include <gtest/gtest.h>

#include <limits>

#include "dsrl/core/error.h"

#include "dsrl/task/registry.h"
#include "verify/affine_internal.h"
#include "verify/expression_internal.h"

namespace dsrl::verify {
namespace {

// x_{k+1} = x_k + u_k, |u| <= 1, target |x| <= 0.5: reachable by step T iff |x0| <= T + 0.5.
task::Task integrator(bool continuous) {
  task::TaskDefinition d;
  d.name = "integrator";
  d.plant = continuous ? std::unique_ptr<plant::Plant>(std::make_unique<plant::ExpressionOdePlant>(
                             std::vector<std::string>{"u1"}, 1, 1.0, 3))
                       : std::make_unique<plant::LinearPlant>(Matrix::Ones(1, 1), Matrix::Ones(1, 1),
                                                              1.0, plant::LinearPlant::Time::discrete);
  d.actions = task::ActionSpace::box(make_vector({-1}), make_vector({1}));
  d.initial.emplace(make_vector({0}), make_vector({10}), "initial");
  d.target.emplace(Ball(make_vector({0}), 0.5, "target"));
  d.deadline = 3;
  return task::Task(std::move(d));
}

TEST(Unreachable, KnownAnswerOnTheIntegrator) {
  for (bool continuous : {false, true}) {
    const task::Task task = integrator(continuous);
    for (double x0 : {0.0, 1.0, 3.0, 3.45, 3.55, 4.0, 7.0}) {
      const UnreachableResult r = certify_unreachable(task, 3, make_vector({x0}));
      EXPECT_EQ(r.unreachable, x0 > 3.5) << "x0 = " << x0 << (continuous ? " (ode)" : "");
    }
  }
}

TEST(Unreachable, NeverCertifiesAStateThatRandomActionsReach) {
  const task::Task task = task::builtin_task("attitude-reach");
  const int T = 15;
  Rng rng(5);
  int certified = 0;
  for (int trial = 0; trial < 40; ++trial) {
    Vector s0(6);
    task.initial().sample(rng, s0);
    if (trial % 4 == 0) s0 *= 0.35;  // near the target: reachable
    const bool unreachable = certify_unreachable(task, T, s0, ReachBudget{200, 400}).unreachable;
    certified += unreachable;
    // Search for a reaching action sequence: random, bang-bang and zero actions.
    bool reached = false;
    Vector x(6), next(6), u(3);
    for (int k = 0; k < 300 && !reached; ++k) {
      x = s0;
      for (int t = 0; t < T; ++t) {
        for (int j = 0; j < 3; ++j)
          u[j] = k == 0 ? 0.0 : (k % 2 ? rng.uniform(-2, 2) : (rng.uniform() < 0.5 ? -2.0 : 2.0));
        if (task.plant().step(x, u, next) != plant::StepStatus::ok || !task.within_limits(next)) break;
        if (task.target().contains(next)) {
          reached = true;
          break;
        }
        x.swap(next);
      }
    }
    if (reached) {
      EXPECT_FALSE(unreachable) << s0.transpose();
    }
  }
  EXPECT_LT(certified, 40);
}

TEST(Expressions, ReadAsMuparserDoes) {
  const std::vector<std::string> texts = {"-x1^2", "2^3^2*x2", "x1^2^2", "x1 - -x2", "2*-x1",
                                          "0.25*(u1 + x1*x2)", "sin(x1)^2 + cos(x2)", "x1/x2/2",
                                          "exp(-x1^2) + sqrt(abs(x2)) + tanh(u1) + _pi"};
  const DoubleOps ops;
  std::vector<double> registers;
  for (const std::string& text : texts) {
    const plant::ExpressionOdePlant plant({text, "0"}, 1, 0.1, 1);
    const Expression e = parse_expression(text, 2, 1);
    Rng rng(2);
    for (int k = 0; k < 20; ++k) {
      const Vector x = make_vector({rng.uniform(0.5, 2), rng.uniform(0.5, 2)});
      const Vector u = make_vector({rng.uniform(-1, 1)});
      Vector f(2);
      plant.rhs(x, u, f);
      EXPECT_NEAR(e.evaluate(x.data(), u.data(), registers, ops), f[0], 1e-12 * (1 + std::abs(f[0])))
          << text;
    }
  }
  EXPECT_THROW(parse_expression("x1^0.5", 2, 1), InvalidArgument);
  EXPECT_THROW(parse_expression("x3", 2, 1), InvalidArgument);
  EXPECT_THROW(parse_expression("atan(x1)", 2, 1), InvalidArgument);
  EXPECT_THROW(parse_expression("(x1", 2, 1), InvalidArgument);
}

TEST(Affine, ProductsAndFunctionsContainEveryValue) {
  Rng rng(4);
  const AffineOps ops;
  for (int trial = 0; trial < 200; ++trial) {
    const Affine a{rng.uniform(-1, 2), make_vector({rng.normal(), rng.normal()}), 0.1 * rng.uniform()};
    const Affine b{rng.uniform(1.5, 3), make_vector({0.3 * rng.normal(), 0.2 * rng.normal()}), 0.0};
    const Affine prod = ops.mul(a, b), quot = ops.div(a, b), cube = ops.power(a, 3),
                 s = ops.function(OpCode::sin, a), e = ops.function(OpCode::exp, a);
    for (int k = 0; k < 100; ++k) {
      const Vector eps = make_vector({rng.uniform(-1, 1), rng.uniform(-1, 1)});
      const double ha = rng.uniform(-1, 1);
      const double va = a.c + a.g.dot(eps) + a.r * ha;
      const double vb = b.c + b.g.dot(eps);
      auto contains = [&](const Affine& f, double v) {
        // Forms list the symbols they depend on; the others have coefficient 0.
        double base = f.c;
        for (Eigen::Index i = 0; i < f.g.size(); ++i) base += f.g[i] * eps[i];
        return v >= base - f.r - 1e-12 && v <= base + f.r + 1e-12;
      };
      EXPECT_TRUE(contains(prod, va * vb));
      EXPECT_TRUE(contains(quot, va / vb));
      EXPECT_TRUE(contains(cube, va * va * va));
      EXPECT_TRUE(contains(s, std::sin(va)));
      EXPECT_TRUE(contains(e, std::exp(va)));
    }
  }
  EXPECT_THROW(ops.div(Affine{0.0, make_vector({1.0}), 0.0}, Affine{0.0, make_vector({1.0}), 0.0}),
               DomainError);
}

// x_{k+1} = x_k + u, y_{k+1} = y_k + u (one input for both), from 0: x = y at every step, so a
// target that needs x >= 0.5 with y <= 0.1 is never reached; neither is x >= 5 with |u| <= 1 for
// T = 2. The tube's hull overlaps the first member, so it is split, towards a target that has no
// centre (each member is an unbounded box).
TEST(Unreachable, SplitsTowardsAnUnboundedUnionTarget) {
  for (bool continuous : {false, true}) {
    task::TaskDefinition d;
    d.name = "diagonal";
    d.plant = continuous ? std::unique_ptr<plant::Plant>(std::make_unique<plant::ExpressionOdePlant>(
                               std::vector<std::string>{"u1", "u1"}, 1, 1.0, 2))
                         : std::make_unique<plant::LinearPlant>(Matrix::Identity(2, 2), Matrix::Ones(2, 1),
                                                                1.0, plant::LinearPlant::Time::discrete);
    d.actions = task::ActionSpace::box(make_vector({-1}), make_vector({1}));
    d.initial.emplace(make_vector({0, 0}), make_vector({0, 0}), "initial");
    const double inf = std::numeric_limits<double>::infinity();
    d.target = Region::union_of({Box::with_infinite_bounds(make_vector({0.5, -inf}), make_vector({1, 0.1})),
                                 Box::with_infinite_bounds(make_vector({5, -inf}), make_vector({inf, inf}))});
    d.deadline = 2;
    const task::Task task(std::move(d));
    const UnreachableResult r = certify_unreachable(task, 2, make_vector({0, 0}));
    EXPECT_TRUE(r.unreachable) << (continuous ? "ode" : "linear");
    EXPECT_GT(r.pieces, 1) << (continuous ? "ode" : "linear");
  }
}

TEST(Unreachable, RejectsWhatItCannotBound) {
  EXPECT_THROW(certify_unreachable(task::builtin_task("pendulum"), 10, make_vector({0, 0})),
               InvalidArgument);
  EXPECT_THROW(certify_unreachable(task::builtin_task("dcmotor-discrete"), 10, make_vector({0, 0, 0})),
               InvalidArgument);
  EXPECT_THROW(certify_unreachable(integrator(false), 0, make_vector({1})), InvalidArgument);
  EXPECT_THROW(certify_unreachable(integrator(false), 3, make_vector({1, 2})), InvalidArgument);
  UnreachableConfig config;
  config.points = 0;
  EXPECT_THROW(unreachable_bound(integrator(false), config), InvalidArgument);
}

TEST(Unreachable, BoundOnTheStatesOfOptimal) {
  UnreachableConfig config;
  config.deadline = 3;
  config.points = 200;
  config.seed = 2;
  const UnreachableBound b = unreachable_bound(integrator(false), config);
  // P* = 0.35 on [0, 10] at T = 3; the bound is exact here up to sampling.
  EXPECT_NEAR(b.p_star_hi, 0.35, 0.11);
  EXPECT_GE(b.p_star_hi_ci, b.p_star_hi);
  config.threads = 2;
  EXPECT_EQ(unreachable_bound(integrator(false), config).certified_unreachable, b.certified_unreachable);
}

TEST(Unreachable, TightensTheUpperBoundOfOptimalOnAnOde) {
  // The ODE integrator: optimal's own prune is for linear plants, so its upper bound is 1; the
  // tube certifies exactly the states with x0 > 3.5 (up to its margin), as the closed form says.
  const task::Task task = integrator(true);
  eval::OptimalConfig config;
  config.deadline = 3;
  config.points = 200;
  config.seed = 2;
  eval::OptimalResult r = eval::optimal_bracket(task, config);
  ASSERT_EQ(r.certified_unreachable, 0);
  const int witnesses = r.witnesses;
  const double lo = r.p_star_lo;
  const int added = tighten_upper_bound(task, r);
  EXPECT_EQ(added, r.certified_unreachable);
  EXPECT_EQ(r.witnesses, witnesses);
  EXPECT_EQ(r.p_star_lo, lo);
  int beyond = 0;
  for (const eval::PointResult& p : r.per_point) {
    const double x0 = p.initial_state[0];
    beyond += x0 > 3.5;
    if (p.status == eval::PointStatus::unreachable) {
      EXPECT_GT(x0, 3.5);
    }
    if (x0 > 3.55) {
      EXPECT_EQ(p.status, eval::PointStatus::unreachable) << x0;
    }
  }
  EXPECT_NEAR(added, beyond, 3);
  EXPECT_DOUBLE_EQ(r.p_star_hi, 1.0 - added / 200.0);
  EXPECT_GE(r.ci95.hi, r.p_star_hi);
  EXPECT_LT(r.p_star_hi, 0.5);
  EXPECT_NE(r.method.find("tube"), std::string::npos);

  eval::OptimalResult empty;
  EXPECT_THROW(tighten_upper_bound(task, empty), InvalidArgument);
  EXPECT_THROW(tighten_upper_bound(task, r, ReachBudget{}, 0), InvalidArgument);
}

}  // namespace
}  // namespace dsrl::verify
