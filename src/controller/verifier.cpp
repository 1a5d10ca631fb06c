#include "dsrl/controller/verifier.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <nlohmann/json.hpp>
#include <sstream>

#include "dsrl/core/error.h"

namespace dsrl::controller {

namespace {

std::string real(double x) { return fmt::format("{}", x); }

/// sum_j c_j * name_j with signs written as binary operators (some ODE parsers reject "+ -").
void add_terms(std::string& out, const Eigen::Ref<const Vector>& coefficients, const char* name) {
  for (Eigen::Index j = 0; j < coefficients.size(); ++j) {
    const double c = coefficients[j];
    if (c == 0.0) continue;
    const std::string term = fmt::format("{} * {}{}", real(std::abs(c)), name, j + 1);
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

}  // namespace

std::string polar_system_json(const task::Task& task) {
  std::string why;
  const std::vector<std::string> rhs = ode_rhs(task, &why);
  require(!rhs.empty(), "task '{}' has {}, which POLAR's system file (an ODE) cannot express",
          task.name(), why);
  nlohmann::json j;
  j["num_of_states"] = task.state_dim();
  j["num_of_control"] = task.actions().dim();
  j["state_name_list"] = names("x", task.state_dim());
  j["control_name_list"] = names("u", task.actions().dim());
  j["ode_list"] = rhs;
  j["control_stepsize"] = task.dt();
  return j.dump(2) + "\n";
}

std::string polar_specification_json(const task::Task& task, int deadline) {
  require(deadline >= 1, "deadline must be >= 1 (got {})", deadline);
  nlohmann::json j;
  j["init"] = intervals(task.initial());
  j["time_steps"] = deadline;
  j["unsafe"] = nlohmann::json::array();
  // POLAR reads one bounded box; any other unsafe sets are only in dsrl's "unsafe_sets".
  if (task.unsafe().size() == 1 && task.unsafe().front().is_box() &&
      task.unsafe().front().box().is_bounded()) {
    j["unsafe"] = intervals(task.unsafe().front().box());
  }
  j["target"] = region_json(task.target());
  j["unsafe_sets"] = nlohmann::json::array();
  for (const Region& r : task.unsafe()) j["unsafe_sets"].push_back(region_json(r));
  if (task.state_limit()) j["state_limit"] = intervals(*task.state_limit());
  j["spec"] = task.spec(deadline);
  j["dt"] = task.dt();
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
