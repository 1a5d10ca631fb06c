// The verifier's files: POLAR's system, specification and settings files in the layout POLAR_Tool's
// readers take (System.cpp, Specification.cpp, PolarSetting.cpp: the keys and types they read), the
// safe set's constraints checked against dsrl's own membership, and the text description.

#include "dsrl/controller/verifier.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <limits>
#include <sstream>

#include "dsrl/core/error.h"
#include "dsrl/spec/evaluate.h"
#include "dsrl/spec/parser.h"
#include "support.h"

namespace dsrl::controller {
namespace {

const double kInf = std::numeric_limits<double>::infinity();

/// POLAR's split of "lo:hi" (Specification.cpp) and std::stod on each part.
std::pair<double, double> polar_interval(const std::string& text) {
  const std::size_t colon = text.find(':');
  EXPECT_NE(colon, std::string::npos) << text;
  EXPECT_EQ(text.find(':', colon + 1), std::string::npos) << text;
  return {std::stod(text.substr(0, colon)), std::stod(text.substr(colon + 1))};
}

bool is_string_array(const nlohmann::json& j) {
  if (!j.is_array()) return false;
  for (const auto& item : j) {
    if (!item.is_string()) return false;
  }
  return true;
}

/// What System.cpp reads from a .json file: j["dynamics"][...] and j["neural_network"].
void expect_polar_system_schema(const nlohmann::json& j) {
  ASSERT_TRUE(j.is_object());
  ASSERT_TRUE(j.contains("dynamics") && j["dynamics"].is_object()) << j.dump();
  const nlohmann::json& d = j["dynamics"];
  EXPECT_TRUE(is_string_array(d["state_name_list"])) << d.dump();
  EXPECT_TRUE(is_string_array(d["control_name_list"])) << d.dump();
  EXPECT_TRUE(is_string_array(d["ode_list"])) << d.dump();
  EXPECT_EQ(d["ode_list"].size(), d["state_name_list"].size());  // POLAR asserts this
  EXPECT_TRUE(d["control_stepsize"].is_number()) << d.dump();
  ASSERT_TRUE(j.contains("neural_network"));
  EXPECT_TRUE(j["neural_network"].is_string());
}

/// What Specification.cpp reads from a .json file: init ("lo:hi" strings), time_steps (an
/// integer) and safe_set (strings, each a Flow* constraint expression <= 0).
void expect_polar_specification_schema(const nlohmann::json& j, int states) {
  ASSERT_TRUE(is_string_array(j["init"])) << j.dump();
  EXPECT_EQ(j["init"].size(), static_cast<std::size_t>(states));
  for (const auto& item : j["init"]) {
    const auto [lo, hi] = polar_interval(item.get<std::string>());
    EXPECT_TRUE(std::isfinite(lo) && std::isfinite(hi) && lo <= hi) << item;
  }
  EXPECT_TRUE(j["time_steps"].is_number_integer());
  EXPECT_TRUE(is_string_array(j["safe_set"])) << j.dump();
  EXPECT_FALSE(j.contains("unsafe"));  // only POLAR's text format reads "unsafe"
}

/// What PolarSetting.cpp reads from a .json file.
void expect_polar_settings_schema(const nlohmann::json& j) {
  const nlohmann::json& p = j["POLAR_setting"];
  EXPECT_TRUE(p["taylor_order"].is_number_unsigned());
  EXPECT_TRUE(p["bernstein_order"].is_number_unsigned());
  EXPECT_TRUE(p["partition_num"].is_number_unsigned());
  EXPECT_TRUE(p["neuron_approx_type"] == "Berns" || p["neuron_approx_type"] == "Taylor" ||
              p["neuron_approx_type"] == "Mix");
  EXPECT_TRUE(p["remainder_type"] == "Concrete" || p["remainder_type"] == "Symbolic");
  const nlohmann::json& f = j["flowstar_setting"];
  EXPECT_TRUE(f["cutoff_threshold"].is_number());
  EXPECT_TRUE(f["flowpipe_stepsize"].is_number());
  EXPECT_TRUE(f["symbolic_queue_size"].is_number_unsigned());
  const nlohmann::json& o = j["output_setting"];
  EXPECT_TRUE(is_string_array(o["output_dimension"]));
  EXPECT_EQ(o["output_dimension"].size(), 2u);  // Polar.cpp plots get_output_dim()[0] and [1]
  EXPECT_TRUE(o["output_filename"].is_string());
}

TEST(PolarFiles, SystemFileOfTheDcMotorInPolarsLayout) {
  const nlohmann::json j = nlohmann::json::parse(polar_system_json(task::builtin_task("dcmotor"), "policy.polar"));
  expect_polar_system_schema(j);
  const nlohmann::json& d = j["dynamics"];
  EXPECT_EQ(d["state_name_list"], (std::vector<std::string>{"x1", "x2", "x3"}));
  EXPECT_EQ(d["control_name_list"], (std::vector<std::string>{"u1"}));
  // A = [0 1 0; 0 -b/J K/J; 0 -K/L -R/L] = [0 1 0; 0 -10 1; 0 -0.02 -2], B = (0, 0, 1/L = 2).
  EXPECT_EQ(d["ode_list"], (std::vector<std::string>{"1 * x2", "-10 * x2 + 1 * x3", "-0.02 * x2 - 2 * x3 + 2 * u1"}));
  EXPECT_EQ(d["control_stepsize"], 0.1);
  EXPECT_EQ(j["neural_network"], "policy.polar");
  EXPECT_FALSE(j.contains("state_name_list"));  // not at the top level, where POLAR finds null

  expect_polar_system_schema(nlohmann::json::parse(polar_system_json(task::builtin_task("attitude"), "a")));
  EXPECT_THROW(polar_system_json(task::builtin_task("pendulum"), "a"), InvalidArgument);
  EXPECT_THROW(polar_system_json(task::builtin_task("chain"), "a"), InvalidArgument);
  EXPECT_THROW(polar_system_json(task::builtin_task("dcmotor"), ""), InvalidArgument);
}

TEST(PolarFiles, SpecificationOfTheAttitudeTaskInPolarsLayout) {
  const task::Task attitude = task::builtin_task("attitude");
  const nlohmann::json j = nlohmann::json::parse(polar_specification_json(attitude, 20));
  expect_polar_specification_schema(j, 6);
  EXPECT_EQ(j["init"], std::vector<std::string>(6, "-1:1"));
  EXPECT_EQ(j["time_steps"], 20);
  // Outside the unsafe ball ||x - (0, 0, 0.2, 0, 0, 0)|| <= 0.3, then inside the limits [-10, 10]^6.
  std::vector<std::string> safe = {"0.09 - x1 * x1 - x2 * x2 - (x3 - 0.2) * (x3 - 0.2) - x4 * x4 - x5 * x5 - x6 * x6"};
  for (int i = 1; i <= 6; ++i) {
    safe.push_back(fmt::format("-10 - x{}", i));
    safe.push_back(fmt::format("x{} - 10", i));
  }
  EXPECT_EQ(j["safe_set"], safe);
  EXPECT_TRUE(j["safe_set_leaves_out"].empty());
  EXPECT_EQ(j["unsafe_sets"][0]["ball"]["radius"], 0.3);
  EXPECT_EQ(j["target"]["ball"]["center"], std::vector<double>(6, 0.0));
  EXPECT_EQ(j["state_limit"], std::vector<std::string>(6, "-10:10"));
  EXPECT_EQ(j["spec"], attitude.spec(20));
  EXPECT_THROW(polar_specification_json(attitude, 0), InvalidArgument);
}

// A 2-D integrator with every form of unsafe set: a ball off the origin, a half-plane, a box with
// one finite face (x2 >= 4), a union of a ball and a half-plane, and a bounded box (whose outside
// no conjunction expresses); the state limit [-8, 8] x [-6, 6]. Tiny numbers check the notation.
task::Task obstacle_task() {
  task::TaskDefinition d;
  d.name = "obstacles";
  d.plant = std::make_unique<plant::LinearPlant>(Matrix::Zero(2, 2), Matrix::Identity(2, 2), 1.0,
                                                 plant::LinearPlant::Time::continuous);
  d.actions = task::ActionSpace::box(make_vector({-1, -1}), make_vector({1, 1}));
  d.initial = Box(make_vector({-7, -5}), make_vector({-6, -4}));
  d.target = Region(Ball(make_vector({6, 0}), 0.5));
  d.unsafe.emplace_back(Ball(make_vector({1.5, -2.5e-7}), 1.25));
  d.unsafe.emplace_back(HalfSpace(make_vector({1, 1}), -12.5));  // x1 + x2 <= -12.5
  d.unsafe.emplace_back(Box::with_infinite_bounds(make_vector({-kInf, 4}), make_vector({kInf, kInf})));
  d.unsafe.push_back(Region::union_of({Region(Ball(make_vector({-3, 2}), 1.0)),
                                       Region(HalfSpace(make_vector({-1, 0}), -7.5))}));  // x1 >= 7.5
  d.unsafe.emplace_back(Box(make_vector({2, -5}), make_vector({3, -4})));
  d.state_limit.emplace(make_vector({-8, -6}), make_vector({8, 6}));
  d.deadline = 30;
  return task::Task(std::move(d));
}

TEST(PolarFiles, SafeSetWritesEachExpressibleSetAsOneConstraint) {
  const PolarSafeSet safe = polar_safe_set(obstacle_task());
  const std::vector<std::string> expected = {
      "1.5625 - (x1 - 1.5) * (x1 - 1.5) - (x2 + 0.00000025) * (x2 + 0.00000025)",
      "-12.5 - 1 * x1 - 1 * x2",
      "x2 - 4",
      "1 - (x1 + 3) * (x1 + 3) - (x2 - 2) * (x2 - 2)",
      "-7.5 + 1 * x1",
      "-8 - x1", "x1 - 8", "-6 - x2", "x2 - 6"};
  EXPECT_EQ(safe.constraints, expected);
  ASSERT_EQ(safe.left_out.size(), 1u);
  EXPECT_EQ(safe.left_out[0].rfind("unsafe set 6: box [2:3, -5:-4]", 0), 0u) << safe.left_out[0];
}

TEST(PolarFiles, SafeSetHoldsExactlyWhereTheStateIsSafe) {
  // Each constraint g read back by dsrl's own expression parser (which reads Flow*'s arithmetic:
  // numbers, x1..xn, + - * and parentheses) as "g <= 0", whose robustness is -g(x).
  const task::Task task = obstacle_task();
  const PolarSafeSet safe = polar_safe_set(task);
  const std::vector<std::string> names = {"x1", "x2"};
  std::vector<spec::Formula> constraints;
  for (const std::string& g : safe.constraints) constraints.push_back(spec::parse_formula(g + " <= 0", names));
  Rng rng(5);
  const Box sample(make_vector({-9, -7}), make_vector({9, 7}));
  int safe_states = 0, unsafe_states = 0;
  Vector x(2);
  for (int k = 0; k < 20000; ++k) {
    sample.sample(rng, x);
    bool holds = true;
    double closest = kInf;
    for (const spec::Formula& f : constraints) {
      const double rho = spec::robustness(f, spec::Trace(2, {x[0], x[1]}));
      holds = holds && rho >= 0;
      closest = std::min(closest, std::abs(rho));
    }
    if (closest < 1e-9) continue;  // on a boundary, where closed sets meet
    // dsrl's membership, with the set POLAR cannot hold (unsafe set 6, the last) taken out.
    bool dsrl_safe = task.state_limit()->contains(x);
    for (std::size_t s = 0; s + 1 < task.unsafe().size(); ++s) dsrl_safe = dsrl_safe && !task.unsafe()[s].contains(x);
    EXPECT_EQ(holds, dsrl_safe) << "x = (" << x[0] << ", " << x[1] << ")";
    (dsrl_safe ? safe_states : unsafe_states) += 1;
  }
  EXPECT_GT(safe_states, 1000);  // both sides are sampled
  EXPECT_GT(unsafe_states, 1000);
}

TEST(PolarFiles, SpecificationSaysWhatItsSafeSetLeavesOut) {
  const nlohmann::json j = nlohmann::json::parse(polar_specification_json(obstacle_task(), 30));
  expect_polar_specification_schema(j, 2);
  EXPECT_EQ(j["safe_set"].size(), 9u);
  ASSERT_EQ(j["safe_set_leaves_out"].size(), 1u);
  EXPECT_EQ(j["unsafe_sets"].size(), 6u);  // the task lists the union as its two members
}

TEST(PolarFiles, SettingsWithTheirStatedDefaults) {
  const task::Task dcmotor = task::builtin_task("dcmotor");
  const nlohmann::json j = nlohmann::json::parse(polar_settings_json(dcmotor));
  expect_polar_settings_schema(j);
  EXPECT_EQ(j["POLAR_setting"]["taylor_order"], 4);
  EXPECT_EQ(j["POLAR_setting"]["bernstein_order"], 4);
  EXPECT_EQ(j["POLAR_setting"]["partition_num"], 100);
  EXPECT_EQ(j["POLAR_setting"]["neuron_approx_type"], "Mix");
  EXPECT_EQ(j["POLAR_setting"]["remainder_type"], "Symbolic");
  EXPECT_EQ(j["flowstar_setting"]["cutoff_threshold"], 1e-7);
  EXPECT_DOUBLE_EQ(j["flowstar_setting"]["flowpipe_stepsize"].get<double>(), 0.01);  // dt / 10
  EXPECT_EQ(j["flowstar_setting"]["symbolic_queue_size"], 100);
  EXPECT_EQ(j["output_setting"]["output_dimension"], (std::vector<std::string>{"x1", "x2"}));
  EXPECT_EQ(j["output_setting"]["output_filename"], "dcmotor");

  PolarSettings s;
  s.neuron_approx_type = "Taylor";
  s.flowpipe_stepsize = 0.05;
  s.output_dimension = {"x3", "u1"};
  s.output_filename = "motor";
  const nlohmann::json k = nlohmann::json::parse(polar_settings_json(dcmotor, s));
  expect_polar_settings_schema(k);
  EXPECT_EQ(k["POLAR_setting"]["neuron_approx_type"], "Taylor");
  EXPECT_EQ(k["flowstar_setting"]["flowpipe_stepsize"], 0.05);
  EXPECT_EQ(k["output_setting"]["output_dimension"], (std::vector<std::string>{"x3", "u1"}));

  auto rejects = [&](auto edit) {
    PolarSettings bad;
    edit(bad);
    EXPECT_THROW(polar_settings_json(dcmotor, bad), InvalidArgument);
  };
  rejects([](PolarSettings& b) { b.taylor_order = 0; });
  rejects([](PolarSettings& b) { b.neuron_approx_type = "Bernstein"; });
  rejects([](PolarSettings& b) { b.remainder_type = "Interval"; });
  rejects([](PolarSettings& b) { b.flowpipe_stepsize = -0.1; });
  rejects([](PolarSettings& b) { b.output_dimension = {"x1", "x4"}; });
  rejects([](PolarSettings& b) { b.output_dimension = {"x1"}; });
}

TEST(VerifierText, DescribesTheWholeProblem) {
  const task::Task attitude = task::builtin_task("attitude");
  const std::string text = verification_problem_text(attitude, 20);
  EXPECT_NE(text.find("deadline T: 20 steps (2 s)"), std::string::npos) << text;
  EXPECT_NE(text.find("x1' = "), std::string::npos);
  EXPECT_NE(text.find("unsafe set 1 (avoid at every step 1..T): ball ||x - c|| <= 0.3"), std::string::npos);
  const std::string dc = verification_problem_text(task::builtin_task("dcmotor"), 15);
  EXPECT_NE(dc.find("x' = A x + B u"), std::string::npos);
  EXPECT_NE(dc.find("Ad (3 x 3)"), std::string::npos);
  EXPECT_THROW(verification_problem_text(attitude, 0), InvalidArgument);
}

}  // namespace
}  // namespace dsrl::controller
