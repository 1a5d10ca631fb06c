#include "property_generator.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "dsrl/core/toml.h"

namespace dsrl::testing {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Draws choose among a fixed list: the generator is the only source of randomness.
class Draw {
 public:
  explicit Draw(Rng& rng) : rng_(rng) {}
  double uniform(double lo, double hi) { return rng_.uniform(lo, hi); }
  int integer(int lo, int hi) { return lo + static_cast<int>(rng_.uniform_index(static_cast<std::uint64_t>(hi - lo + 1))); }
  bool chance(double p) { return rng_.uniform() < p; }
  template <class T>
  const T& pick(const std::vector<T>& items) {
    return items[rng_.uniform_index(items.size())];
  }

 private:
  Rng& rng_;
};

// Shortest text that TOML reads back to the same double (inf and -inf included).
std::string num(double value) { return fmt::format("{}", value); }

std::string vec(const std::vector<double>& values) {
  std::vector<std::string> items;
  for (double v : values) items.push_back(num(v));
  return fmt::format("[{}]", fmt::join(items, ", "));
}

struct Space {
  int n = 0;
  double scale = 1.0;
  std::vector<double> low, high;  // the initial box
  std::vector<double> center() const {
    std::vector<double> c(low.size());
    for (std::size_t i = 0; i < c.size(); ++i) c[i] = 0.5 * (low[i] + high[i]);
    return c;
  }
};

// A ball, box (some bounds infinite) or half-space near the initial box, as TOML lines.
std::string region(Draw& d, const Space& s) {
  const std::vector<double> c = s.center();
  const int form = d.integer(0, 2);
  if (form == 0) {
    std::vector<double> center(c.size());
    for (int i = 0; i < s.n; ++i) center[i] = c[i] + d.uniform(-3.0, 3.0) * s.scale;
    const double radius = d.pick<double>({1e-3, 0.05, 0.3, 1.0, 5.0}) * s.scale;
    return fmt::format("center = {}\nradius = {}\n", vec(center), num(radius));
  }
  if (form == 1) {
    std::vector<double> low(c.size()), high(c.size());
    bool finite = false;
    for (int i = 0; i < s.n; ++i) {
      const double mid = c[i] + d.uniform(-3.0, 3.0) * s.scale;
      const double half = d.chance(0.1) ? 0.0 : d.uniform(0.01, 2.0) * s.scale;
      low[i] = d.chance(0.3) ? -kInf : mid - half;
      high[i] = d.chance(0.3) ? kInf : mid + half;
      finite = finite || std::isfinite(low[i]) || std::isfinite(high[i]);
    }
    if (!finite) {
      const int i = d.integer(0, s.n - 1);
      low[i] = c[i] + d.uniform(-2.0, 2.0) * s.scale;
    }
    return fmt::format("low = {}\nhigh = {}\n", vec(low), vec(high));
  }
  std::vector<double> a(c.size(), 0.0);
  bool nonzero = false;
  for (int i = 0; i < s.n; ++i) {
    if (d.chance(0.4)) continue;
    a[i] = d.pick<double>({-2.0, -1.0, -0.5, 0.5, 1.0, 3.0, 1e3, 1e-3});
    nonzero = true;
  }
  if (!nonzero) a[d.integer(0, s.n - 1)] = 1.0;
  double at = 0.0;
  for (int i = 0; i < s.n; ++i) at += a[i] * c[i];
  const double b = at + d.uniform(-3.0, 3.0) * s.scale;
  return fmt::format("a = {}\nb = {}\n", vec(a), num(b));
}

// A right-hand side over x1..xn and u1..um, using what muparser reads.
std::string expression(Draw& d, int n, int m) {
  auto x = [&] { return fmt::format("x{}", d.integer(1, n)); };
  auto u = [&] { return fmt::format("u{}", d.integer(1, m)); };
  const int terms = d.integer(1, 3);
  std::string text;
  for (int t = 0; t < terms; ++t) {
    std::string atom;
    switch (d.integer(0, 11)) {
      case 0: case 1: atom = x(); break;
      case 2: case 3: atom = u(); break;
      case 4: atom = fmt::format("sin({})", x()); break;
      case 5: atom = fmt::format("cos({})", x()); break;
      case 6: atom = fmt::format("{}*{}", x(), x()); break;
      case 7: atom = fmt::format("tanh({})", x()); break;
      case 8: atom = fmt::format("{}^2", x()); break;
      case 9: atom = fmt::format("{}/(1 + {}^2)", x(), x()); break;
      case 10: atom = fmt::format("exp(-{}^2)", x()); break;
      default: atom = d.chance(0.5) ? fmt::format("min({}, 1)", x()) : fmt::format("sqrt(abs({}))", x());
    }
    const double coefficient = d.pick<double>({-2.0, -1.0, -0.3, 0.5, 1.0, 4.0});
    text += fmt::format("{}{}*{}", t == 0 ? "" : " + ", num(coefficient), atom);
  }
  if (d.chance(0.2)) text += " + 0.1";
  return text;
}

}  // namespace

GeneratedTask generate_task(Rng& rng) {
  Draw d(rng);
  GeneratedTask out;
  const int plant_kind = d.pick<int>({0, 0, 0, 0, 1, 1, 1, 1, 2, 3});  // linear, ode, pendulum, chain
  Space s;
  int m = 1;
  if (plant_kind == 2) {
    s.n = 2;
  } else if (plant_kind == 3) {
    s.n = 1;
  } else {
    // Now and then more states than any built-in task has (stack buffers end somewhere).
    s.n = d.chance(0.03) ? d.integer(7, 20) : d.integer(1, 6);
    m = d.integer(1, 3);
  }
  s.scale = plant_kind >= 2 ? 1.0 : d.pick<double>({1e-4, 1e-2, 1.0, 1.0, 1.0, 1e2, 1e4});
  const bool discrete = plant_kind == 3 ? d.chance(0.7) : d.chance(0.25);

  std::string text;
  const std::vector<std::string> names = {"gen", "task with spaces", "t\\u00fcr", "a\\\"b", "x"};
  text += fmt::format("name = \"{}\"\n", d.pick(names));
  if (d.chance(0.3)) text += "description = \"generated by the property harness\"\n";
  if (plant_kind < 2) {
    text += fmt::format("dt = {}\n", num(d.pick<double>({1e-3, 0.01, 0.05, 0.1, 0.5, 1.0, 2.0})));
  } else if (d.chance(0.5)) {
    text += fmt::format("dt = {}\n", plant_kind == 2 ? "0.05" : "1");
  }
  const int deadline = d.chance(0.05) ? d.integer(40, 80) : d.integer(1, 20);
  text += fmt::format("deadline = {}\n", deadline);
  if (d.chance(0.3)) text += fmt::format("deadlines = [{}, {}]\n", d.integer(1, 20), deadline);

  // The initial box first: sets are placed around it.
  for (int i = 0; i < s.n; ++i) {
    const double mid = d.uniform(-2.0, 2.0) * s.scale;
    const double half = d.chance(0.1) ? 0.0 : d.uniform(0.01, 1.0) * s.scale;
    s.low.push_back(plant_kind == 3 ? 0.0 : mid - half);
    s.high.push_back(plant_kind == 3 ? 0.0 : mid + half);
  }

  if (d.chance(0.2)) {
    const int i = d.integer(1, s.n);
    const std::vector<std::string> specs = {
        fmt::format("F[1,{{T}}](x{} <= {})", i, num(s.center()[i - 1])),
        fmt::format("G[0,{{T}}](abs(x{}) < {}) & F[1,{{T}}](x{} > 0)", i, num(10 * s.scale), i),
        fmt::format("F[0,3](x{} > {}) | G[1,2](x{} < 1e9)", i, num(s.low[i - 1]), i)};
    text += fmt::format("spec = {}\n", toml_string(d.pick(specs)));
  }

  text += "\n[plant]\n";
  if (plant_kind == 0) {
    const double magnitude = d.pick<double>({0.0, 0.1, 1.0, 1.0, 5.0});
    std::vector<std::string> rows_a, rows_b;
    for (int i = 0; i < s.n; ++i) {
      std::vector<double> a(s.n), b(m);
      for (double& v : a) v = d.chance(0.5) ? 0.0 : std::round(d.uniform(-1.0, 1.0) * magnitude * 100) / 100;
      if (i + 1 < s.n && d.chance(0.5)) a[i + 1] = 1.0;  // integrator chains
      for (double& v : b) v = d.chance(0.3) ? 0.0 : std::round(d.uniform(-2.0, 2.0) * 100) / 100;
      rows_a.push_back(vec(a));
      rows_b.push_back(vec(b));
    }
    text += "type = \"linear\"\n";
    if (d.chance(0.5)) text += fmt::format("time = \"{}\"\n", d.chance(0.7) ? "continuous" : "discrete");
    text += fmt::format("A = [{}]\nB = [{}]\n", fmt::join(rows_a, ", "), fmt::join(rows_b, ", "));
  } else if (plant_kind == 1) {
    std::vector<std::string> rhs;
    for (int i = 0; i < s.n; ++i) rhs.push_back(toml_string(expression(d, s.n, m)));
    text += fmt::format("type = \"ode\"\nrhs = [{}]\n", fmt::join(rhs, ", "));
    if (d.chance(0.5)) text += fmt::format("substeps = {}\n", d.integer(1, 6));
  } else if (plant_kind == 2) {
    text += "type = \"pendulum\"\n";
  } else {
    text += fmt::format("type = \"chain\"\nlength = {}\n", d.integer(1, 5));
  }

  text += "\n[actions]\n";
  std::vector<std::vector<double>> inputs;
  if (discrete) {
    const int count = d.integer(1, 4);
    std::vector<std::string> items;
    for (int k = 0; k < count; ++k) {
      std::vector<double> a(m);
      for (double& v : a) v = plant_kind == 3 ? static_cast<double>(k % 2) : std::round(d.uniform(-2.0, 2.0) * 10) / 10;
      items.push_back(vec(a));
      inputs.push_back(a);
    }
    text += fmt::format("set = [{}]\n", fmt::join(items, ", "));
  } else {
    std::vector<double> low(m), high(m);
    for (int j = 0; j < m; ++j) {
      low[j] = -d.pick<double>({0.0, 0.1, 1.0, 2.0, 100.0});
      high[j] = d.chance(0.1) ? low[j] : d.pick<double>({0.1, 1.0, 2.0, 100.0});
    }
    text += fmt::format("low = {}\nhigh = {}\n", vec(low), vec(high));
    inputs = {low, high};
  }
  text += fmt::format("\n[initial]\nlow = {}\nhigh = {}\n", vec(s.low), vec(s.high));

  if (d.chance(0.3)) {
    const int members = d.integer(1, 3);
    for (int k = 0; k < members; ++k) text += "\n[[target]]\n" + region(d, s);
  } else {
    text += "\n[target]\n" + region(d, s);
  }
  const int unsafe = d.pick<int>({0, 0, 1, 1, 2, 3});
  for (int k = 0; k < unsafe; ++k) text += "\n[[unsafe]]\n" + region(d, s);
  if (d.chance(0.5)) {
    std::vector<double> low(s.n), high(s.n);
    for (int i = 0; i < s.n; ++i) {
      low[i] = s.low[i] - d.pick<double>({0.0, 0.5, 5.0, 1e3}) * s.scale;
      high[i] = s.high[i] + d.pick<double>({0.0, 0.5, 5.0, 1e3}) * s.scale;
    }
    text += fmt::format("\n[limits]\nlow = {}\nhigh = {}\n", vec(low), vec(high));
  }
  if (d.chance(0.15)) {
    std::vector<int> angles;
    for (int i = 1; i <= s.n; ++i) {
      if (d.chance(0.4)) angles.push_back(i);
    }
    text += fmt::format("\n[observation]\nangles = [{}]\n", fmt::join(angles, ", "));
    if (d.chance(0.5)) text += fmt::format("scale = {}\n", d.chance(0.5) ? "true" : "false");
  }

  out.toml = text;
  out.state_dim = s.n;
  out.action_dim = m;
  out.discrete = discrete;
  std::vector<std::string> x0;
  for (int i = 0; i < s.n; ++i) x0.push_back(num(d.uniform(s.low[i], s.high[i])));
  out.x0 = fmt::format("{}", fmt::join(x0, ","));
  std::vector<std::string> steps;
  for (int k = 0; k < 3; ++k) {
    std::vector<std::string> u;
    for (double v : d.pick(inputs)) u.push_back(num(v));
    steps.push_back(fmt::format("{}", fmt::join(u, ",")));
  }
  out.actions = fmt::format("{}", fmt::join(steps, ";"));
  return out;
}

}  // namespace dsrl::testing
