// dsrl stl eval / check through the real binary.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>
#include <sstream>
#include <string>

#include "cli_harness.h"

namespace dsrl::testing {
namespace {

std::string write_file(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string path = dir + "/" + name;
  std::ofstream(path) << text;
  return path;
}

// x1 - 2 = [-1, 1, -4]; 1 - x2 = [1, 2, -1]
const char* kTrace = "x1,x2\n1,0\n3,-1\n-2,2\n";

TEST(StlCli, EvalPrintsRobustnessAsJson) {
  const std::string dir = make_temp_dir();
  const std::string csv = write_file(dir, "run.csv", kTrace);
  const CommandResult r = run_dsrl("stl eval --formula 'F[0,2](x1 > 2) & G[0,2](x2 < 1.5)' --trace " + csv + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["robustness"].get<double>(), -0.5);  // min(max(-1, 1, -4), min(1.5, 2.5, -0.5))
  EXPECT_FALSE(j.contains("prefix"));
  EXPECT_EQ(j["horizon"].get<int>(), 2);
  EXPECT_TRUE(j["complete"].get<bool>());
}

TEST(StlCli, EvalPrefixGivesEveryPrefix) {
  const std::string dir = make_temp_dir();
  const std::string csv = write_file(dir, "run.csv", kTrace);
  const CommandResult r = run_dsrl("stl eval --formula 'F[1,3](x1 > 2)' --trace " + csv + " --prefix --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["prefix"].size(), 3u);
  EXPECT_EQ(j["prefix"][0], "-inf");  // F[1,3] over the first sample alone: no sample in the window
  EXPECT_EQ(j["prefix"][1].get<double>(), 1);
  EXPECT_EQ(j["prefix"][2].get<double>(), 1);
  EXPECT_EQ(j["robustness"].get<double>(), 1);
  EXPECT_FALSE(j["complete"].get<bool>());
}

TEST(StlCli, EvalHumanText) {
  const std::string dir = make_temp_dir();
  const std::string csv = write_file(dir, "run.csv", kTrace);
  const CommandResult r = run_dsrl("stl eval --formula 'G[0,5](x2 < 3)' --trace " + csv + " --prefix");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("robustness: 1 (satisfied)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("windows past the end were cut"), std::string::npos) << r.out;
}

TEST(StlCli, BadInputsFailWithOneLine) {
  const std::string dir = make_temp_dir();
  struct Bad {
    std::string csv;
    std::string formula;
    std::string message;
  };
  const Bad cases[] = {
      {"x1,x2\n1,2\n3\n", "x1 > 0", "line 3: expected 2 values (one per header column), found 1"},
      {"x1,x2\n1,abc\n", "x1 > 0", "line 2, column 2 (x2): 'abc' is not a finite number"},
      {"x1,x2\n1,nan\n", "x1 > 0", "'nan' is not a finite number"},
      {"", "x1 > 0", "is empty"},
      {"x1,x2\n", "x1 > 0", "no rows"},
      {"x1,x 2\n1,2\n", "x1 > 0", "header: signal name 'x 2' is not an identifier"},
      {"x1,x2\n1,2\n", "x3 > 0", "column 1: unknown signal 'x3'"},
      {"x1,x2\n1,2\n", "F[0,1](x1 > 0", "column 14: expected ')'"},
  };
  for (const Bad& c : cases) {
    SCOPED_TRACE(c.message);
    const std::string csv = write_file(dir, "bad.csv", c.csv);
    const CommandResult r = run_dsrl("stl eval --formula '" + c.formula + "' --trace " + csv);
    EXPECT_NE(r.exit_code, 0);
    EXPECT_EQ(r.err.rfind("dsrl: error: ", 0), 0u) << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "one line: " << r.err;
  }
  const CommandResult missing = run_dsrl("stl eval --formula 'x1 > 0' --trace " + dir + "/none.csv");
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.err.find("trace file '" + dir + "/none.csv' does not exist"), std::string::npos) << missing.err;
}

// RTAMT's req/gnt trace from its step 1 on (semantics_test.cpp):
// req = [-1, -2, 5, -1], gnt = [-2, 10, 4, -1].
const char* kRtamtTrace = "req,gnt\n-1,-2\n-2,10\n5,4\n-1,-1\n";

TEST(StlCli, EvalSemanticsOption) {
  const std::string dir = make_temp_dir();
  const std::string csv = write_file(dir, "rtamt.csv", kRtamtTrace);
  const std::string formula = " --formula '(req > 0) until[0:1] (gnt > 0)' --trace " + csv;
  // rtamt at t = 0: max(gnt(0), min(gnt(1), req(0))) = max(-2, min(10, -1)) = -1;
  // paper: max(min(-2, -1), min(10, -1, -2)) = -2. Prefixes: the same on one sample (-2), then final.
  const CommandResult rtamt = run_dsrl("stl eval --semantics rtamt --prefix --json" + formula);
  ASSERT_EQ(rtamt.exit_code, 0) << rtamt.err;
  const auto r = nlohmann::json::parse(rtamt.out);
  EXPECT_EQ(r["robustness"].get<double>(), -1);
  EXPECT_EQ(r["semantics"], "rtamt");
  EXPECT_EQ(r["prefix"], nlohmann::json::parse("[-2, -1, -1, -1]"));
  const CommandResult paper = run_dsrl("stl eval --prefix --json" + formula);
  ASSERT_EQ(paper.exit_code, 0) << paper.err;
  const auto p = nlohmann::json::parse(paper.out);
  EXPECT_EQ(p["robustness"].get<double>(), -2);
  EXPECT_EQ(p["semantics"], "paper");
  EXPECT_EQ(p["prefix"], nlohmann::json::parse("[-2, -2, -2, -2]"));
  const CommandResult text = run_dsrl("stl eval --semantics rtamt" + formula);
  EXPECT_EQ(text.out, "robustness: -1 (violated)\n");
}

// RTAMT's discrete-time offline dataset (tests/python/api/test_stl_discrete_time_offline_specification.py):
// time 0..4, req = [100, -1, -2, 5, -1], gnt = [20, -2, 10, 4, -1]; and the [[time, value], ...]
// each of its tests expects from spec.evaluate (RTAMT reads a bare signal `req` as req > 0 here).
const char* kRtamtDataset = "req,gnt\n100,20\n-1,-2\n-2,10\n5,4\n-1,-1\n";

struct SignalCase {
  std::string formula;
  std::string semantics;
  std::string expected;  // RTAMT's published output, as JSON pairs
};

TEST(StlCli, EvalAllGivesRtamtsOfflineSignal) {
  const std::string dir = make_temp_dir();
  const std::string csv = write_file(dir, "rtamt.csv", kRtamtDataset);
  const SignalCase cases[] = {
      // test_historically: past time, at every step (not the value at 0 on every prefix)
      {"historically(req > 0)", "rtamt", "[[0, 100], [1, -1], [2, -2], [3, -2], [4, -2]]"},
      {"historically(req > 0)", "paper", "[[0, 100], [1, -1], [2, -2], [3, -2], [4, -2]]"},
      // test_once_1_2: an empty window at step 0 is -inf
      {"once[1,2](req > 0)", "rtamt", "[[0, \"-inf\"], [1, 100], [2, 100], [3, -1], [4, 5]]"},
      // test_historically_1_2
      {"historically[1,2](req > 0)", "rtamt", "[[0, \"inf\"], [1, 100], [2, -1], [3, -2], [4, -2]]"},
      // test_since: RTAMT's semantics; the paper's Eq. 5 also reads req at the step gnt is read
      // (by hand: S(t) = min(req(t), max(gnt(t), S(t-1))) = [20, -1, -2, 4, -1])
      {"(req > 0) since (gnt > 0)", "rtamt", "[[0, 20], [1, -1], [2, 10], [3, 5], [4, -1]]"},
      {"(req > 0) since (gnt > 0)", "paper", "[[0, 20], [1, -1], [2, -2], [3, 4], [4, -1]]"},
      // future operators: test_eventually_0_1, test_always_0_1, test_until_0_1
      {"eventually[0,1](req > 0)", "rtamt", "[[0, 100], [1, -1], [2, 5], [3, 5], [4, -1]]"},
      {"always[0,1](req > 0)", "paper", "[[0, -1], [1, -2], [2, -2], [3, -1], [4, -1]]"},
      {"(req > 0) until[0,1] (gnt > 0)", "rtamt", "[[0, 20], [1, -1], [2, 10], [3, 4], [4, -1]]"},
      // test_previous, test_rise
      {"prev(req > 0)", "rtamt", "[[0, \"inf\"], [1, 100], [2, -1], [3, -2], [4, 5]]"},
      {"rise(req > 0)", "rtamt", "[[0, 100], [1, -100], [2, -2], [3, 2], [4, -5]]"},
  };
  for (const SignalCase& c : cases) {
    SCOPED_TRACE(c.formula + " under " + c.semantics);
    const std::string args = "stl eval --formula '" + c.formula + "' --trace " + csv + " --semantics " + c.semantics + " --all";
    const CommandResult json = run_dsrl(args + " --json");
    ASSERT_EQ(json.exit_code, 0) << json.err;
    const auto j = nlohmann::json::parse(json.out);
    EXPECT_EQ(j["signal"], nlohmann::json::parse(c.expected)) << j["signal"].dump();
    EXPECT_EQ(j["robustness"], j["signal"][0][1]);  // rho at 0 is the signal's first value

    // The CSV holds the same numbers, one step a row.
    const CommandResult text = run_dsrl(args);
    ASSERT_EQ(text.exit_code, 0) << text.err;
    std::string csv_expected = "step,robustness\n";
    for (const auto& pair : nlohmann::json::parse(c.expected)) {
      const auto& v = pair[1];
      std::ostringstream value;
      if (v.is_string()) {
        value << v.get<std::string>();
      } else {
        value << v.get<double>();
      }
      csv_expected += std::to_string(pair[0].get<int>()) + "," + value.str() + "\n";
    }
    EXPECT_EQ(text.out, csv_expected);
  }
}

TEST(StlCli, EvalAllWithPrefixAndACutWindow) {
  const std::string dir = make_temp_dir();
  const std::string csv = write_file(dir, "rtamt.csv", kRtamtDataset);
  // F[0,1] at step 4 sees step 4 alone (cut): req(4) = -1. The prefix column is the online
  // monitor's value at 0 on s_0..s_t: 100 from the first sample on.
  const CommandResult r = run_dsrl("stl eval --formula 'F[0,1](req > 0)' --trace " + csv + " --all --prefix");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, "step,robustness,prefix\n0,100,100\n1,-1,100\n2,5,100\n3,5,100\n4,-1,100\n");
  EXPECT_NE(r.err.find("the windows of steps 4..4 run past the trace's end and were cut"), std::string::npos)
      << r.err;
}

TEST(StlCli, EvalBoundsInTimeUnits) {
  const std::string dir = make_temp_dir();
  const std::string csv = write_file(dir, "rtamt.csv", kRtamtTrace);
  // 0.2 s at 100 ms is 2 steps; req + 3 = [2, 1, 8, 2]: min over steps 0..2 = 1
  const CommandResult r =
      run_dsrl("stl eval --formula 'always[0:0.2s](req > -3)' --period 100ms --json --trace " + csv);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["formula"], "G[0,2](req > -3)");
  EXPECT_EQ(j["robustness"].get<double>(), 1);
  const CommandResult none = run_dsrl("stl eval --formula 'always[0:0.2s](req > -3)' --trace " + csv);
  EXPECT_NE(none.exit_code, 0);
  EXPECT_NE(none.err.find("column 10: interval bound '0.2s' is a duration: converting it to steps needs "
                          "the sampling period, and none was given"),
            std::string::npos)
      << none.err;
}

TEST(StlCli, BadSemanticsOrPeriodFailWithOneLine) {
  const std::string dir = make_temp_dir();
  const std::string csv = write_file(dir, "rtamt.csv", kRtamtTrace);
  const struct {
    std::string args;
    std::string message;
  } cases[] = {
      {"stl eval --formula 'req > 0' --semantics RTAMT --trace " + csv,
       "semantics 'RTAMT' is not one of: paper, rtamt"},
      {"stl eval --formula 'req > 0' --period 1h --trace " + csv, "--period: '1h' is not a duration"},
      {"stl eval --formula 'F[0:1s](req > 0)' --period 0.3 --trace " + csv,
       "interval bound '1s' is not a whole number of sampling periods (0.3 s)"},
      {"stl check --formula 'req > 0' --signals req --semantics both", "semantics 'both' is not one of"},
      {"stl check --formula 'req > 0' --signals req --period -1", "--period: '-1' is not a duration"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.args);
    const CommandResult r = run_dsrl(c.args);
    EXPECT_NE(r.exit_code, 0);
    EXPECT_EQ(r.err.rfind("dsrl: error: ", 0), 0u) << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "one line: " << r.err;
  }
}

TEST(StlCli, CheckReadsRtamtSyntax) {
  const CommandResult r = run_dsrl(
      "stl check --formula 'historically[0:1s](req >= 3 -> once[0.5s:1s] gnt >= 3) and prev req == 0' "
      "--signals req,gnt --period 0.5 --semantics rtamt");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out,
            "formula: historically[0,2](req >= 3 -> once[1,2](gnt >= 3)) & prev(req == 0)\n"
            "horizon: 0\nsemantics: rtamt\n");
  const CommandResult j =
      run_dsrl("stl check --formula '(req > 0) since (gnt > 0)' --signals req,gnt --json");
  ASSERT_EQ(j.exit_code, 0) << j.err;
  const auto out = nlohmann::json::parse(j.out);
  EXPECT_EQ(out["formula"], "(req > 0) since (gnt > 0)");
  EXPECT_EQ(out["semantics"], "paper");
}

TEST(StlCli, CheckPrintsCanonicalFormAndHorizon) {
  const CommandResult r =
      run_dsrl("stl check --formula 'always[0:2](eventually[0:1](x1>1.5)) and x3<1' --signals x1,x2,x3");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, "formula: G[0,2](F[0,1](x1 > 1.5)) & x3 < 1\nhorizon: 3\n");
  const CommandResult j = run_dsrl("stl check --formula '(x2 < 1) U[1,3] (x1 > 2.5)' --signals x1,x2 --json");
  ASSERT_EQ(j.exit_code, 0) << j.err;
  const auto out = nlohmann::json::parse(j.out);
  EXPECT_EQ(out["formula"], "(x2 < 1) U[1,3] (x1 > 2.5)");
  EXPECT_EQ(out["horizon"].get<int>(), 3);
}

TEST(StlCli, CheckAgainstATask) {
  const CommandResult r = run_dsrl("stl check --formula 'F[1,15](x3 > 0)' --task dcmotor");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, "formula: F[1,15](x3 > 0)\nhorizon: 15\n");
  const CommandResult bad = run_dsrl("stl check --formula 'x4 > 0' --task dcmotor");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.err.find("unknown signal 'x4' (signals: x1, x2, x3)"), std::string::npos) << bad.err;
  const CommandResult own = run_dsrl("stl check --task dcmotor --deadline 20 --json");
  ASSERT_EQ(own.exit_code, 0) << own.err;
  EXPECT_EQ(nlohmann::json::parse(own.out)["horizon"].get<int>(), 20);
}

TEST(StlCli, CheckReportsParseErrorsWithTheColumn) {
  const CommandResult r = run_dsrl("stl check --formula 'F[2,1](x1 > 0)' --signals x1");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("column 2: interval [2,1] is empty"), std::string::npos) << r.err;
  const CommandResult none = run_dsrl("stl check --formula 'x1 > 0'");
  EXPECT_NE(none.exit_code, 0);
  EXPECT_NE(none.err.find("give --signals or --task"), std::string::npos) << none.err;
}

}  // namespace
}  // namespace dsrl::testing
