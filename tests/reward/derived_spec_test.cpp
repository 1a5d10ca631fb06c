// The derived STL spec of every kind of set agrees with membership: on a trace that stays at x,
// its robustness is positive exactly when x is in the target and outside every unsafe set.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "dsrl/core/random.h"
#include "dsrl/core/sets.h"
#include "dsrl/plant/plant.h"
#include "dsrl/spec/evaluate.h"
#include "dsrl/spec/parser.h"
#include "dsrl/task/task.h"

namespace dsrl::task {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// A number as the spec and muparser both read it, negatives in parentheses.
std::string term(double value) { return value < 0 ? fmt::format("({})", value) : fmt::format("{}", value); }

// A ball, a box whose bounds are each dropped with probability 0.3 (at least one kept), a
// half-space, a ball over chosen coordinates, a polytope or an expression set (a weighted
// quadratic or sup-norm level set, written as text), near the origin in `dim` dimensions.
Region random_member(Rng& rng, int dim) {
  switch (rng.uniform_index(6)) {
    case 3: {
      std::vector<int> dims;
      for (int i = 0; i < dim; ++i) {
        if (rng.uniform() < 0.6) dims.push_back(i);
      }
      if (dims.empty()) dims.push_back(dim - 1);
      Vector c(static_cast<Eigen::Index>(dims.size()));
      for (Eigen::Index k = 0; k < c.size(); ++k) c[k] = rng.uniform(-1.5, 1.5);
      return Region(CoordinateBall(dims, c, rng.uniform(0.3, 1.5), dim));
    }
    case 4: {
      const int rows = 1 + static_cast<int>(rng.uniform_index(4));
      Matrix A(rows, dim);
      Vector b(rows);
      for (int r = 0; r < rows; ++r) {
        for (int i = 0; i < dim; ++i) A(r, i) = rng.uniform() < 0.2 ? 0.0 : rng.uniform(-2, 2);
        if (A.row(r).norm() == 0) A(r, 0) = 1;
        b[r] = rng.uniform(-0.5, 1.5);
      }
      return Region(Polytope(A, b));
    }
    case 5: {
      std::vector<std::string> parts;
      const bool quadratic = rng.uniform() < 0.5;
      for (int i = 0; i < dim; ++i) {
        const std::string offset = fmt::format("(x{} - {})", i + 1, term(rng.uniform(-1.5, 1.5)));
        parts.push_back(quadratic ? fmt::format("{}*{}^2", rng.uniform(0.2, 2), offset)
                                  : fmt::format("{}*abs({})", rng.uniform(0.2, 2), offset));
      }
      std::string g = parts.front();
      for (std::size_t k = 1; k < parts.size(); ++k) g = quadratic ? g + " + " + parts[k] : fmt::format("max({}, {})", g, parts[k]);
      const std::string text = fmt::format("{} - {}", g, rng.uniform(0.1, 1.5));
      return Region(ExpressionSet(plant::parse_state_predicate(text, dim, "expr")));
    }
    case 0: {
      Vector c(dim);
      for (int i = 0; i < dim; ++i) c[i] = rng.uniform(-1.5, 1.5);
      return Region(Ball(c, rng.uniform(0.3, 1.5)));
    }
    case 1: {
      Vector low(dim), high(dim);
      do {
        for (int i = 0; i < dim; ++i) {
          low[i] = rng.uniform(-1.5, 0.5);
          high[i] = low[i] + rng.uniform(0.3, 2.0);
          if (rng.uniform() < 0.3) low[i] = -kInf;
          if (rng.uniform() < 0.3) high[i] = kInf;
        }
      } while (!low.array().isFinite().any() && !high.array().isFinite().any());
      return Region(Box::with_infinite_bounds(low, high));
    }
    default: {
      Vector a(dim);
      for (int i = 0; i < dim; ++i) a[i] = rng.uniform() < 0.2 ? 0.0 : rng.uniform(-2, 2);
      if (a.norm() == 0) a[0] = 1;
      return Region(HalfSpace(a, rng.uniform(-1, 1)));
    }
  }
}

Region random_set(Rng& rng, int dim) {
  const int members = 1 + static_cast<int>(rng.uniform_index(3));
  std::vector<Region> sets;
  for (int i = 0; i < members; ++i) sets.push_back(random_member(rng, dim));
  return Region::union_of(sets);
}

// Robustness of the derived spec at t = 0 of a trace that stays at x (T = 2).
double robustness_at(const Region& target, const std::vector<Region>& unsafe, const Vector& x) {
  const std::string raw = derived_spec(target, unsafe);
  std::string text;
  for (std::size_t i = 0; i < raw.size(); ++i) {
    if (raw.compare(i, 3, "{T}") == 0) {
      text += '2';
      i += 2;
    } else {
      text += raw[i];
    }
  }
  const int dim = static_cast<int>(x.size());
  const spec::Formula formula = spec::parse_formula(text, spec::state_signal_names(dim));
  std::vector<double> values;
  for (int t = 0; t < 3; ++t) values.insert(values.end(), x.data(), x.data() + dim);
  return spec::robustness(formula, spec::Trace(dim, values));
}

bool near_a_boundary(const Region& set, const Vector& x) {
  for (const Region& member : set.members()) {
    if (std::abs(member.signed_distance(x)) < 1e-6) return true;
  }
  return false;
}

TEST(DerivedSpecProperty, RobustnessSignIsMembership) {
  Rng rng(99);
  int positive = 0, negative = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int dim = 1 + static_cast<int>(rng.uniform_index(3));
    const Region target = random_set(rng, dim);
    std::vector<Region> unsafe;
    for (std::uint64_t i = rng.uniform_index(3); i > 0; --i) unsafe.push_back(random_set(rng, dim));
    for (int query = 0; query < 20; ++query) {
      Vector x(dim);
      for (int i = 0; i < dim; ++i) x[i] = rng.uniform(-3, 3);
      bool skip = near_a_boundary(target, x);
      for (const Region& set : unsafe) skip = skip || near_a_boundary(set, x);
      if (skip) continue;
      bool safe = true;
      for (const Region& set : unsafe) safe = safe && !set.contains(x);
      const bool deadline_safe = target.contains(x) && safe;
      const double reach_only = robustness_at(target, {}, x);
      EXPECT_EQ(reach_only > 0, target.contains(x)) << derived_spec(target, {});
      EXPECT_NE(reach_only, 0.0);
      const double rho = robustness_at(target, unsafe, x);
      EXPECT_EQ(rho > 0, deadline_safe) << derived_spec(target, unsafe);
      (rho > 0 ? positive : negative) += 1;
    }
  }
  // Both outcomes occur often enough for the check to mean something.
  EXPECT_GT(positive, 500);
  EXPECT_GT(negative, 500);
}

}  // namespace
}  // namespace dsrl::task
