// dsrl export --format c --shield through the binary: the files compile with gcc -std=c99 -Wall
// -Wextra -Werror, and the C shield takes, step by step, the decisions and actions of `dsrl
// simulate --shield --shield-search off`, from the first plan of dsrl's own search and from none.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "cli/cli_harness.h"

namespace dsrl::testing {
namespace {

// Per input line "x0 has_plan [plan]": reset with the plan or NULL, then T steps of the model;
// prints reset's result, then per step the code and the action.
const char* kHarness = R"C(
#include <stdio.h>
#include "ctrl.h"
static ctrl_shield s;
static double plan[ctrl_DEADLINE * ctrl_ACT_DIM];
int main(void) {
  double x[ctrl_STATE_DIM], u[ctrl_ACT_DIM], x_next[ctrl_STATE_DIM];
  int i, t, has_plan;
  for (;;) {
    for (i = 0; i < ctrl_STATE_DIM; ++i) if (scanf("%lf", &x[i]) != 1) return 0;
    if (scanf("%d", &has_plan) != 1) return 1;
    for (i = 0; i < (has_plan ? ctrl_DEADLINE * ctrl_ACT_DIM : 0); ++i) if (scanf("%lf", &plan[i]) != 1) return 1;
    printf("%d\n", ctrl_shield_reset(&s, x, has_plan ? plan : NULL));
    for (t = 0; t < ctrl_DEADLINE; ++t) {
      printf("%d ", ctrl_shield_step(&s, x, u));
      for (i = 0; i < ctrl_ACT_DIM; ++i) printf("%.17g ", u[i]);
      printf("\n");
      if (!ctrl_plant_step(x, u, x_next)) break;
      for (i = 0; i < ctrl_STATE_DIM; ++i) x[i] = x_next[i];
    }
  }
}
)C";

int shell(const std::string& command, const std::string& log) {
  const int status = std::system((command + " > '" + log + "' 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::vector<double> numbers(const std::string& text) {
  std::istringstream in(text);
  std::vector<double> values;
  for (std::string token; in >> token;) values.push_back(std::strtod(token.c_str(), nullptr));
  return values;
}

TEST(ShieldCCli, ExportCompilesAndDecidesAsSimulateShield) {
  const std::string dir = make_temp_dir();
  const CommandResult train = run_dsrl(
      "train --task dcmotor --deadline 15 --reward ds --obs rmdp-compact --hidden 16,16 --steps 1500 "
      "--learning-starts 100 --eval-every 1500 --eval-points 5 --batch 32 --seed 4 --out " + dir + "/run --json");
  ASSERT_EQ(train.exit_code, 0) << train.err;
  const CommandResult ex = run_dsrl("export --run " + dir + "/run --format c --shield --out " + dir +
                                    "/ctrl.c --no-verifier-files --json");
  ASSERT_EQ(ex.exit_code, 0) << ex.err;
  EXPECT_EQ(nlohmann::json::parse(ex.out).at("files"), (nlohmann::json{dir + "/ctrl.c", dir + "/ctrl.h"}));
  std::ofstream(dir + "/harness.c") << kHarness;
  const std::string log = dir + "/cc.log";
  ASSERT_EQ(shell("gcc -std=c99 -O2 -Wall -Wextra -Werror -I'" + dir + "' '" + dir + "/harness.c' '" + dir +
                      "/ctrl.c' -lm -o '" + dir + "/harness'",
                  log),
            0)
      << read_file(log);

  // States across the DC motor's initial box: the run reaches from some and not from others.
  const std::vector<std::vector<double>> states = {
      {0.1, 0, 0}, {1.0, 0.5, -5}, {2.5, -0.5, 8}, {0.5, 1, 3}, {3.0, 0, 0}, {1.57, 0, 0}, {2.0, 0.2, -9}};
  const int T = 15;
  int guaranteed = 0, interventions = 0, compared = 0;
  for (const auto& x : states) {
    SCOPED_TRACE(fmt::format("x0 = {}, {}, {}", x[0], x[1], x[2]));
    const std::string x0 = fmt::format("{:.17g},{:.17g},{:.17g}", x[0], x[1], x[2]);
    // The first plan of dsrl's own search (simulate --shield reports it), then both shields from it
    // with the per-step search off; and both from no plan (the controller's own rollout).
    const CommandResult searched = run_dsrl("simulate --run " + dir + "/run --x0 " + x0 + " --clip on --shield --json");
    ASSERT_EQ(searched.exit_code, 0) << searched.err;
    std::vector<std::string> plan_items;
    std::string c_plan;
    const auto first = nlohmann::json::parse(searched.out);
    for (const auto& u : first.at("shield").at("initial_plan")) {
      plan_items.push_back(fmt::format("{:.17g}", u.at(0).get<double>()));
      c_plan += plan_items.back() + " ";
    }
    for (const bool with_plan : {true, false}) {
      if (with_plan && plan_items.empty()) continue;
      SCOPED_TRACE(with_plan ? "with the search's first plan" : "with no plan");
      const CommandResult sim = run_dsrl("simulate --run " + dir + "/run --x0 " + x0 +
                                         " --clip on --shield --shield-search off --json" +
                                         (with_plan ? " --shield-plan '" + fmt::format("{}", fmt::join(plan_items, ";")) + "'" : ""));
      ASSERT_EQ(sim.exit_code, 0) << sim.err;
      const auto j = nlohmann::json::parse(sim.out);
      const auto& actions = j.at("actions");
      const auto& checks = j.at("shield").at("checks");

      std::ofstream(dir + "/input.txt") << fmt::format("{:.17g} {:.17g} {:.17g} {} {}\n", x[0], x[1], x[2],
                                                       with_plan ? 1 : 0, with_plan ? c_plan : "");
      ASSERT_EQ(shell("'" + dir + "/harness' < '" + dir + "/input.txt'", dir + "/output.txt"), 0);
      const std::vector<double> c = numbers(read_file(dir + "/output.txt"));
      ASSERT_EQ(c.size(), 1u + 2u * T);
      const bool guarantee = c[0] != 0.0;
      EXPECT_EQ(j.at("shield").at("guaranteed").get<bool>(), guarantee);
      guaranteed += guarantee;
      // simulate stops at the episode's end (a collision ends an episode without a guarantee).
      ASSERT_LE(actions.size(), static_cast<std::size_t>(T));
      for (std::size_t t = 0; t < actions.size(); ++t) {
        const int code = static_cast<int>(c[1 + 2 * t]);
        const double u = c[2 + 2 * t];
        const std::string check = checks[t].get<std::string>();
        EXPECT_EQ(code, check == "rejected" ? 1 : check == "pass" ? 2 : 0) << "step " << t << ": " << check;
        interventions += code == 1;
        const double expected = actions[t][0].get<double>();
        // The C network is float, dsrl's double: the actions agree to float precision.
        EXPECT_NEAR(u, expected, 1e-4 * (1.0 + std::abs(expected))) << "step " << t;
        ++compared;
      }
    }
  }
  EXPECT_GT(interventions, 0);
  EXPECT_GT(compared, 7 * T);
  RecordProperty("interventions", interventions);
  RecordProperty("guaranteed_episodes", guaranteed);
}

TEST(ShieldCCli, ShieldWithAnotherFormatIsOneLine) {
  const std::string dir = make_temp_dir();
  ASSERT_EQ(run_dsrl("train --task dcmotor --deadline 15 --reward ds --obs plain --hidden 8 --steps 200 "
                     "--learning-starts 50 --eval-every 200 --eval-points 2 --batch 16 --out " + dir + "/run --json")
                .exit_code,
            0);
  const CommandResult r = run_dsrl("export --run " + dir + "/run --format onnx --shield --out " + dir + "/p.onnx");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(r.err, "dsrl: error: export: --shield writes C code; it goes with --format c, not onnx\n");
  const CommandResult margin = run_dsrl("export --run " + dir + "/run --format c --margin 0.1 --out " + dir + "/p.c");
  EXPECT_NE(margin.exit_code, 0);
  EXPECT_EQ(margin.err, "dsrl: error: export: --margin is the C shield's; it goes with --shield\n");
  const CommandResult negative =
      run_dsrl("export --run " + dir + "/run --format c --shield --margin -1 --out " + dir + "/p.c");
  EXPECT_NE(negative.exit_code, 0);
  EXPECT_EQ(negative.err, "dsrl: error: C shield export: the margin must be >= 0 and finite (got -1)\n");
}

}  // namespace
}  // namespace dsrl::testing
