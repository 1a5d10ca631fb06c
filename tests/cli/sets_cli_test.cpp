// The sets users write (a ball over chosen coordinates, a polytope, an expression set) through the
// binary, on the car-like task of docs/examples/unicycle.toml: written exactly, printed back
// unchanged, bracketed by `dsrl optimal` and bounded by `dsrl unreachable` without an abort.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>
#include <string>

#include "cli/cli_harness.h"

namespace dsrl::testing {
namespace {

const std::string kUnicycle = std::string(DSRL_SOURCE_DIR) + "/docs/examples/unicycle.toml";

TEST(SetsCli, TheCarLikeTaskIsWrittenExactlyAndPrintsBackUnchanged) {
  const CommandResult shown = run_dsrl("task show " + kUnicycle);
  ASSERT_EQ(shown.exit_code, 0) << shown.err;
  EXPECT_NE(shown.out.find("[target]\ndims = [1, 2]\ncenter = [4, 0]\nradius = 0.5\n"), std::string::npos)
      << shown.out;
  EXPECT_NE(shown.out.find("expr = \"(x1 - 3)^2 + (x2 + 1.2)^2 - 0.16\"\n"), std::string::npos) << shown.out;
  EXPECT_NE(shown.out.find("A = [[0, -1, 0], [-1, 0, 0], [1, 0, 0]]\nb = [-2, -1, 3]\n"), std::string::npos)
      << shown.out;
  // The derived spec: the obstacle is a disc in (x1, x2), whatever the heading.
  EXPECT_NE(shown.out.find("F[1,{T}](sqrt((x1 - 4)^2 + x2^2) <= 0.5) & G[1,{T}](sqrt((x1 - 2)^2 + x2^2) > 0.6) & "
                           "G[1,{T}](((x1 - 3)^2 + (x2 + 1.2)^2 - 0.16) > 0) & G[1,{T}](-x2 > -2 | -x1 > -1 | x1 > 3)"),
            std::string::npos)
      << shown.out;
  const std::string dir = make_temp_dir();
  std::ofstream(dir + "/again.toml") << shown.out;
  const CommandResult again = run_dsrl("task show " + dir + "/again.toml");
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(again.out, shown.out);
}

TEST(SetsCli, OptimalBracketsTheCarLikeTask) {
  const CommandResult r =
      run_dsrl("optimal --task " + kUnicycle + " --points 6 --seed 1 --max-starts 4 --max-iterations 60 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const double lo = j.at("p_star_lo"), hi = j.at("p_star_hi");
  EXPECT_GE(lo, 0.0);
  EXPECT_LE(lo, hi);
  EXPECT_LE(hi, 1.0);
  // From every initial state the disc can be reached around the obstacle within 7 s at speed 1:
  // the witness search finds some of them.
  EXPECT_GT(lo, 0.0);
}

TEST(SetsCli, UnreachableRunsOnTheCarLikeTask) {
  const CommandResult r = run_dsrl("unreachable --task " + kUnicycle + " --points 2 --seed 1 --max-pieces 4 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j.contains("p_star_hi")) << r.out;
}

}  // namespace
}  // namespace dsrl::testing
