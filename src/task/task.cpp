#include "dsrl/task/task.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "dsrl/core/error.h"

namespace dsrl::task {

ActionSpace::ActionSpace(Box bounds, std::vector<Vector> actions)
    : bounds_(std::move(bounds)), actions_(std::move(actions)) {}

ActionSpace ActionSpace::box(Vector low, Vector high) {
  return ActionSpace(Box(std::move(low), std::move(high), "actions"), {});
}

ActionSpace ActionSpace::discrete(std::vector<Vector> actions) {
  require(!actions.empty(), "actions.set must list at least one action");
  const Eigen::Index dim = actions.front().size();
  require(dim >= 1, "actions.set: an action must have at least one entry");
  Vector low = actions.front(), high = actions.front();
  for (std::size_t i = 0; i < actions.size(); ++i) {
    require(actions[i].size() == dim,
            fmt::format("actions.set[{}] has {} entries, expected {}", i + 1, actions[i].size(), dim));
    require(actions[i].allFinite(), fmt::format("actions.set[{}] is not finite", i + 1));
    low = low.cwiseMin(actions[i]);
    high = high.cwiseMax(actions[i]);
  }
  return ActionSpace(Box(low, high, "actions"), std::move(actions));
}

const Vector& ActionSpace::action(int index) const {
  DSRL_ASSERT(index >= 0 && index < size());
  return actions_[static_cast<std::size_t>(index)];
}

namespace {

void require_dim(int dim, int state_dim, const std::string& field) {
  require(dim == state_dim,
          fmt::format("{} has dimension {} but the plant's state has {}", field, dim, state_dim));
}

// Shortest decimal text that reads back to the same double, so specs are exact.
std::string number(double value) { return fmt::format("{}", value); }

std::string offset(int index, double center) {
  if (center == 0.0) return fmt::format("x{}", index + 1);
  return center > 0 ? fmt::format("(x{} - {})", index + 1, number(center))
                    : fmt::format("(x{} + {})", index + 1, number(-center));
}

// ||x_D - c|| over the coordinates `dims` (0-based; none: all of them, in order).
std::string distance_expression(const Vector& center, const std::vector<int>& dims = {}) {
  std::string sum;
  for (Eigen::Index i = 0; i < center.size(); ++i) {
    if (i > 0) sum += " + ";
    sum += offset(dims.empty() ? static_cast<int>(i) : dims[static_cast<std::size_t>(i)], center[i]) + "^2";
  }
  return fmt::format("sqrt({})", sum);
}

// a·x as "x1 - 2*x3": zero coefficients left out, unit ones written bare.
std::string linear_expression(const Vector& a) {
  std::string text;
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    if (a[i] == 0.0) continue;
    const std::string signal = fmt::format("x{}", i + 1);
    const double magnitude = std::abs(a[i]);
    const std::string term = magnitude == 1.0 ? signal : fmt::format("{}*{}", number(magnitude), signal);
    if (text.empty()) {
      text = fmt::format("{}{}", a[i] < 0 ? "-" : "", term);
    } else {
      text += fmt::format(" {} {}", a[i] < 0 ? "-" : "+", term);
    }
  }
  return text;
}

// The comparisons of a box's finite bounds, joined by `join`: inside (x >= low, x <= high) or
// outside (x < low, x > high). An infinite bound has no comparison.
std::string box_comparisons(const Box& box, bool inside) {
  std::string text;
  auto add = [&](int i, const char* op, double bound) {
    if (!text.empty()) text += inside ? " & " : " | ";
    text += fmt::format("x{} {} {}", i + 1, op, number(bound));
  };
  for (int i = 0; i < box.dim(); ++i) {
    if (std::isfinite(box.low()[i])) add(i, inside ? ">=" : "<", box.low()[i]);
    if (std::isfinite(box.high()[i])) add(i, inside ? "<=" : ">", box.high()[i]);
  }
  return text;
}

// "s is in the set" (inside) or "s is outside it" for one set that is not a union.
std::string member_condition(const Region& set, bool inside) {
  switch (set.kind()) {
    case Region::Kind::ball:
      return fmt::format("{} {} {}", distance_expression(set.ball().center()), inside ? "<=" : ">",
                         number(set.ball().radius()));
    case Region::Kind::box: return box_comparisons(set.box(), inside);
    case Region::Kind::half_space:
      return fmt::format("{} {} {}", linear_expression(set.half_space().a()), inside ? "<=" : ">",
                         number(set.half_space().b()));
    case Region::Kind::coordinate_ball: {
      const CoordinateBall& ball = set.coordinate_ball();
      return fmt::format("{} {} {}", distance_expression(ball.center(), ball.dims()), inside ? "<=" : ">",
                         number(ball.radius()));
    }
    case Region::Kind::polytope: {
      // Every row holds (inside), or some row fails (outside).
      const Polytope& p = set.polytope();
      std::string text;
      for (Eigen::Index r = 0; r < p.A().rows(); ++r) {
        if (r > 0) text += inside ? " & " : " | ";
        text += fmt::format("{} {} {}", linear_expression(p.A().row(r).transpose()), inside ? "<=" : ">",
                            number(p.b()[r]));
      }
      return text;
    }
    case Region::Kind::expression:
      return fmt::format("({}) {} 0", set.expression().text(), inside ? "<=" : ">");
    case Region::Kind::set_union: break;
  }
  DSRL_ASSERT(false);
  return "";
}

// In a union: in some member (|), or outside every member (&).
std::string condition(const Region& set, bool inside) {
  if (!set.is_union()) return member_condition(set, inside);
  std::string text;
  for (const Region& member : set.members()) {
    if (!text.empty()) text += inside ? " | " : " & ";
    text += fmt::format("({})", member_condition(member, inside));
  }
  return text;
}

}  // namespace

std::string derived_spec(const Region& target, const std::vector<Region>& unsafe) {
  std::string spec = fmt::format("F[1,{{T}}]({})", condition(target, true));
  for (const Region& set : unsafe) spec += fmt::format(" & G[1,{{T}}]({})", condition(set, false));
  return spec;
}

Task::Task(TaskDefinition definition) : d_(std::move(definition)) {
  require(!d_.name.empty(), "name must not be empty");
  require(d_.plant != nullptr, "plant is missing");
  const int n = d_.plant->state_dim();
  require(d_.actions.has_value(), "actions are missing");
  require(d_.actions->dim() == d_.plant->action_dim(),
          fmt::format("actions have dimension {} but the plant takes {} inputs", d_.actions->dim(),
                      d_.plant->action_dim()));
  require(d_.initial.has_value(), "initial box is missing");
  require_dim(d_.initial->dim(), n, "initial");
  require(d_.initial->is_bounded(), "initial box must be bounded (initial states are drawn from it)");
  require(d_.target.has_value(), "target is missing");
  require_dim(d_.target->dim(), n, "target");
  std::vector<Region> unsafe;
  for (std::size_t i = 0; i < d_.unsafe.size(); ++i) {
    require_dim(d_.unsafe[i].dim(), n, fmt::format("unsafe[{}]", i + 1));
    for (const Region& member : d_.unsafe[i].members()) unsafe.push_back(member);
  }
  d_.unsafe = std::move(unsafe);
  require(d_.deadline >= 1, fmt::format("deadline must be >= 1 (got {})", d_.deadline));
  if (d_.deadlines.empty()) d_.deadlines = {d_.deadline};
  for (int deadline : d_.deadlines) {
    require(deadline >= 1, fmt::format("deadlines must be >= 1 (got {})", deadline));
  }
  if (d_.state_limit) {
    require_dim(d_.state_limit->dim(), n, "limits");
    require(d_.state_limit->is_bounded(), "limits box must be bounded (leave the limits out for none)");
    require(d_.state_limit->contains(d_.initial->low()) && d_.state_limit->contains(d_.initial->high()),
            "initial box must lie inside the limits box");
  }
  for (int index : d_.features.angles) {
    require(index >= 0 && index < n,
            fmt::format("observation.angles: state index {} is out of range 1..{}", index + 1, n));
  }
  if (d_.spec.empty()) d_.spec = derived_spec(*d_.target, d_.unsafe);

  // The hull of the initial box and the target's finite bounds (for a bounded target, its
  // bounding box): an infinite bound does not stretch it.
  Vector low = d_.initial->low(), high = d_.initial->high();
  for (const Region& member : d_.target->members()) {
    const Box& bounds = member.bounding_box();
    for (int i = 0; i < n; ++i) {
      for (double bound : {bounds.low()[i], bounds.high()[i]}) {
        if (!std::isfinite(bound)) continue;
        low[i] = std::min(low[i], bound);
        high[i] = std::max(high[i], bound);
      }
    }
  }
  for (int i = 0; i < n; ++i) {
    if (high[i] - low[i] <= 0.0) {
      low[i] -= 1.0;
      high[i] += 1.0;
    }
  }
  observation_box_.emplace(low, high, "observation box");
}

TaskDefinition Task::definition() const {
  return TaskDefinition{d_.name,        d_.description, d_.plant->clone(), d_.actions,
                        d_.initial,     d_.target,      d_.unsafe,         d_.deadline,
                        d_.deadlines,   d_.state_limit, d_.spec,           d_.features};
}

Task::Task(const Task& other) : d_(other.definition()), observation_box_(other.observation_box_) {}

Task& Task::operator=(const Task& other) {
  if (this != &other) *this = Task(other);
  return *this;
}

Task::~Task() = default;

std::string Task::spec(int deadline) const {
  require(deadline >= 1, fmt::format("deadline must be >= 1 (got {})", deadline));
  std::string text = d_.spec;
  const std::string placeholder = "{T}", value = std::to_string(deadline);
  for (std::size_t at = text.find(placeholder); at != std::string::npos;
       at = text.find(placeholder, at + value.size())) {
    text.replace(at, placeholder.size(), value);
  }
  return text;
}

std::vector<std::string> Task::signal_names() const {
  std::vector<std::string> names;
  for (int i = 0; i < state_dim(); ++i) names.push_back(fmt::format("x{}", i + 1));
  return names;
}

bool Task::within_limits(const Eigen::Ref<const Vector>& x) const {
  if (!x.allFinite()) return false;
  return !d_.state_limit || d_.state_limit->contains(x);
}

bool Task::in_unsafe(const Eigen::Ref<const Vector>& x) const {
  return std::any_of(d_.unsafe.begin(), d_.unsafe.end(),
                     [&](const Region& set) { return set.contains(x); });
}

}  // namespace dsrl::task
