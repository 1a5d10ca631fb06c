// The shield through the binary: simulate, rollout and eval --shield, eval --disturbance, the
// intervened column of trajectory files, and one-line errors for bad input.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <string>

#include "cli/cli_harness.h"

namespace dsrl::testing {
namespace {

// A short SAC run of the DC motor: a weak controller, so the shield has work to do.
const std::string& shield_run() {
  static const std::string dir = [] {
    const std::string out = make_temp_dir() + "/run";
    const CommandResult r = run_dsrl("train --task dcmotor --deadline 15 --hidden 16,16 --steps 1000 "
                                     "--eval-every 1000 --eval-points 2 --batch 32 --out " + out);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return out;
  }();
  return dir;
}

bool one_line(const std::string& s) { return !s.empty() && s.find('\n') == s.size() - 1; }

TEST(ShieldCli, SimulateReportsThePlanTheChecksAndTheInterventions) {
  const CommandResult r = run_dsrl("simulate --run " + shield_run() + " --x0 0,0,0 --shield --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const auto& s = j.at("shield");
  const auto& checks = s.at("checks");
  ASSERT_EQ(checks.size(), 15u);
  EXPECT_EQ(j.at("actions").size(), 15u);
  std::vector<int> rejected;
  for (std::size_t k = 0; k < checks.size(); ++k)
    if (checks[k] == "rejected") rejected.push_back(static_cast<int>(k));
  EXPECT_EQ(s.at("interventions").get<std::vector<int>>(), rejected);
  if (s.at("guaranteed").get<bool>()) {
    EXPECT_EQ(s.at("initial_plan").size(), 15u);
    EXPECT_TRUE(j.at("episode").at("deadline_safe").get<bool>());
  }
  EXPECT_EQ(s.at("dt"), 0.1);
  for (const char* key : {"median", "p99", "max"}) EXPECT_GE(s.at("seconds").at(key).get<double>(), 0.0);
}

TEST(ShieldCli, WithTheSearchOffTheFirstPlanIsTheControllersOwn) {
  const CommandResult r =
      run_dsrl("simulate --run " + shield_run() + " --x0 0,0,0 --shield --shield-search off --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto s = nlohmann::json::parse(r.out).at("shield");
  const std::string source = s.at("source");
  EXPECT_TRUE(source == "controller" || source == "none") << source;
  for (const auto& c : s.at("checks")) EXPECT_NE(c, "search");
}

TEST(ShieldCli, AFirstPlanFromAnEarlierRunIsTakenBack) {
  const CommandResult first = run_dsrl("simulate --run " + shield_run() + " --x0 1,0,0 --shield --json");
  ASSERT_EQ(first.exit_code, 0) << first.err;
  const auto plan = nlohmann::json::parse(first.out).at("shield").at("initial_plan");
  ASSERT_EQ(plan.size(), 15u) << "a witness exists from x0 = (1, 0, 0): it is 0.57 from the target";
  std::string text;
  for (const auto& u : plan) text += (text.empty() ? "" : ";") + nlohmann::json(u.at(0).get<double>()).dump();
  const CommandResult again = run_dsrl("simulate --run " + shield_run() +
                                       " --x0 1,0,0 --shield --shield-search off --json --shield-plan '" + text + "'");
  ASSERT_EQ(again.exit_code, 0) << again.err;
  const auto j = nlohmann::json::parse(again.out);
  EXPECT_EQ(j.at("shield").at("source"), "given");
  EXPECT_EQ(j.at("shield").at("initial_plan"), plan);
  EXPECT_TRUE(j.at("episode").at("deadline_safe").get<bool>());
  const CommandResult shorter = run_dsrl("simulate --run " + shield_run() + " --x0 1,0,0 --shield --shield-plan '1;2'");
  EXPECT_NE(shorter.exit_code, 0);
  EXPECT_TRUE(one_line(shorter.err)) << shorter.err;
  EXPECT_NE(shorter.err.find("initial plan has 2 inputs"), std::string::npos) << shorter.err;
}

TEST(ShieldCli, RolloutOfARandomControllerKeepsTheDeadlineWhereAPlanExists) {
  const std::string dir = make_temp_dir();
  const CommandResult r = run_dsrl("rollout --task dcmotor --deadline 20 --policy random --episodes 6 --seed 4 "
                                   "--shield --json --trajectories " + dir + "/t.csv");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  int guaranteed = 0;
  const auto j = nlohmann::json::parse(r.out);
  for (const auto& e : j.at("episodes")) {
    if (!e.at("shield").at("guaranteed").get<bool>()) continue;
    ++guaranteed;
    EXPECT_TRUE(e.at("deadline_safe").get<bool>());
  }
  EXPECT_GT(guaranteed, 0);
  const std::string csv = read_file(dir + "/t.csv");
  EXPECT_NE(csv.find("outside_limits,intervened\n"), std::string::npos);
  const CommandResult plot = run_dsrl("plot --trajectories " + dir + "/t.csv");
  EXPECT_EQ(plot.exit_code, 0) << plot.err;
}

TEST(ShieldCli, EvalReportsTheShieldedRateAndTheShieldsTime) {
  const CommandResult r =
      run_dsrl("eval --run " + shield_run() + " --points 20 --shield --disturbance 0.001,0.01 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const auto& s = j.at("shield");
  // Under the model every guaranteed state is deadline-safe; the disturbance here is tiny but
  // real, so only the rates' ranges are checked.
  for (const char* key : {"shielded_rate", "guaranteed_rate", "intervention_rate", "search_rate"}) {
    EXPECT_GE(s.at(key).get<double>(), 0.0) << key;
    EXPECT_LE(s.at(key).get<double>(), 1.0) << key;
  }
  EXPECT_EQ(s.at("dt"), 0.1);
  EXPECT_TRUE(s.at("shield_seconds").contains("p99"));
  EXPECT_TRUE(j.at("disturbed").contains("ds_rate"));
  EXPECT_EQ(j.at("disturbance").at("state"), 0.001);

  const CommandResult model = run_dsrl("eval --run " + shield_run() + " --points 20 --shield --json");
  ASSERT_EQ(model.exit_code, 0) << model.err;
  const auto m = nlohmann::json::parse(model.out).at("shield");
  EXPECT_EQ(m.at("guaranteed_safe_rate"), 1.0);
  EXPECT_GE(m.at("shielded_rate").get<double>(), m.at("guaranteed_rate").get<double>());
}

TEST(ShieldCli, BadInputGivesOneLine) {
  const std::string run = shield_run();
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"simulate --run " + run + " --x0 0,0,0 --shield --shield-budget -1", "--shield-budget"},
      {"simulate --run " + run + " --x0 0,0,0 --shield --shield-budget 0ms", "--shield-budget"},
      {"eval --run " + run + " --points 5 --shield --margin 1", "empties the target"},
      {"eval --run " + run + " --points 5 --shield --margin -0.1", "--margin"},
      {"eval --run " + run + " --points 5 --margin 0.1", "go with --shield"},
      {"eval --run " + run + " --points 5 --disturbance 0.1,x", "--disturbance"},
      {"rollout --task dcmotor-discrete --policy random --episodes 2 --shield", "discrete"},
      {"simulate --task dcmotor --x0 0,0,0 --actions 1 --shield", "closed loop"},
  };
  for (const auto& [arguments, expected] : cases) {
    const CommandResult r = run_dsrl(arguments);
    EXPECT_NE(r.exit_code, 0) << arguments;
    EXPECT_TRUE(one_line(r.err)) << arguments << ": " << r.err;
    EXPECT_NE(r.err.find(expected), std::string::npos) << arguments << ": " << r.err;
  }
}

}  // namespace
}  // namespace dsrl::testing
