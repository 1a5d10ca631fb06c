#include "dsrl/spec/monitor.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <string>
#include <vector>

#include "dsrl/core/error.h"
#include "dsrl/core/random.h"
#include "dsrl/spec/evaluate.h"
#include "dsrl/spec/parser.h"
#include "spec/random_formula.h"

// Counts heap allocations so that the tests can check update() and reset() make none.
namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace dsrl::spec {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
const std::vector<std::string> kNames = {"x", "y"};

// The trace of semantics_test.cpp:
// t:     0    1    2    3    4
// x:     1    3   -2  0.5    4
// y:     0   -1    2    2   -3
const std::vector<std::vector<double>> kRows = {{1, 0}, {3, -1}, {-2, 2}, {0.5, 2}, {4, -3}};

struct PrefixCase {
  const char* formula;
  std::vector<double> expected;  // robustness of s_0..s_t for t = 0..4, by hand
};

const PrefixCase kPrefixCases[] = {
    // x - 3.5 = [-2.5, -0.5, -5.5, -3, 0.5], 2.5 - y = [2.5, 3.5, 0.5, 0.5, 5.5]; the reward's shape.
    {"F[1,4](x > 3.5) & G[1,4](y < 2.5)", {-kInf, -0.5, -0.5, -0.5, 0.5}},
    // x - 2 = [-1, 1, -4, -1.5, 2]
    {"F[0,4](x > 2)", {-1, 1, 1, 1, 2}},
    {"G[0,4](x > 2)", {-1, -1, -4, -4, -4}},
    {"G[2,3](x > 2)", {kInf, kInf, -4, -4, -4}},
    // F[0,1] on the prefix: at the last sample only itself
    {"G[0,2](F[0,1](x > 2))", {-1, 1, -4, -1.5, -1.5}},
    // x + 3 = [4, 6, 1, 3.5, 7]; G[0,3] cut at the prefix end
    {"F[0,4](G[0,3](x > -3))", {4, 6, 1, 3.5, 7}},
    // 1 - y = [1, 2, -1, -1, 4]
    {"(y < 1) U[1,3] (x > 2)", {-kInf, 1, 1, 1, 1}},
    {"(y < 1) U[0,4] (x > 2)", {-1, 1, 1, 1, 1}},
    {"!F[1,4](x > 3.5)", {kInf, 0.5, 0.5, 0.5, -0.5}},
    {"x > 0", {1, 1, 1, 1, 1}},
};

TEST(OnlineMonitor, HandComputedPrefixes) {
  for (const PrefixCase& c : kPrefixCases) {
    SCOPED_TRACE(c.formula);
    OnlineMonitor monitor(parse_formula(c.formula, kNames));
    for (int round = 0; round < 2; ++round) {
      monitor.reset();
      for (std::size_t t = 0; t < kRows.size(); ++t) {
        EXPECT_EQ(monitor.update(kRows[t]), c.expected[t]) << "t=" << t;
        EXPECT_EQ(monitor.value(), c.expected[t]);
      }
    }
  }
}

bool same(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }

// Online prefix value == offline value of the prefix, for random formulas and traces.
void check_random(std::uint64_t seed, int formulas, int depth, int max_bound, bool nan_free) {
  Rng rng(seed);
  long finite = 0, checked = 0;
  for (int i = 0; i < formulas; ++i) {
    const Formula f = testing::random_formula(rng, depth, max_bound, nan_free);
    const int steps = 1 + testing::pick(rng, f.horizon() + 4);
    const Trace trace = testing::random_trace(rng, steps);
    const int max_length = testing::pick(rng, 2) == 0 ? 0 : steps;
    OnlineMonitor monitor(f, max_length);
    for (int round = 0; round < 2; ++round) {
      monitor.reset();
      for (int t = 0; t < steps; ++t) {
        const double online = monitor.update(trace.row(t));
        const double offline = robustness(f, testing::prefix(trace, t + 1));
        ++checked;
        if (std::isfinite(offline)) ++finite;
        if (!same(online, offline)) {
          FAIL() << to_string(f) << " on " << t + 1 << " samples (max_length " << max_length
                 << "): online " << online << ", offline " << offline;
        }
      }
    }
  }
  // Most cases must be ordinary numbers, or the comparison proves little.
  EXPECT_GT(finite, checked / 2) << finite << " finite of " << checked;
}

TEST(OnlineMonitor, MatchesOfflineOnRandomFormulas) { check_random(1, 4000, 4, 4, false); }
TEST(OnlineMonitor, MatchesOfflineOnDeepTemporalNesting) { check_random(2, 1500, 6, 3, true); }
TEST(OnlineMonitor, MatchesOfflineWithWideWindows) { check_random(3, 500, 3, 12, true); }

TEST(OnlineMonitor, ValueIsFinalAfterTheHorizon) {
  OnlineMonitor monitor(parse_formula("F[0,2](x > 2)", kNames));
  for (const auto& row : kRows) monitor.update(row);
  EXPECT_EQ(monitor.value(), 1);  // max(-1, 1, -4): samples 3 and 4 lie past the horizon
  EXPECT_EQ(monitor.length(), 5);
  EXPECT_EQ(monitor.horizon(), 2);
}

TEST(OnlineMonitor, UpdateAndResetDoNotAllocate) {
  const Formula f = parse_formula(
      "F[1,50](sqrt((x - 1.57)^2 + y^2) < 0.5) & G[1,50](sqrt((x - 0.78)^2 + y^2) > 0.2) & "
      "G[0,10](F[0,5](x > 0) | (y < 1) U[0,3] (x > 1))",
      kNames);
  OnlineMonitor monitor(f, 100);
  const std::vector<double> sample = {0.3, -0.2};
  const long before = g_allocations.load();
  double sum = 0;
  for (int episode = 0; episode < 5; ++episode) {
    monitor.reset();
    for (int t = 0; t < 100; ++t) sum += monitor.update(sample);
  }
  const long after = g_allocations.load();
  EXPECT_EQ(after, before);
  EXPECT_FALSE(std::isnan(sum));
}

TEST(OnlineMonitor, ChecksItsArguments) {
  const Formula f = parse_formula("F[0,3](y > 0)", kNames);
  EXPECT_THROW(OnlineMonitor(f, -1), InvalidArgument);
  OnlineMonitor monitor(f, 2);
  EXPECT_THROW(monitor.value(), InvalidArgument);
  const std::vector<double> short_sample = {1.0};
  EXPECT_THROW(monitor.update(short_sample), InvalidArgument);
  monitor.update(kRows[0]);
  monitor.update(kRows[1]);
  EXPECT_THROW(monitor.update(kRows[2]), InvalidArgument);  // longer than max_length
  monitor.reset();
  EXPECT_EQ(monitor.update(kRows[2]), 2);
}

TEST(OnlineMonitor, HugeHorizonNeedsAMaxLength) {
  const Formula f = parse_formula("G[0,900000000](F[0,90000000](x > 0))", kNames);
  EXPECT_THROW(OnlineMonitor{f}, InvalidArgument);
  OnlineMonitor monitor(f, 4);
  for (int t = 0; t < 4; ++t) monitor.update(kRows[static_cast<std::size_t>(t)]);
  EXPECT_EQ(monitor.value(), 0.5);  // F on the prefix: suffix maxima [3, 3, 0.5, 0.5]; min
}

TEST(OnlineMonitor, CopiesAreIndependent) {
  OnlineMonitor a(parse_formula("G[0,4](x > 0)", kNames));
  a.update(kRows[0]);
  OnlineMonitor b = a;
  b.update(kRows[2]);
  EXPECT_EQ(a.value(), 1);
  EXPECT_EQ(b.value(), -2);
  a.update(kRows[1]);
  EXPECT_EQ(a.value(), 1);
}

}  // namespace
}  // namespace dsrl::spec
