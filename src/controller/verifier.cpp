#include "dsrl/controller/verifier.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "dsrl/core/error.h"

namespace dsrl::controller {

namespace {

std::string real(double x) { return fmt::format("{}", x); }

/// A number for POLAR's expression parser (Flow*'s): the shortest text that reads back as x, in
/// positional notation (no exponent, which not every expression lexer takes).
std::string expression_number(double x) {
  const std::string shortest = real(x);
  if (shortest.find_first_of("eE") == std::string::npos) return shortest;
  for (int digits = 0; digits <= 1100; ++digits) {
    std::string text = fmt::format("{:.{}f}", x, digits);
    if (std::strtod(text.c_str(), nullptr) == x) return text;
  }
  return fmt::format("{:.1100f}", x);
}

/// sum_j c_j * name_j with signs written as binary operators (some ODE parsers reject "+ -").
void add_terms(std::string& out, const Eigen::Ref<const Vector>& coefficients, const char* name) {
  for (Eigen::Index j = 0; j < coefficients.size(); ++j) {
    const double c = coefficients[j];
    if (c == 0.0) continue;
    const std::string term = fmt::format("{} * {}{}", expression_number(std::abs(c)), name, j + 1);
    if (out.empty()) {
      out = c < 0 ? "-" + term : term;
    } else {
      out += (c < 0 ? " - " : " + ") + term;
    }
  }
}

std::vector<std::string> linear_rhs(const Matrix& A, const Matrix& B) {
  std::vector<std::string> rhs;
  for (Eigen::Index i = 0; i < A.rows(); ++i) {
    std::string expression;
    add_terms(expression, A.row(i).transpose(), "x");
    add_terms(expression, B.row(i).transpose(), "u");
    rhs.push_back(expression.empty() ? "0" : expression);
  }
  return rhs;
}

/// The right-hand sides x' = f(x, u), or none, with the reason in *why.
std::vector<std::string> ode_rhs(const task::Task& task, std::string* why) {
  const plant::Plant& p = task.plant();
  if (const auto* linear = dynamic_cast<const plant::LinearPlant*>(&p)) {
    if (linear->time() == plant::LinearPlant::Time::continuous) return linear_rhs(linear->A(), linear->B());
    *why = "a discrete-time linear plant";
    return {};
  }
  if (dynamic_cast<const plant::AttitudePlant*>(&p) != nullptr) return plant::AttitudePlant::rhs_expressions();
  if (const auto* expr = dynamic_cast<const plant::ExpressionOdePlant*>(&p)) return expr->expressions();
  *why = fmt::format("a '{}' plant", p.kind());
  return {};
}

std::vector<std::string> names(const char* prefix, int n) {
  std::vector<std::string> out;
  for (int i = 1; i <= n; ++i) out.push_back(fmt::format("{}{}", prefix, i));
  return out;
}

/// "lo:hi" per coordinate; infinite bounds as "-inf" and "inf" (text, never JSON's null).
std::vector<std::string> intervals(const Box& box) {
  std::vector<std::string> out;
  for (int i = 0; i < box.dim(); ++i) out.push_back(fmt::format("{}:{}", real(box.low()[i]), real(box.high()[i])));
  return out;
}

std::vector<double> values(const Vector& v) { return {v.data(), v.data() + v.size()}; }

nlohmann::json region_json(const Region& r) {
  switch (r.kind()) {
    case Region::Kind::ball:
      return {{"ball", {{"center", values(r.ball().center())}, {"radius", r.ball().radius()}}}};
    case Region::Kind::box: return {{"box", intervals(r.box())}};
    case Region::Kind::half_space:
      return {{"half_space", {{"a", values(r.half_space().a())}, {"b", r.half_space().b()}}}};
    case Region::Kind::coordinate_ball: {
      std::vector<int> dims;
      for (int i : r.coordinate_ball().dims()) dims.push_back(i + 1);
      return {{"coordinate_ball",
               {{"dims", dims}, {"center", values(r.coordinate_ball().center())}, {"radius", r.coordinate_ball().radius()}}}};
    }
    case Region::Kind::polytope: {
      nlohmann::json rows = nlohmann::json::array();
      for (Eigen::Index i = 0; i < r.polytope().A().rows(); ++i) rows.push_back(values(r.polytope().A().row(i).transpose()));
      return {{"polytope", {{"A", rows}, {"b", values(r.polytope().b())}}}};
    }
    case Region::Kind::expression: return {{"expression", {{"expr", r.expression().text()}, {"set", "expr <= 0"}}}};
    case Region::Kind::set_union: break;
  }
  nlohmann::json members = nlohmann::json::array();
  for (const Region& m : r.members()) members.push_back(region_json(m));
  return {{"union", members}};
}

std::string describe_region(const Region& r) {
  switch (r.kind()) {
    case Region::Kind::ball:
      return fmt::format("ball ||x - c|| <= {} with c = [{}]", real(r.ball().radius()),
                         fmt::join(values(r.ball().center()), ", "));
    case Region::Kind::box:
      return fmt::format("box [{}]{}", fmt::join(intervals(r.box()), ", "),
                         r.box().is_bounded() ? "" : " (unbounded where a bound is inf)");
    case Region::Kind::half_space:
      return fmt::format("half-space a.x <= {} with a = [{}]", real(r.half_space().b()),
                         fmt::join(values(r.half_space().a()), ", "));
    case Region::Kind::coordinate_ball: {
      std::vector<std::string> dims;
      for (int i : r.coordinate_ball().dims()) dims.push_back(fmt::format("x{}", i + 1));
      return fmt::format("ball over ({}): ||({}) - c|| <= {} with c = [{}], any other coordinates",
                         fmt::join(dims, ", "), fmt::join(dims, ", "), real(r.coordinate_ball().radius()),
                         fmt::join(values(r.coordinate_ball().center()), ", "));
    }
    case Region::Kind::polytope: {
      std::vector<std::string> rows;
      for (Eigen::Index i = 0; i < r.polytope().A().rows(); ++i)
        rows.push_back(fmt::format("[{}]", fmt::join(values(r.polytope().A().row(i).transpose()), ", ")));
      return fmt::format("polytope A x <= b with A = [{}], b = [{}]", fmt::join(rows, ", "),
                         fmt::join(values(r.polytope().b()), ", "));
    }
    case Region::Kind::expression: return fmt::format("expression set {} <= 0", r.expression().text());
    case Region::Kind::set_union: break;
  }
  std::vector<std::string> members;
  for (const Region& m : r.members()) members.push_back(describe_region(m));
  return fmt::format("union of {} sets: {}", members.size(), fmt::join(members, "; or "));
}

std::string matrix_text(const char* name, const Matrix& m) {
  std::string out = fmt::format("{} ({} x {}) =\n", name, m.rows(), m.cols());
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    std::vector<std::string> row;
    for (Eigen::Index j = 0; j < m.cols(); ++j) row.push_back(real(m(i, j)));
    out += fmt::format("  [{}]\n", fmt::join(row, ", "));
  }
  return out;
}

/// (x_i - c) with the sign of c folded in: "x1", "x1 - 0.5", "x1 + 0.5".
std::string shifted(int i, double c) {
  if (c == 0.0) return fmt::format("x{}", i + 1);
  return fmt::format("x{} {} {}", i + 1, c < 0 ? "+" : "-", expression_number(std::abs(c)));
}

/// The constraint g(x) <= 0 that holds exactly outside the (closed) set r, up to its boundary,
/// or nothing when the outside is not one constraint.
std::optional<std::string> outside_constraint(const Region& r) {
  switch (r.kind()) {
    case Region::Kind::ball: {
      // r^2 - sum (x_i - c_i)^2 <= 0
      std::string g = expression_number(r.ball().radius() * r.ball().radius());
      for (int i = 0; i < r.dim(); ++i) {
        const std::string d = shifted(i, r.ball().center()[i]);
        const bool bare = r.ball().center()[i] == 0.0;
        g += bare ? fmt::format(" - {0} * {0}", d) : fmt::format(" - ({0}) * ({0})", d);
      }
      return g;
    }
    case Region::Kind::half_space: {
      // a.x <= b is unsafe: b - a.x <= 0
      std::string g = expression_number(r.half_space().b());
      add_terms(g, -r.half_space().a(), "x");
      return g;
    }
    case Region::Kind::box: {
      const Box& box = r.box();
      int faces = 0;
      std::string g;
      for (int i = 0; i < box.dim(); ++i) {
        if (std::isfinite(box.low()[i])) {
          ++faces;
          g = shifted(i, box.low()[i]);  // x_i >= low is unsafe: x_i - low <= 0
        }
        if (std::isfinite(box.high()[i])) {
          ++faces;
          g = fmt::format("{} - x{}", expression_number(box.high()[i]), i + 1);  // x_i <= high
        }
      }
      if (faces == 1) return g;
      return std::nullopt;
    }
    case Region::Kind::coordinate_ball: {
      const CoordinateBall& ball = r.coordinate_ball();
      std::string g = expression_number(ball.radius() * ball.radius());
      for (std::size_t k = 0; k < ball.dims().size(); ++k) {
        const double c = ball.center()[static_cast<Eigen::Index>(k)];
        const std::string d = shifted(ball.dims()[k], c);
        g += c == 0.0 ? fmt::format(" - {0} * {0}", d) : fmt::format(" - ({0}) * ({0})", d);
      }
      return g;
    }
    case Region::Kind::polytope: {
      // One row is a half-space; the outside of several rows is a disjunction, not a constraint.
      const Polytope& p = r.polytope();
      if (p.A().rows() != 1) return std::nullopt;
      std::string g = expression_number(p.b()[0]);
      add_terms(g, -Vector(p.A().row(0).transpose()), "x");
      return g;
    }
    // The expression's own syntax is muparser's; Flow*'s parser is not known to read it alike.
    case Region::Kind::expression: return std::nullopt;
    case Region::Kind::set_union: break;
  }
  DSRL_ASSERT(false);
  return std::nullopt;
}

const char* polar_approximations[] = {"Berns", "Taylor", "Mix"};
const char* polar_remainders[] = {"Concrete", "Symbolic"};

}  // namespace

std::string polar_system_json(const task::Task& task, std::string_view network_file) {
  require(!network_file.empty(), "POLAR system file: no network file to name");
  std::string why;
  const std::vector<std::string> rhs = ode_rhs(task, &why);
  require(!rhs.empty(), "task '{}' has {}, which POLAR's system file (an ODE) cannot express",
          task.name(), why);
  nlohmann::json dynamics;
  dynamics["state_name_list"] = names("x", task.state_dim());
  dynamics["control_name_list"] = names("u", task.actions().dim());
  dynamics["ode_list"] = rhs;
  dynamics["control_stepsize"] = task.dt();
  nlohmann::json j;
  j["dynamics"] = std::move(dynamics);
  j["neural_network"] = std::string(network_file);
  return j.dump(2) + "\n";
}

PolarSafeSet polar_safe_set(const task::Task& task) {
  PolarSafeSet out;
  for (std::size_t k = 0; k < task.unsafe().size(); ++k) {
    // Outside a union is outside each member: a member that gives no constraint is left out alone.
    const std::span<const Region> members = task.unsafe()[k].members();
    for (std::size_t m = 0; m < members.size(); ++m) {
      if (std::optional<std::string> g = outside_constraint(members[m])) {
        out.constraints.push_back(std::move(*g));
      } else {
        out.left_out.push_back(members.size() == 1
                                   ? fmt::format("unsafe set {}: {}", k + 1, describe_region(members[m]))
                                   : fmt::format("unsafe set {} (member {} of its union): {}", k + 1,
                                                 m + 1, describe_region(members[m])));
      }
    }
  }
  if (task.state_limit()) {
    const Box& limit = *task.state_limit();
    for (int i = 0; i < limit.dim(); ++i) {
      if (std::isfinite(limit.low()[i])) {
        out.constraints.push_back(fmt::format("{} - x{}", expression_number(limit.low()[i]), i + 1));
      }
      if (std::isfinite(limit.high()[i])) out.constraints.push_back(shifted(i, limit.high()[i]));
    }
  }
  return out;
}

std::string polar_specification_json(const task::Task& task, int deadline) {
  require(deadline >= 1, "deadline must be >= 1 (got {})", deadline);
  const PolarSafeSet safe = polar_safe_set(task);
  nlohmann::json j;
  j["init"] = intervals(task.initial());
  j["time_steps"] = deadline;
  j["safe_set"] = safe.constraints;
  j["safe_set_leaves_out"] = safe.left_out;
  j["target"] = region_json(task.target());
  j["unsafe_sets"] = nlohmann::json::array();
  for (const Region& r : task.unsafe()) j["unsafe_sets"].push_back(region_json(r));
  if (task.state_limit()) j["state_limit"] = intervals(*task.state_limit());
  j["spec"] = task.spec(deadline);
  j["dt"] = task.dt();
  return j.dump(2) + "\n";
}

std::string polar_settings_json(const task::Task& task, const PolarSettings& s) {
  require(s.taylor_order >= 1 && s.bernstein_order >= 1 && s.partition_num >= 1 &&
              s.symbolic_queue_size >= 1,
          "POLAR settings: taylor_order, bernstein_order, partition_num and symbolic_queue_size "
          "must be >= 1");
  require(std::find(std::begin(polar_approximations), std::end(polar_approximations),
                    s.neuron_approx_type) != std::end(polar_approximations),
          "POLAR settings: neuron_approx_type '{}' is not one of Berns, Taylor, Mix",
          s.neuron_approx_type);
  require(std::find(std::begin(polar_remainders), std::end(polar_remainders), s.remainder_type) !=
              std::end(polar_remainders),
          "POLAR settings: remainder_type '{}' is not one of Concrete, Symbolic", s.remainder_type);
  require(std::isfinite(s.cutoff_threshold) && s.cutoff_threshold >= 0.0 &&
              std::isfinite(s.flowpipe_stepsize) && s.flowpipe_stepsize >= 0.0,
          "POLAR settings: cutoff_threshold and flowpipe_stepsize must be finite and >= 0");
  const std::vector<std::string> states = names("x", task.state_dim());
  const std::vector<std::string> controls = names("u", task.actions().dim());
  std::vector<std::string> plot = s.output_dimension;
  if (plot.empty()) plot = {"x1", task.state_dim() >= 2 ? "x2" : "u1"};
  require(plot.size() == 2, "POLAR settings: output_dimension names {} variables, expected 2", plot.size());
  for (const std::string& v : plot) {
    require(std::find(states.begin(), states.end(), v) != states.end() ||
                std::find(controls.begin(), controls.end(), v) != controls.end(),
            "POLAR settings: output_dimension '{}' is none of x1..x{}, u1..u{}", v,
            task.state_dim(), task.actions().dim());
  }
  nlohmann::json j;
  j["POLAR_setting"] = {{"taylor_order", s.taylor_order},
                        {"bernstein_order", s.bernstein_order},
                        {"partition_num", s.partition_num},
                        {"neuron_approx_type", s.neuron_approx_type},
                        {"remainder_type", s.remainder_type}};
  j["flowstar_setting"] = {{"cutoff_threshold", s.cutoff_threshold},
                           {"flowpipe_stepsize", s.flowpipe_stepsize > 0.0 ? s.flowpipe_stepsize : task.dt() / 10.0},
                           {"symbolic_queue_size", s.symbolic_queue_size}};
  j["output_setting"] = {{"output_dimension", plot},
                         {"output_filename", s.output_filename.empty() ? task.name() : s.output_filename}};
  return j.dump(2) + "\n";
}

std::string verification_problem_text(const task::Task& task, int deadline) {
  require(deadline >= 1, "deadline must be >= 1 (got {})", deadline);
  std::ostringstream out;
  out << fmt::format("task: {} ({})\n", task.name(), task.kind());
  if (!task.description().empty()) out << fmt::format("description: {}\n", task.description());
  out << fmt::format("state: x1..x{}; action: u1..u{}\n", task.state_dim(), task.actions().dim());
  out << fmt::format("control period dt: {} s (zero-order hold: u is held over each period)\n", real(task.dt()));
  out << fmt::format("deadline T: {} steps ({} s)\n", deadline, real(deadline * task.dt()));
  const plant::Plant& p = task.plant();
  if (const auto* linear = dynamic_cast<const plant::LinearPlant*>(&p)) {
    if (linear->time() == plant::LinearPlant::Time::continuous) {
      out << "dynamics: x' = A x + B u\n" << matrix_text("A", linear->A()) << matrix_text("B", linear->B());
      out << "one period (exact zero-order hold): x_{k+1} = Ad x_k + Bd u_k\n";
      out << matrix_text("Ad", linear->Ad()) << matrix_text("Bd", linear->Bd());
    } else {
      out << "dynamics (discrete time): x_{k+1} = A x_k + B u_k\n"
          << matrix_text("A", linear->A()) << matrix_text("B", linear->B());
    }
  } else {
    std::string why;
    const std::vector<std::string> rhs = ode_rhs(task, &why);
    if (rhs.empty()) {
      out << fmt::format("dynamics: {} (no ODE form; see dsrl's plant documentation)\n", why);
    } else {
      out << "dynamics: x' = f(x, u)\n";
      for (std::size_t i = 0; i < rhs.size(); ++i) out << fmt::format("  x{}' = {}\n", i + 1, rhs[i]);
    }
  }
  const Box& actions = task.actions().bounds();
  out << fmt::format("action box: [{}]\n", fmt::join(intervals(actions), ", "));
  out << fmt::format("initial set: box [{}]\n", fmt::join(intervals(task.initial()), ", "));
  out << fmt::format("target (reach at some step 1..T): {}\n", describe_region(task.target()));
  if (task.unsafe().empty()) out << "unsafe sets: none\n";
  for (std::size_t i = 0; i < task.unsafe().size(); ++i) {
    out << fmt::format("unsafe set {} (avoid at every step 1..T): {}\n", i + 1, describe_region(task.unsafe()[i]));
  }
  if (task.state_limit()) {
    out << fmt::format("state limit (leaving it is a failure): box [{}]\n",
                       fmt::join(intervals(*task.state_limit()), ", "));
  }
  out << fmt::format("STL spec: {}\n", task.spec(deadline));
  return out.str();
}

}  // namespace dsrl::controller
