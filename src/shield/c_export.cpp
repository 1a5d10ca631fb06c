// The C99 shield (c_export.h). The generated code follows docs/SHIELD_C.md: the same model as
// env::Env (clipping, the plant step, failure before collision, reach judged on s_1..s_T), and the
// shield's step rule without its search.

#include "dsrl/shield/c_export.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cmath>
#include <numbers>
#include <span>

#include "dsrl/core/error.h"
#include "dsrl/env/env.h"
#include "dsrl/plant/expression_c.h"
#include "dsrl/plant/plant.h"
#include "dsrl/reward/reward.h"

namespace dsrl::shield {

namespace {

// A double literal that reads back as the same double; infinities as HUGE_VAL (<math.h>).
std::string lit(double x) {
  if (std::isinf(x)) return x > 0 ? "HUGE_VAL" : "(-HUGE_VAL)";
  std::string text = fmt::format("{:.17g}", x);
  if (text.find_first_of(".e") == std::string::npos) text += ".0";
  return text;
}

std::string array(const Vector& v) {
  std::vector<std::string> items;
  for (Eigen::Index i = 0; i < v.size(); ++i) items.push_back(lit(v[i]));
  return fmt::format("{{{}}}", fmt::join(items, ", "));
}

std::string matrix(const Matrix& a) {
  std::string rows;
  for (Eigen::Index r = 0; r < a.rows(); ++r) rows += fmt::format("  {},\n", array(Vector(a.row(r).transpose())));
  return fmt::format("{{\n{}}}", rows);
}

// The set tests over double states, one static function per set: NAME_ID_contains and, for the
// target, NAME_ID_distance (the d(s) of the rewards, core/sets.h's Region::distance per member).
class SetWriter {
 public:
  SetWriter(std::string& out, std::string name, int n) : s_(out), name_(std::move(name)), n_(n) {}

  // Writes the membership test of `region` (its members first for a union); returns its name.
  std::string contains(const Region& region, const std::string& id) {
    const std::string f = fmt::format("{}_{}", name_, id);
    const std::span<const Region> members = region.members();
    if (region.is_union()) {
      std::vector<std::string> tests;
      for (std::size_t k = 0; k < members.size(); ++k) {
        tests.push_back(contains(members[k], fmt::format("{}_{}", id, k)) + "(x)");
      }
      s_ += fmt::format("static int {}_contains(const double x[{}]) {{\n  return {};\n}}\n", f, n_,
                        fmt::join(tests, " || "));
      return f + "_contains";
    }
    std::string body;
    switch (region.kind()) {
      case Region::Kind::ball: {
        const Ball& b = region.ball();
        body = fmt::format("  static const double c[{}] = {};\n  return {}(x, c) <= {};\n", n_, array(b.center()),
                           squared_distance(), lit(b.radius() * b.radius()));
        break;
      }
      case Region::Kind::box:
        body = fmt::format(
            "  static const double low[{0}] = {1};\n  static const double high[{0}] = {2};\n  int i;\n"
            "  for (i = 0; i < {0}; ++i) {{\n    if (!(x[i] >= low[i] && x[i] <= high[i])) return 0;\n  }}\n"
            "  return 1;\n",
            n_, array(region.box().low()), array(region.box().high()));
        break;
      case Region::Kind::half_space:
        s_ += fmt::format(
            "static double {0}_dot(const double x[{1}]) {{\n  static const double a[{1}] = {2};\n"
            "  double sum = 0.0;\n  int i;\n  for (i = 0; i < {1}; ++i) sum += a[i] * x[i];\n  return sum;\n}}\n",
            f, n_, array(region.half_space().a()));
        body = fmt::format("  return {}_dot(x) <= {};\n", f, lit(region.half_space().b()));
        break;
      case Region::Kind::coordinate_ball: {
        const CoordinateBall& b = region.coordinate_ball();
        s_ += fmt::format(
            "static double {0}_offset(const double x[{1}]) {{\n  static const int dims[{2}] = {{{3}}};\n"
            "  static const double c[{2}] = {4};\n  double sum = 0.0;\n  int i;\n"
            "  for (i = 0; i < {2}; ++i) {{\n    const double d = x[dims[i]] - c[i];\n    sum += d * d;\n  }}\n"
            "  return sum;\n}}\n",
            f, n_, b.dims().size(), fmt::join(b.dims(), ", "), array(b.center()));
        body = fmt::format("  return {}_offset(x) <= {};\n", f, lit(b.radius() * b.radius()));
        break;
      }
      case Region::Kind::polytope: {
        const Polytope& p = region.polytope();
        s_ += fmt::format(
            "static const double {0}_A[{1}][{2}] = {3};\nstatic const double {0}_b[{1}] = {4};\n"
            "static double {0}_row(const double x[{2}], int r) {{\n  double sum = 0.0;\n  int i;\n"
            "  for (i = 0; i < {2}; ++i) sum += {0}_A[r][i] * x[i];\n  return sum;\n}}\n",
            f, p.A().rows(), n_, matrix(p.A()), array(p.b()));
        body = fmt::format("  int r;\n  for (r = 0; r < {1}; ++r) {{\n    if (!({0}_row(x, r) <= {0}_b[r])) return 0;\n"
                           "  }}\n  return 1;\n",
                           f, p.A().rows());
        break;
      }
      case Region::Kind::expression:
        s_ += plant::expression_to_c(region.expression().text(), n_, 0, f + "_g",
                                     fmt::format("C shield export: {} set '{}'", id, region.expression().text()));
        body = fmt::format("  return {}_g(x) <= 0.0; /* false where g is not a number */\n", f);
        break;
      case Region::Kind::set_union: DSRL_ASSERT(false);
    }
    s_ += fmt::format("static int {}_contains(const double x[{}]) {{\n{}}}\n", f, n_, body);
    return f + "_contains";
  }

  // Writes Region::distance of `region` (written by contains() under the same id); returns its
  // name.
  std::string distance(const Region& region, const std::string& id) {
    const std::string f = fmt::format("{}_{}", name_, id);
    std::string body;
    switch (region.kind()) {
      case Region::Kind::set_union: {
        const std::span<const Region> members = region.members();
        body = "  double nearest = HUGE_VAL;\n";
        for (std::size_t k = 0; k < members.size(); ++k) {
          const std::string d = distance(members[k], fmt::format("{}_{}", id, k));
          // std::min(nearest, d): d < nearest ? d : nearest.
          body += fmt::format("  {{\n    const double d = {}(x);\n    if (d < nearest) nearest = d;\n  }}\n", d);
        }
        body += "  return nearest;\n";
        break;
      }
      case Region::Kind::ball: {
        const Ball& b = region.ball();
        body = fmt::format("  static const double c[{}] = {};\n  const double d = sqrt({}(x, c)) - {};\n"
                           "  return 0.0 < d ? d : 0.0;\n",
                           n_, array(b.center()), squared_distance(), lit(b.radius()));
        break;
      }
      case Region::Kind::box:
        // std::max({low - x, 0, x - high}): the first of the largest.
        body = fmt::format(
            "  static const double low[{0}] = {1};\n  static const double high[{0}] = {2};\n"
            "  double sum = 0.0;\n  int i;\n"
            "  for (i = 0; i < {0}; ++i) {{\n    double excess = low[i] - x[i];\n"
            "    if (excess < 0.0) excess = 0.0;\n    if (excess < x[i] - high[i]) excess = x[i] - high[i];\n"
            "    sum += excess * excess;\n  }}\n  return sqrt(sum);\n",
            n_, array(region.box().low()), array(region.box().high()));
        break;
      case Region::Kind::half_space:
        body = fmt::format("  const double d = ({}_dot(x) - {}) / {};\n  return 0.0 < d ? d : 0.0;\n", f,
                           lit(region.half_space().b()), lit(region.half_space().a().norm()));
        break;
      case Region::Kind::coordinate_ball:
        body = fmt::format("  const double d = sqrt({}_offset(x)) - {};\n  return 0.0 < d ? d : 0.0;\n", f,
                           lit(region.coordinate_ball().radius()));
        break;
      case Region::Kind::polytope: {
        const Polytope& p = region.polytope();
        body = fmt::format(
            "  static const double norms[{1}] = {2};\n  double largest = -HUGE_VAL;\n  int r;\n"
            "  for (r = 0; r < {1}; ++r) {{\n    const double e = ({0}_row(x, r) - {0}_b[r]) / norms[r];\n"
            "    if (largest < e) largest = e;\n  }}\n  return 0.0 < largest ? largest : 0.0;\n",
            f, p.A().rows(), array(Vector(p.A().rowwise().norm())));
        break;
      }
      case Region::Kind::expression:
        body = fmt::format("  const double g = {}_g(x);\n  if (isnan(g)) return HUGE_VAL;\n  return 0.0 < g ? g : 0.0;\n", f);
        break;
    }
    s_ += fmt::format("static double {}_distance(const double x[{}]) {{\n{}}}\n", f, n_, body);
    return f + "_distance";
  }

 // ||x - c||^2 summed in order (the helper is written at its first use); returns its name.
  std::string squared_distance() {
    const std::string f = name_ + "_squared_distance";
    if (!squared_distance_written_) {
      s_ += fmt::format(
          "static double {0}(const double x[{1}], const double c[{1}]) {{\n  double sum = 0.0;\n  int i;\n"
          "  for (i = 0; i < {1}; ++i) {{\n    const double e = x[i] - c[i];\n    sum += e * e;\n  }}\n"
          "  return sum;\n}}\n",
          f, n_);
      squared_distance_written_ = true;
    }
    return f;
  }

 private:
  std::string& s_;
  std::string name_;
  int n_;
  bool squared_distance_written_ = false;
};

// NAME_plant_step: one control period of the task's plant, as plant::Plant::step computes it.
std::string plant_source(const plant::Plant& p, const std::string& P) {
  const int n = p.state_dim(), m = p.action_dim();
  std::string s = fmt::format(
      "static int {0}_finite(const double x[{1}]) {{\n  int i;\n"
      "  for (i = 0; i < {1}; ++i) {{\n    if (!isfinite(x[i])) return 0;\n  }}\n  return 1;\n}}\n\n",
      P, n);
  if (const auto* linear = dynamic_cast<const plant::LinearPlant*>(&p)) {
    s += fmt::format(
        "/* x' = Ad x + Bd u: the exact zero-order-hold discretisation dsrl uses. */\n"
        "static const double {0}_Ad[{1}][{1}] = {3};\nstatic const double {0}_Bd[{1}][{2}] = {4};\n"
        "int {0}_plant_step(const double x[{1}], const double u[{2}], double x_next[{1}]) {{\n  int i, j;\n"
        "  for (i = 0; i < {1}; ++i) {{\n    double ax = 0.0, bu = 0.0;\n"
        "    for (j = 0; j < {1}; ++j) ax += {0}_Ad[i][j] * x[j];\n"
        "    for (j = 0; j < {2}; ++j) bu += {0}_Bd[i][j] * u[j];\n    x_next[i] = ax + bu;\n  }}\n"
        "  return {0}_finite(x_next);\n}}\n",
        P, n, m, matrix(linear->Ad()), matrix(linear->Bd()));
    return s;
  }
  if (const auto* ode = dynamic_cast<const plant::OdePlant*>(&p)) {
    std::vector<std::string> rhs;
    if (const auto* e = dynamic_cast<const plant::ExpressionOdePlant*>(ode)) {
      rhs = e->expressions();
    } else if (dynamic_cast<const plant::AttitudePlant*>(ode) != nullptr) {
      rhs = plant::AttitudePlant::rhs_expressions();
    } else {
      throw InvalidArgument(fmt::format("C shield export: the '{}' plant has no C form here (linear, expression "
                                        "ODEs, the attitude task and the pendulum have)", p.kind()));
    }
    std::string calls;
    for (int i = 0; i < n; ++i) {
      s += plant::expression_to_c(rhs[static_cast<std::size_t>(i)], n, m, fmt::format("{}_f{}", P, i),
                                  fmt::format("C shield export: plant.rhs[{}]", i + 1));
      calls += fmt::format("  xdot[{0}] = {1}_f{0}(x, u);\n", i, P);
    }
    const double h = p.dt() / ode->substeps();
    s += fmt::format(
        "static void {0}_rhs(const double x[{1}], const double u[{2}], double xdot[{1}]) {{\n{3}}}\n\n"
        "/* Classic RK4 in {4} sub-steps of {5} s, stopping at the first value that is not finite. */\n"
        "int {0}_plant_step(const double x[{1}], const double u[{2}], double x_next[{1}]) {{\n"
        "  double k1[{1}], k2[{1}], k3[{1}], k4[{1}], probe[{1}];\n  int s, i;\n"
        "  for (i = 0; i < {1}; ++i) x_next[i] = x[i];\n"
        "  for (s = 0; s < {4}; ++s) {{\n"
        "    {0}_rhs(x_next, u, k1);\n"
        "    for (i = 0; i < {1}; ++i) probe[i] = x_next[i] + {6} * k1[i];\n"
        "    {0}_rhs(probe, u, k2);\n"
        "    for (i = 0; i < {1}; ++i) probe[i] = x_next[i] + {6} * k2[i];\n"
        "    {0}_rhs(probe, u, k3);\n"
        "    for (i = 0; i < {1}; ++i) probe[i] = x_next[i] + {5} * k3[i];\n"
        "    {0}_rhs(probe, u, k4);\n"
        "    for (i = 0; i < {1}; ++i) x_next[i] += {7} * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);\n"
        "    if (!{0}_finite(x_next)) return 0;\n  }}\n  return 1;\n}}\n",
        P, n, m, calls, ode->substeps(), lit(h), lit(0.5 * h), lit(h / 6.0));
    return s;
  }
  if (dynamic_cast<const plant::PendulumPlant*>(&p) != nullptr) {
    using plant::PendulumPlant;
    constexpr double pi = std::numbers::pi;
    s += fmt::format(
        "/* Gymnasium's Pendulum-v1 (semi-implicit Euler, speed clipped), the angle kept in [-pi, pi). */\n"
        "static double {0}_wrap(double angle) {{\n"
        "  double shifted = fmod(angle + {1}, {2});\n  if (shifted < 0) shifted += {2};\n  return shifted - {1};\n}}\n"
        "int {0}_plant_step(const double x[2], const double u[1], double x_next[2]) {{\n"
        "  const double torque = u[0] < {3} ? {3} : ({4} < u[0] ? {4} : u[0]);\n"
        "  const double speed = x[1] + ({5} * sin(x[0]) + {6} * torque) * {7};\n"
        "  const double clipped = speed < {8} ? {8} : ({9} < speed ? {9} : speed);\n"
        "  x_next[0] = {0}_wrap(x[0] + clipped * {7});\n  x_next[1] = clipped;\n"
        "  return {0}_finite(x_next);\n}}\n",
        P, lit(pi), lit(2.0 * pi), lit(-PendulumPlant::kMaxTorque), lit(PendulumPlant::kMaxTorque),
        lit(3.0 * PendulumPlant::kGravity / (2.0 * 1.0)), lit(3.0 / (1.0 * 1.0 * 1.0)), lit(p.dt()),
        lit(-PendulumPlant::kMaxSpeed), lit(PendulumPlant::kMaxSpeed));
    return s;
  }
  throw InvalidArgument(fmt::format("C shield export: the '{}' plant has no C form here (linear, expression ODEs, "
                                    "the attitude task and the pendulum have)", p.kind()));
}

}  // namespace

controller::CExport to_c_shield(const controller::ExportedPolicy& policy, const task::Task& task,
                                std::string_view name_view, const CShieldOptions& options) {
  require(controller::is_c_identifier(name_view), "C shield export: '{}' is not a C identifier", name_view);
  const controller::PolicyMetadata& meta = policy.metadata;
  require(task.name() == meta.task && task.state_dim() == meta.state_dim(),
          "C shield export: the policy was made for task '{}' with {} states, not '{}' with {}", meta.task,
          meta.state_dim(), task.name(), task.state_dim());
  require(!task.actions().is_discrete(), "C shield export: task '{}' has discrete actions", task.name());
  require(std::isfinite(options.margin) && options.margin >= 0.0,
          "C shield export: the margin must be >= 0 and finite (got {})", options.margin);
  const std::string P(name_view);
  const env::ObservationKind kind = env::parse_observation_kind(meta.observation);
  const reward::RewardKind rew = reward::parse_reward_kind(meta.reward);
  const bool ds = rew == reward::RewardKind::ds || rew == reward::RewardKind::ds_pac;
  const bool rmdp = kind == env::ObservationKind::rmdp;
  const bool compact = kind == env::ObservationKind::rmdp_compact;
  require(!rmdp || ds || rew == reward::RewardKind::pbrs || rew == reward::RewardKind::episodic,
          "C shield export: rmdp observations carry the history of reward '{}', which the C code does not "
          "compute (ported: ds, ds-pac, pbrs, episodic; or use plain, time or rmdp-compact observations)",
          meta.reward);
  // d(s) enters the observation through the balance (ds, ds-pac) or the history (pbrs).
  const bool needs_distance = ((rmdp || compact) && ds) || (rmdp && rew == reward::RewardKind::pbrs);
  const int n = task.state_dim(), m = task.actions().dim(), T = meta.deadline;
  require(policy.network.output_size() == m, "C shield export: the network gives {} actions, the task takes {}",
          policy.network.output_size(), m);

  controller::CExport code = controller::to_c(policy.network, P);
  // The network's header says what it is and which libm functions it calls; the shield adds to both.
  const std::size_t about = code.header.find("a feed-forward controller generated by dsrl.");
  DSRL_ASSERT(about != std::string::npos);
  code.header.replace(about, std::string("a feed-forward controller generated by dsrl.").size(),
                      "a feed-forward controller and its deadline-safe shield, generated by dsrl.");
  const std::string only = "no global state written, only ", from = " from libm. */";
  const std::size_t first = code.header.find(only), last = code.header.find(from);
  DSRL_ASSERT(first != std::string::npos && last != std::string::npos && first < last);
  const std::string functions = code.header.substr(first + only.size(), last - first - only.size());
  code.header.replace(first, last + from.size() - first,
                      fmt::format("no global state written; from libm the network calls only {},\n"
                                  " * the model <math.h>'s double functions. */",
                                  functions));
  const std::string bottom = "\n#ifdef __cplusplus\n}";
  const std::size_t cut = code.header.rfind(bottom);
  DSRL_ASSERT(cut != std::string::npos);
  std::string header = code.header.substr(0, cut);
  const std::string header_end = code.header.substr(cut);
  header += fmt::format(
      R"(
/* The deadline-safe shield for task '{1}' ({2} observations, reward {3}), generated by dsrl
 * (docs/SHIELD_C.md). The model is the task's plant under dsrl's semantics: actions {4}, the
 * plant stepped for one period, a state not finite or outside the limits is a failure, a state in
 * an unsafe set a collision, and the target must be reached at some step 1..T. Double for the
 * model, float for the network. Nothing is allocated; the shield struct holds every buffer.{9} */
#define {0}_STATE_DIM {5}
#define {0}_DEADLINE {6}
#define {0}_DT {7}

/* 1 if x_next is finite (dsrl's StepStatus::ok), 0 if the integration diverged. */
int {0}_plant_step(const double x[{0}_STATE_DIM], const double u[{0}_ACT_DIM], double x_next[{0}_STATE_DIM]);
int {0}_in_target(const double x[{0}_STATE_DIM]);
int {0}_in_unsafe(const double x[{0}_STATE_DIM]);
/* 1 if x is finite and inside the state limit (if the task has one). */
int {0}_within_limits(const double x[{0}_STATE_DIM]);

/* What the controller's observation keeps besides the state (env::Env's episode). */
typedef struct {{
  int t;                    /* steps taken */
  int reached;              /* 1 once some x_k, 1 <= k <= t, was in the target */
  double balance;           /* shaping rewards paid and not yet paid back */
  double previous_distance; /* d(s) of the last state */
{8}}} {0}_memory;

typedef struct {{
  double x[{0}_STATE_DIM];  /* the state at step t */
  int t;
  int started;
  int guarantee;            /* 1: plan[t..T-1] is deadline-safe from (x, t, reached) */
  int reached;              /* 1 once some x_k, 1 <= k <= t, was in the target as the shield judges it */
  {0}_memory memory;
  double plan[{0}_DEADLINE][{0}_ACT_DIM];    /* the fallback: plan[k] is the action at step k */
  double scratch[{0}_DEADLINE][{0}_ACT_DIM]; /* the controller's rollout being checked */
}} {0}_shield;

#define {0}_SHIELD_ACCEPTED 0     /* the controller's action, with a deadline-safe continuation */
#define {0}_SHIELD_INTERVENED 1   /* the fallback's action instead */
#define {0}_SHIELD_NO_GUARANTEE 2 /* no plan from the initial state: the controller passes through */
#define {0}_SHIELD_ERROR (-1)     /* step before reset or after the deadline */

/* Starts an episode at x0 with an initial plan of {0}_DEADLINE actions, row after row
 * ({0}_DEADLINE * {0}_ACT_DIM doubles: a witness, for example from dsrl's search), or NULL.
 * The plan is checked under the model; if it is not deadline-safe (or NULL), the controller's own
 * rollout from x0 is taken if it is. Returns 1 with a guarantee, 0 without (every step then
 * passes the controller through). */
int {0}_shield_reset({0}_shield* s, const double x0[{0}_STATE_DIM], const double* plan);
/* One control step at t = s->t: x is the state at step t (x0 at the first call; under the model,
 * the state the last action led to). Writes the action to apply into u and returns one of the
 * codes above. */
int {0}_shield_step({0}_shield* s, const double x[{0}_STATE_DIM], double u[{0}_ACT_DIM]);
)",
      P, task.name(), meta.observation, meta.reward, options.clip_actions ? "clipped to the box" : "applied as given",
      n, T, lit(task.dt()),
      rmdp ? fmt::format("  double history[{}_DEADLINE]; /* rewards paid before the first reach */\n", P) : "",
      options.margin > 0.0 ? fmt::format("\n * The shield judges with a margin of {}: the target shrunk, the unsafe sets grown\n"
                                         " * and the state limit shrunk by it.",
                                         lit(options.margin))
                           : "");
  code.header = header + header_end;

  std::string& s = code.source;
  s += "\n/* ---- The model ---- */\n\n";
  s += plant_source(task.plant(), P);
  s += "\n";
  SetWriter sets(s, P, n);
  const std::string target = sets.contains(task.target(), "target");
  std::vector<std::string> unsafe;
  for (std::size_t k = 0; k < task.unsafe().size(); ++k) {
    unsafe.push_back(sets.contains(task.unsafe()[k], fmt::format("unsafe{}", k)) + "(x)");
  }
  std::string distance;
  if (needs_distance && task.target().has_center()) {
    // d(s) of a ball or a bounded box: the distance to its centre.
    distance = P + "_target_center_distance";
    const std::string squared = sets.squared_distance();
    s += fmt::format("static double {0}(const double x[{1}]) {{\n  static const double c[{1}] = {2};\n"
                     "  return sqrt({3}(x, c));\n}}\n",
                     distance, n, array(task.target().center()), squared);
  } else if (needs_distance) {
    distance = sets.distance(task.target(), "target");
  }
  std::string limit;
  if (task.state_limit()) limit = sets.contains(Region(*task.state_limit()), "limit");
  s += fmt::format(
      "\nint {0}_in_target(const double x[{0}_STATE_DIM]) {{ return {1}(x); }}\n"
      "int {0}_in_unsafe(const double x[{0}_STATE_DIM]) {{\n{2}}}\n"
      "int {0}_within_limits(const double x[{0}_STATE_DIM]) {{\n  return {0}_finite(x){3};\n}}\n",
      P, target, unsafe.empty() ? "  (void)x;\n  return 0;\n" : fmt::format("  return {};\n", fmt::join(unsafe, " || ")),
      limit.empty() ? "" : fmt::format(" && {}(x)", limit));

  // The shield judges with the conservative task (the target shrunk, the unsafe sets grown, the
  // limit shrunk by the margin), on top of the environment's own failures and collisions.
  std::string judged_target = P + "_in_target", judged_admissible = "1";
  if (options.margin > 0.0) {
    const task::Task judge = conservative_task(task, options.margin);
    judged_target = sets.contains(judge.target(), "judged_target");
    std::vector<std::string> tests;
    if (judge.state_limit()) tests.push_back(sets.contains(Region(*judge.state_limit()), "judged_limit") + "(x)");
    for (std::size_t k = 0; k < judge.unsafe().size(); ++k) {
      tests.push_back("!" + sets.contains(judge.unsafe()[k], fmt::format("judged_unsafe{}", k)) + "(x)");
    }
    if (!tests.empty()) judged_admissible = fmt::format("{}", fmt::join(tests, " && "));
  }
  s += fmt::format(
      "\n/* The shield's judgement{1}. */\n"
      "static int {0}_judged_target(const double x[{0}_STATE_DIM]) {{ return {2}(x); }}\n"
      "static int {0}_judged_admissible(const double x[{0}_STATE_DIM]) {{\n  (void)x;\n  return {3};\n}}\n",
      P,
      options.margin > 0.0 ? fmt::format(" with a margin of {}: the target shrunk, the unsafe sets grown and the "
                                         "limit shrunk by it", lit(options.margin))
                           : ": the task's own sets",
      judged_target, judged_admissible);

  // The observation's memory: env::Env's reward rule where the observation reads it.
  s += "\n/* ---- The controller's observation ---- */\n\n";
  s += fmt::format(
      "static void {0}_memory_reset({0}_memory* m, const double x0[{0}_STATE_DIM]) {{\n"
      "  m->t = 0;\n  m->reached = 0;\n  m->balance = 0.0;\n  m->previous_distance = {1};\n{2}{3}}}\n\n",
      P, needs_distance ? distance + "(x0)" : "0.0",
      rmdp ? fmt::format("  {{\n    int k;\n    for (k = 0; k < {}_DEADLINE; ++k) m->history[k] = 0.0;\n  }}\n", P) : "",
      needs_distance ? "" : "  (void)x0;\n");
  const std::string rule = controller::c_reward_rule(meta, task.target().reach_threshold(), "m");
  s += fmt::format(
      "/* The transition to x at step t + 1 (collisions and failures end dsrl's episode; the shield never\n"
      " * continues from them). */\n"
      "static void {0}_memory_advance({0}_memory* m, const double x[{0}_STATE_DIM]) {{\n"
      "  const int T = {0}_DEADLINE;\n  const int t = m->t + 1;\n"
      "  const int in_target = {0}_in_target(x);\n  const int reached_before = m->reached;\n"
      "  const int first_reach = in_target && !reached_before;\n"
      "{1}  double r = 0.0;\n{2}{3}"
      "  (void)T;\n  (void)r;\n  (void)reached_before;\n"
      "  if (first_reach) m->reached = 1;\n{4}  m->t = t;\n}}\n\n",
      P, needs_distance ? fmt::format("  const double d = {}(x);\n", distance) : "", rule,
      rmdp ? "  if (!reached_before && !first_reach) m->history[t - 1] = r;\n" : "",
      needs_distance ? "  m->previous_distance = d;\n" : "");

  const double unit = 1.0 / std::abs(meta.reach_reward);
  std::string features;
  if (kind != env::ObservationKind::plain) {
    features += fmt::format("  obs[{0}_STATE_DIM] = (float)((double)({0}_DEADLINE - m->t) / {0}_DEADLINE);\n", P);
  }
  if (rmdp) {
    features += fmt::format(
        "  for (i = 0; i < {0}_DEADLINE; ++i) obs[{0}_STATE_DIM + 1 + i] = (float)(m->history[i] * {1});\n"
        "  obs[{0}_STATE_DIM + 1 + {0}_DEADLINE] = m->reached ? 1.0f : 0.0f;\n",
        P, lit(unit));
  } else if (compact) {
    features += fmt::format(
        "  obs[{0}_STATE_DIM + 1] = (float)(m->balance * {1});\n  obs[{0}_STATE_DIM + 2] = m->reached ? 1.0f : 0.0f;\n",
        P, lit(unit));
  }
  const task::ActionSpace& actions = task.actions();
  s += fmt::format(
      "static void {0}_clip(double u[{0}_ACT_DIM]) {{\n{1}}}\n\n"
      "/* The controller's action at x: the observation as dsrl builds it (the state unscaled: the\n"
      " * network holds the scaling), the network, the box. */\n"
      "static void {0}_control(const {0}_memory* m, const double x[{0}_STATE_DIM], double u[{0}_ACT_DIM]) {{\n"
      "  float obs[{0}_OBS_DIM], act[{0}_ACT_DIM];\n  int i;\n"
      "  for (i = 0; i < {0}_STATE_DIM; ++i) obs[i] = (float)x[i];\n{2}{3}"
      "  {0}_act(obs, act);\n  for (i = 0; i < {0}_ACT_DIM; ++i) u[i] = (double)act[i];\n  {0}_clip(u);\n}}\n\n",
      P,
      options.clip_actions
          ? fmt::format("  static const double low[{1}] = {2}, high[{1}] = {3};\n  int i;\n"
                        "  for (i = 0; i < {0}_ACT_DIM; ++i) {{\n    if (u[i] < low[i]) u[i] = low[i];\n"
                        "    if (high[i] < u[i]) u[i] = high[i];\n  }}\n",
                        P, m, array(actions.bounds().low()), array(actions.bounds().high()))
          : "  (void)u;\n",
      features, kind == env::ObservationKind::plain ? "  (void)m;\n" : "");

  s += "/* ---- The shield ---- */\n\n";
  s += fmt::format(
      R"(/* One step of the model from x under u (clipped): 0 on a failure or a collision. */
static int {0}_model_step(const double x[{0}_STATE_DIM], const double u[{0}_ACT_DIM], double x_next[{0}_STATE_DIM]) {{
  if (!{0}_plant_step(x, u, x_next)) return 0;
  if (!{0}_within_limits(x_next) || {0}_in_unsafe(x_next)) return 0;
  return {0}_judged_admissible(x_next);
}}

static void {0}_copy(double* to, const double* from, int count) {{
  int i;
  for (i = 0; i < count; ++i) to[i] = from[i];
}}

/* 1 if the controller acting from (x, m) for `steps` steps is deadline-safe (`reached`: the
 * target was reached before, as the shield judges it); its actions go to `actions`. */
static int {0}_rollout(const double x0[{0}_STATE_DIM], const {0}_memory* m0, int reached, int steps,
                       double (*actions)[{0}_ACT_DIM]) {{
  double x[{0}_STATE_DIM], x_next[{0}_STATE_DIM];
  {0}_memory m = *m0;
  int k;
  {0}_copy(x, x0, {0}_STATE_DIM);
  for (k = 0; k < steps; ++k) {{
    {0}_control(&m, x, actions[k]);
    if (!{0}_model_step(x, actions[k], x_next)) return 0;
    {0}_memory_advance(&m, x_next);
    if ({0}_judged_target(x_next)) reached = 1;
    {0}_copy(x, x_next, {0}_STATE_DIM);
  }}
  return reached;
}}

/* 1 if the actions `plan` applied from x for `steps` steps are deadline-safe. */
static int {0}_follow(const double x0[{0}_STATE_DIM], int reached, const double* plan, int steps) {{
  double x[{0}_STATE_DIM], x_next[{0}_STATE_DIM], u[{0}_ACT_DIM];
  int k;
  {0}_copy(x, x0, {0}_STATE_DIM);
  for (k = 0; k < steps; ++k) {{
    {0}_copy(u, plan + k * {0}_ACT_DIM, {0}_ACT_DIM);
    {0}_clip(u);
    if (!{0}_model_step(x, u, x_next)) return 0;
    if ({0}_judged_target(x_next)) reached = 1;
    {0}_copy(x, x_next, {0}_STATE_DIM);
  }}
  return reached;
}}

int {0}_shield_reset({0}_shield* s, const double x0[{0}_STATE_DIM], const double* plan) {{
  {0}_copy(s->x, x0, {0}_STATE_DIM);
  s->t = 0;
  s->started = 1;
  s->guarantee = 0;
  s->reached = 0;
  {0}_memory_reset(&s->memory, x0);
  if (plan != NULL && {0}_follow(x0, 0, plan, {0}_DEADLINE)) {{
    {0}_copy(&s->plan[0][0], plan, {0}_DEADLINE * {0}_ACT_DIM);
    s->guarantee = 1;
  }} else if ({0}_rollout(x0, &s->memory, 0, {0}_DEADLINE, s->scratch)) {{
    {0}_copy(&s->plan[0][0], &s->scratch[0][0], {0}_DEADLINE * {0}_ACT_DIM);
    s->guarantee = 1;
  }}
  return s->guarantee;
}}

int {0}_shield_step({0}_shield* s, const double x[{0}_STATE_DIM], double u[{0}_ACT_DIM]) {{
  double a[{0}_ACT_DIM], x_next[{0}_STATE_DIM];
  int left, accept = 0;
  if (!s->started || s->t >= {0}_DEADLINE) return {0}_SHIELD_ERROR;
  if (s->t > 0) {{
    {0}_memory_advance(&s->memory, x);
    if ({0}_judged_target(x)) s->reached = 1;
  }}
  {0}_copy(s->x, x, {0}_STATE_DIM);
  left = {0}_DEADLINE - s->t;
  {0}_control(&s->memory, s->x, a);
  if (!s->guarantee) {{
    {0}_copy(u, a, {0}_ACT_DIM);
    ++s->t;
    return {0}_SHIELD_NO_GUARANTEE;
  }}
  if ({0}_model_step(s->x, a, x_next)) {{
    {0}_memory m = s->memory;
    const int reached = s->reached || {0}_judged_target(x_next);
    {0}_memory_advance(&m, x_next);
    if (left == 1) {{
      accept = reached;
    }} else if ({0}_rollout(x_next, &m, reached, left - 1, s->scratch)) {{
      {0}_copy(&s->plan[s->t + 1][0], &s->scratch[0][0], (left - 1) * {0}_ACT_DIM);
      accept = 1;
    }} else {{
      accept = {0}_follow(x_next, reached, &s->plan[s->t + 1][0], left - 1);
    }}
  }}
  if (accept) {{
    {0}_copy(u, a, {0}_ACT_DIM);
  }} else {{
    {0}_copy(u, s->plan[s->t], {0}_ACT_DIM);
    {0}_clip(u);
  }}
  ++s->t;
  return accept ? {0}_SHIELD_ACCEPTED : {0}_SHIELD_INTERVENED;
}}
)",
      P);
  s.replace(s.find("#include <math.h>\n"), std::string("#include <math.h>\n").size(),
            "#include <math.h>\n#include <stddef.h>\n");
  return code;
}

}  // namespace dsrl::shield
