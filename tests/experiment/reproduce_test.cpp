#include "dsrl/experiment/paper/reproduce.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "dsrl/core/error.h"
#include "dsrl/experiment/plot/plot.h"
#include "dsrl/task/registry.h"

namespace dsrl::experiment {
namespace {

TEST(CentredMean, ClipsTheWindowAtBothEnds) {
  const std::vector<double> v = {1, 2, 3, 4, 5};
  // half width 1: (1+2)/2, (1+2+3)/3, (2+3+4)/3, (3+4+5)/3, (4+5)/2
  EXPECT_EQ(centred_mean(v, 1), (std::vector<double>{1.5, 2, 3, 4, 4.5}));
  EXPECT_EQ(centred_mean(v, 0), v);
  EXPECT_EQ(centred_mean(v, 10), (std::vector<double>{3, 3, 3, 3, 3}));
  EXPECT_TRUE(centred_mean({}, 2).empty());
  EXPECT_THROW(centred_mean(v, -1), InvalidArgument);
}

TEST(CentredMean, KeepsAStepWhereItHappened) {
  // A rise from 0 to 1 between rows 9 and 10: smoothed, it crosses 1/2 exactly there, whatever
  // the window (a trailing window would put the crossing half a window later).
  std::vector<double> v(20, 0.0);
  std::fill(v.begin() + 10, v.end(), 1.0);
  for (int h : {1, 2, 4}) {
    const std::vector<double> s = centred_mean(v, h);
    EXPECT_LT(s[9], 0.5) << h;
    EXPECT_GT(s[10], 0.5) << h;
    EXPECT_DOUBLE_EQ(s[9] + s[10], 1.0) << h;
  }
}

TEST(TableCells, PaperLayoutAndObservations) {
  const auto t1 = table_cells(1);
  ASSERT_EQ(t1.size(), 9u);
  for (const Cell& c : t1) {
    EXPECT_EQ(c.task, "dcmotor");
    EXPECT_EQ(c.kind, "A");
    EXPECT_EQ(c.observation, c.reward == "ds" ? "rmdp" : "plain");
    ASSERT_TRUE(c.paper_percent.has_value());
  }
  EXPECT_EQ(t1[0].deadline, 15);
  EXPECT_EQ(t1[0].reward, "ds");
  EXPECT_DOUBLE_EQ(*t1[0].paper_percent, 86.5);
  EXPECT_DOUBLE_EQ(*t1[8].paper_percent, 16.0);  // T = 30, distance

  const auto t2 = table_cells(2, std::string("rmdp-compact"));
  ASSERT_EQ(t2.size(), 18u);
  EXPECT_EQ(t2[0].task, "attitude-reach");
  EXPECT_EQ(t2[0].kind, "R");
  EXPECT_EQ(t2[9].task, "attitude");
  EXPECT_DOUBLE_EQ(*t2[9].paper_percent, 62.7);
  for (const Cell& c : t2) EXPECT_EQ(c.observation, "rmdp-compact");
  EXPECT_THROW(table_cells(3), InvalidArgument);
  EXPECT_THROW(table_cells(1, std::string("pixels")), InvalidArgument);
}

TEST(Comparison, UsesTrainsObservationAndSaysWhatItUses) {
  // ds on `dsrl train`'s default observation, the baselines on plain.
  for (const Cell& c : comparison_cells("attitude", {20}, {"ds", "stl", "distance"})) {
    EXPECT_EQ(c.observation, c.reward == "ds" ? "rmdp-compact" : "plain") << c.reward;
  }
  ReproduceOptions o;
  o.table = 0;
  o.budget = budget_by_name("quick");
  // P* on the runs' 1000 states for a linear plant, the quick budget's 300 for an ODE plant,
  // or what --optimal-points says.
  EXPECT_EQ(optimal_points(o, task::builtin_task("dcmotor")), 1000);
  EXPECT_EQ(optimal_points(o, task::builtin_task("attitude")), 300);
  o.cells = comparison_cells("attitude", {20}, {"ds", "distance"});
  EXPECT_EQ(describe_setup(o),
            "ds on rmdp-compact, distance on plain; train's default observation is rmdp-compact; "
            "unguided (the paper's method); each run evaluated on 1000 states (seed 20240); P* "
            "bracketed on the first 300 of them (the quick budget's cap for this plant)");
  o.optimal_points = 1000;
  EXPECT_EQ(optimal_points(o, task::builtin_task("attitude")), 1000);
  EXPECT_NE(describe_setup(o).find("P* bracketed on 1000 states"), std::string::npos) << describe_setup(o);
}

TEST(Budgets, KnownNamesOnly) {
  EXPECT_EQ(budget_by_name("quick").hidden, (std::vector<int>{64, 64}));
  EXPECT_EQ(budget_by_name("paper").hidden, (std::vector<int>{256, 256}));
  EXPECT_EQ(budget_by_name("paper").attitude_steps, 1'000'000);
  EXPECT_EQ(budget_by_name("quick").eval_points, 1000);
  EXPECT_THROW(budget_by_name("huge"), InvalidArgument);
}

TEST(Reproduce, RejectsBadOptions) {
  ReproduceOptions o;
  o.budget = budget_by_name("tiny");
  EXPECT_THROW(reproduce_table(o), InvalidArgument);  // no --out
  o.out = "unused";  // rejected before anything is written
  o.table = 3;
  EXPECT_THROW(reproduce_table(o), InvalidArgument);
  o.table = 1;
  o.seeds = 0;
  EXPECT_THROW(reproduce_table(o), InvalidArgument);
}

TEST(Reproduce, DeadlineListsAreWholeNumbersFromOne) {
  EXPECT_EQ(parse_deadline_list("15, 20,30"), (std::vector<int>{15, 20, 30}));
  for (const char* bad : {"0", "-5", "1.5", "15,,20", "x"}) {
    try {
      parse_deadline_list(bad);
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const InvalidArgument& e) {
      EXPECT_EQ(std::string(e.what()).rfind("--deadlines: ", 0), 0u) << e.what();
    }
  }
}

TEST(Reproduce, OutputFilesAreNamedByTheTable) {
  ReproduceOptions o;
  o.out = "out";
  o.table = 2;
  const TableFiles two = table_files(o);
  EXPECT_EQ(two.manifest, "out/manifest.jsonl");
  EXPECT_EQ(two.markdown, "out/table2.md");
  EXPECT_EQ(two.csv, "out/table2.csv");
  EXPECT_EQ(two.json, "out/table2.json");
  o.table = 0;
  EXPECT_EQ(table_files(o).markdown, "out/compare.md");
}

}  // namespace
}  // namespace dsrl::experiment
