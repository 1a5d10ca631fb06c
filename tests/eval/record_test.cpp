// The records of an evaluation: rates written and read back, a spread over seeds, episodes in
// words and as JSON.

#include "dsrl/eval/record.h"

#include <gtest/gtest.h>

#include "dsrl/core/error.h"

namespace dsrl::eval {
namespace {

TEST(Rates, WrittenAndReadBack) {
  const Rates r{0.75, {0.6, 0.85}, 0.8, 0.125, 0.05, 0.025};
  nlohmann::json record = {{"points", 8}};
  add_rates(r, record);
  const Rates back = read_rates(record, "eval.json");
  EXPECT_EQ(back.ds_rate, 0.75);
  EXPECT_EQ(back.ci95, (Interval{0.6, 0.85}));
  EXPECT_EQ(back.reach_rate, 0.8);
  EXPECT_EQ(back.collision_rate, 0.125);
  EXPECT_EQ(back.miss_rate, 0.05);
  EXPECT_EQ(back.failure_rate, 0.025);
  EXPECT_EQ(record.at("points"), 8);
  // In a record that keeps its order, the rates come in the order the header names.
  nlohmann::ordered_json ordered = {{"name", "run"}};
  add_rates(r, ordered);
  std::vector<std::string> keys;
  for (const auto& [key, value] : ordered.items()) keys.push_back(key);
  EXPECT_EQ(keys, (std::vector<std::string>{"name", "ds_rate", "ci95", "reach_rate",
                                            "collision_rate", "miss_rate", "failure_rate"}));
}

TEST(Rates, ReadingNamesTheMissingKey) {
  nlohmann::json record;
  add_rates(Rates{}, record);
  record.erase("miss_rate");
  try {
    read_rates(record, "runs/a/eval.json");
    FAIL() << "read a record without miss_rate";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("runs/a/eval.json: 'miss_rate'"), std::string::npos)
        << e.what();
  }
  record["ci95"] = {0.1};
  EXPECT_THROW(read_rates(record, "x"), ParseError);
}

TEST(RateSpread, MeanRangeAndMeanIntervalEnds) {
  RateSpread s;
  s.add({0.5, {0.4, 0.6}});
  s.add({1.0, {0.9, 1.0}});
  s.add({0.0, {0.0, 0.2}});
  EXPECT_EQ(s.count, 3);
  EXPECT_DOUBLE_EQ(s.mean(), 0.5);
  EXPECT_EQ(s.min, 0.0);
  EXPECT_EQ(s.max, 1.0);
  EXPECT_DOUBLE_EQ(s.ci_lo(), 1.3 / 3);
  EXPECT_DOUBLE_EQ(s.ci_hi(), 0.6);
}

env::EpisodeSummary episode(int steps, bool safe, std::optional<int> reach,
                            std::optional<int> collision, std::optional<int> failure) {
  env::EpisodeSummary e;
  e.steps = steps;
  e.deadline_safe = safe;
  e.reach_step = reach;
  e.collision_step = collision;
  e.failure_step = failure;
  e.episode_return = 1.5;
  return e;
}

TEST(Episodes, OutcomeInWords) {
  struct Case {
    env::EpisodeSummary e;
    const char* text;
  };
  const std::vector<Case> cases = {
      {episode(4, true, 4, {}, {}), "deadline-safe"},
      {episode(10, false, 3, 7, {}), "collision at step 7"},
      {episode(5, false, {}, {}, 5), "failure at step 5"},
      {episode(10, false, {}, {}, {}), "missed"},
      {episode(6, false, {}, {}, {}), "undecided"},
  };
  for (const Case& c : cases) EXPECT_EQ(outcome_text(c.e, 10), c.text);
}

TEST(Episodes, RateAndJson) {
  const std::vector<env::EpisodeSummary> episodes = {episode(4, true, 4, {}, {}),
                                                     episode(10, false, {}, {}, {}),
                                                     episode(2, false, {}, 2, {}),
                                                     episode(3, true, 3, {}, {})};
  EXPECT_EQ(count_deadline_safe(episodes), 2);
  EXPECT_EQ(deadline_safe_rate(episodes), 0.5);
  EXPECT_EQ(deadline_safe_rate({}), 0.0);
  const nlohmann::json j = episode_json(episodes[2]);
  EXPECT_EQ(j.at("steps"), 2);
  EXPECT_EQ(j.at("deadline_safe"), false);
  EXPECT_TRUE(j.at("reach_step").is_null());
  EXPECT_EQ(j.at("collision_step"), 2);
  EXPECT_TRUE(j.at("failure_step").is_null());
  EXPECT_EQ(j.at("return"), 1.5);
}

}  // namespace
}  // namespace dsrl::eval
