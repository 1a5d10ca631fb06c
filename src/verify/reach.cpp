#include "dsrl/verify/reachability/reach.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "affine_internal.h"
#include "dsrl/core/error.h"
#include "dsrl/core/parallel.h"
#include "dsrl/core/random.h"
#include "expression_internal.h"
#include "region_internal.h"
#include "rounding_internal.h"
#include "zonotope_internal.h"

namespace dsrl::verify {

namespace {

// env's RK4 step computed in double differs from the same step in exact arithmetic by at most this
// relative amount of the step's magnitudes (a forward error bound gamma_K |p|(|x|) for the at most
// 10^3 roundings of a step, with a factor 10^4 to spare); see docs/VERIFY.md.
constexpr double kOdeStepMargin = 1e-9;

std::vector<std::string> rhs_of(const plant::Plant& plant) {
  if (dynamic_cast<const plant::AttitudePlant*>(&plant) != nullptr)
    return plant::AttitudePlant::rhs_expressions();
  if (const auto* e = dynamic_cast<const plant::ExpressionOdePlant*>(&plant)) return e->expressions();
  throw InvalidArgument(fmt::format(
      "unreachable: plant '{}' is neither linear nor an ODE given by expressions (attitude, task "
      "files)",
      plant.kind()));
}

// The plant's one-control-period map on affine forms.
class ReachModel {
 public:
  explicit ReachModel(const task::Task& task)
      : task_(task), n_(task.state_dim()), m_(task.actions().dim()) {
    require(!task.actions().is_discrete(),
            "unreachable: task '{}' has discrete actions (the bound needs an action box)",
            task.name());
    if (const auto* linear = dynamic_cast<const plant::LinearPlant*>(&task.plant())) {
      Ad_ = linear->Ad();
      Bd_ = linear->Bd();
      return;
    }
    const auto* ode = dynamic_cast<const plant::OdePlant*>(&task.plant());
    const std::vector<std::string> texts = rhs_of(task.plant());
    require(ode != nullptr && static_cast<int>(texts.size()) == n_,
            "unreachable: plant '{}' gives {} right-hand sides for {} states", task.plant().kind(),
            texts.size(), n_);
    for (std::size_t i = 0; i < texts.size(); ++i) {
      try {
        rhs_.push_back(parse_expression(texts[i], n_, m_));
      } catch (const InvalidArgument& e) {
        throw InvalidArgument(fmt::format("unreachable: right-hand side {}: {}", i + 1, e.what()));
      }
    }
    substeps_ = ode->substeps();
    h_ = ode->dt() / substeps_;
    check_against(*ode);
  }

  bool linear() const { return rhs_.empty(); }

  // x_{k+1} from x_k and u_k (forms over the same symbols); the error terms cover rounding.
  std::vector<Affine> step(const std::vector<Affine>& x, const std::vector<Affine>& u) {
    if (linear()) return linear_step(x, u);
    std::vector<Affine> state = x, k1, k2, k3, k4, probe(static_cast<std::size_t>(n_));
    double magnitude = 0.0;
    auto measure = [&](const std::vector<Affine>& v) {
      for (const Affine& a : v) magnitude = std::max(magnitude, std::abs(a.c) + a.radius());
    };
    for (int s = 0; s < substeps_; ++s) {
      rhs(state, u, k1);
      for (int i = 0; i < n_; ++i) probe[i] = ops_.add(state[i], ops_.scale(k1[i], 0.5 * h_));
      rhs(probe, u, k2);
      for (int i = 0; i < n_; ++i) probe[i] = ops_.add(state[i], ops_.scale(k2[i], 0.5 * h_));
      rhs(probe, u, k3);
      for (int i = 0; i < n_; ++i) probe[i] = ops_.add(state[i], ops_.scale(k3[i], h_));
      rhs(probe, u, k4);
      measure(state);
      for (const auto* k : {&k1, &k2, &k3, &k4}) {
        for (const Affine& a : *k) magnitude = std::max(magnitude, h_ * (std::abs(a.c) + a.radius()));
      }
      for (int i = 0; i < n_; ++i) {
        Affine sum = ops_.add(ops_.add(k1[i], ops_.scale(k2[i], 2.0)),
                              ops_.add(ops_.scale(k3[i], 2.0), k4[i]));
        state[i] = ops_.add(state[i], ops_.scale(sum, h_ / 6.0));
      }
    }
    const double margin = kOdeStepMargin * (1.0 + substeps_ * magnitude);
    for (Affine& a : state) a.r = up(a.r + margin);
    return state;
  }

  // One control step of the real plant (for witness attempts).
  bool plant_step(const Vector& x, const Vector& u, Vector& next) const {
    return task_.plant().step(x, u, next) == plant::StepStatus::ok;
  }

 private:
  void rhs(const std::vector<Affine>& x, const std::vector<Affine>& u, std::vector<Affine>& out) {
    out.resize(static_cast<std::size_t>(n_));
    for (int i = 0; i < n_; ++i) out[i] = rhs_[static_cast<std::size_t>(i)].evaluate(x.data(), u.data(), registers_, ops_);
  }

  std::vector<Affine> linear_step(const std::vector<Affine>& x, const std::vector<Affine>& u) const {
    std::vector<Affine> out(static_cast<std::size_t>(n_));
    for (int i = 0; i < n_; ++i) {
      Affine acc = ops_.constant(0.0);
      double magnitude = 0.0;
      for (int j = 0; j < n_; ++j) {
        acc = ops_.add(acc, ops_.scale(x[j], Ad_(i, j)));
        magnitude += std::abs(Ad_(i, j)) * (std::abs(x[j].c) + x[j].radius());
      }
      for (int j = 0; j < m_; ++j) {
        acc = ops_.add(acc, ops_.scale(u[j], Bd_(i, j)));
        magnitude += std::abs(Bd_(i, j)) * (std::abs(u[j].c) + u[j].radius());
      }
      // env's own rounding of Ad x + Bd u.
      acc.r = inflate(acc.r + rounding_gamma(n_ + m_ + 2) * magnitude, n_ + m_ + 2);
      out[i] = std::move(acc);
    }
    return out;
  }

  // The parsed right-hand sides must agree with the plant's own (muparser or C++) at random points.
  void check_against(const plant::OdePlant& plant) {
    Rng rng(12345);
    Vector x(n_), u(m_), f(n_);
    std::vector<double> regs;
    const DoubleOps ops;
    for (int trial = 0; trial < 20; ++trial) {
      for (int i = 0; i < n_; ++i) x[i] = rng.uniform(-2.0, 2.0);
      for (int j = 0; j < m_; ++j) u[j] = rng.uniform(-2.0, 2.0);
      plant.rhs(x, u, f);
      for (int i = 0; i < n_; ++i) {
        const double mine = rhs_[static_cast<std::size_t>(i)].evaluate(x.data(), u.data(), regs, ops);
        const double scale = 1.0 + std::abs(f[i]);
        require(std::isfinite(f[i]) != std::isfinite(mine) ? false
                                                           : !std::isfinite(f[i]) ||
                                                                 std::abs(mine - f[i]) <= 1e-9 * scale,
                "unreachable: right-hand side {} reads differently here than in the plant ({} vs "
                "{} at a test point)",
                i + 1, mine, f[i]);
      }
    }
  }

  const task::Task& task_;
  int n_, m_;
  Matrix Ad_, Bd_;
  std::vector<Expression> rhs_;
  int substeps_ = 1;
  double h_ = 0.0;
  AffineOps ops_;
  std::vector<Affine> registers_;
};

// A piece of the tube: the set at step k as forms over `symbols` noise symbols.
struct Piece {
  int k = 0;
  std::vector<Affine> x;
  int symbols = 0;
  bool checked = false;
  // For each action (step j, coordinate i): its symbol, or -1 once merged, and the symbol's
  // current range within [-1, 1] (splits narrow it).
  std::vector<int> input_symbol;
  std::vector<double> input_lo, input_hi;
};

Zonotope as_zonotope(const Piece& p) {
  const auto n = static_cast<Eigen::Index>(p.x.size());
  Zonotope z = Zonotope::point(Vector::Zero(n), p.symbols);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Affine& a = p.x[static_cast<std::size_t>(i)];
    z.center[i] = a.c;
    z.generators.row(i).head(a.g.size()) = a.g.transpose();
    z.box[i] = a.r;
  }
  return z;
}

// The error terms become fresh symbols; merges the weakest symbols if there are too many.
void renew_symbols(Piece& p, int max_symbols) {
  const int n = static_cast<int>(p.x.size());
  for (int i = 0; i < n; ++i) {
    Affine& a = p.x[static_cast<std::size_t>(i)];
    if (a.r <= 0.0) continue;
    for (Affine& b : p.x) {
      const Eigen::Index old = b.g.size();
      b.g.conservativeResize(p.symbols + 1);
      b.g.tail(p.symbols + 1 - old).setZero();
    }
    a.g[p.symbols] = a.r;
    a.r = 0.0;
    ++p.symbols;
  }
  for (Affine& b : p.x) {
    const Eigen::Index old = b.g.size();
    if (old < p.symbols) {
      b.g.conservativeResize(p.symbols);
      b.g.tail(p.symbols - old).setZero();
    }
  }
  if (p.symbols <= max_symbols) return;
  // Keep the strongest max_symbols - n symbols; the others go into the error terms, which become
  // n fresh symbols again.
  std::vector<int> order(static_cast<std::size_t>(p.symbols));
  std::vector<double> score(order.size());
  for (int s = 0; s < p.symbols; ++s) {
    order[s] = s;
    double sum = 0.0, top = 0.0;
    for (const Affine& a : p.x) {
      sum += std::abs(a.g[s]);
      top = std::max(top, std::abs(a.g[s]));
    }
    score[s] = sum - top;
  }
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return score[a] > score[b]; });
  const int keep = std::max(0, max_symbols - n);
  std::vector<int> map(static_cast<std::size_t>(p.symbols), -1);
  std::vector<int> kept(order.begin(), order.begin() + keep);
  std::sort(kept.begin(), kept.end());
  for (int j = 0; j < keep; ++j) map[kept[j]] = j;
  for (Affine& a : p.x) {
    Vector g = Vector::Zero(keep);
    double merged = 0.0;
    for (int s = 0; s < p.symbols; ++s) {
      if (map[s] >= 0) g[map[s]] = a.g[s];
      else merged += std::abs(a.g[s]);
    }
    a.g = std::move(g);
    a.r = inflate(a.r + merged, p.symbols);
  }
  for (int& s : p.input_symbol) s = s >= 0 ? map[s] : -1;
  p.symbols = keep;
  renew_symbols(p, max_symbols + n);
}

// Splits symbol s of the piece: e_s in [-1, 0] and [0, 1].
std::pair<Piece, Piece> split(const Piece& p, int s) {
  Piece a = p, b = p;
  for (std::size_t i = 0; i < p.x.size(); ++i) {
    const double g = s < p.x[i].g.size() ? p.x[i].g[s] : 0.0;
    if (g == 0.0) continue;
    a.x[i].c = p.x[i].c - 0.5 * g;
    b.x[i].c = p.x[i].c + 0.5 * g;
    a.x[i].g[s] = b.x[i].g[s] = 0.5 * g;
    // c +- g/2 and g/2 are rounded: cover it.
    const double e = 2.0 * kDoubleUnit * (std::abs(p.x[i].c) + std::abs(g)) + kTiny;
    a.x[i].r = up(a.x[i].r + e);
    b.x[i].r = up(b.x[i].r + e);
  }
  for (std::size_t j = 0; j < p.input_symbol.size(); ++j) {
    if (p.input_symbol[j] != s) continue;
    const double mid = 0.5 * (p.input_lo[j] + p.input_hi[j]);
    a.input_hi[j] = mid;
    b.input_lo[j] = mid;
  }
  a.checked = b.checked = false;
  return {std::move(a), std::move(b)};
}

// Where the tube is split towards: the centre of a bounded target's bounding box, and for an
// unbounded target (a box with an infinite bound, a half-space, a union with one of them) the
// point of the nearest member closest to x, as such a target has no centre. Only the choice of
// split depends on it, never soundness.
Vector reference_point(const Region& target, const Vector& x) {
  if (target.bounding_box().is_bounded()) return target.bounding_box().center();
  Vector best = x;
  double nearest = std::numeric_limits<double>::infinity();
  for (const Region& member : target.members()) {
    const double d = member.distance(x);
    if (!(d < nearest)) continue;
    nearest = d;
    if (member.is_half_space()) {
      const HalfSpace& h = member.half_space();
      best = x - std::max(0.0, h.signed_distance(x)) / h.a().norm() * h.a();
    } else if (member.has_center()) {
      best = member.center();
    } else if (member.is_box()) {
      best = x.cwiseMax(member.box().low()).cwiseMin(member.box().high());
    } else {
      // A polytope, a ball over some coordinates or an expression set: the middle of its bounds
      // where they are finite, no pull along the others.
      const Box& bounds = member.bounding_box();
      best = x;
      for (Eigen::Index i = 0; i < x.size(); ++i) {
        const double middle = 0.5 * (bounds.low()[i] + bounds.high()[i]);
        if (std::isfinite(middle)) best[i] = middle;
      }
    }
  }
  return best;
}

class Certifier {
 public:
  // Keeps its own copy of the task: an expression plant must not be stepped from two threads.
  Certifier(const task::Task& task, int deadline, const ReachBudget& budget)
      : task_(task), model_(task_), deadline_(deadline), budget_(budget) {}

  UnreachableResult run(const Vector& s0) {
    UnreachableResult result;
    std::vector<Piece> stack;
    Piece start;
    start.x.resize(static_cast<std::size_t>(task_.state_dim()));
    for (int i = 0; i < task_.state_dim(); ++i) start.x[i] = Affine{s0[i], Vector(), 0.0};
    start.checked = true;  // s_0 is not judged
    stack.push_back(std::move(start));
    result.pieces = 1;
    const Box& actions = task_.actions().bounds();
    const int m = actions.dim();
    while (!stack.empty()) {
      Piece p = std::move(stack.back());
      stack.pop_back();
      if (!p.checked) {
        const Zonotope z = as_zonotope(p);
        const Relation r = relate(task_.target(), z);
        if (r == Relation::unknown || r == Relation::inside) {
          if (reaches(s0, p)) {
            result.reached = true;
            return open(result, p.k);
          }
          if (r == Relation::inside) return open(result, p.k);
          const int s = split_symbol(p, z);
          if (s < 0 || result.pieces >= budget_.max_pieces) return open(result, p.k);
          auto [a, b] = split(p, s);
          stack.push_back(std::move(b));
          stack.push_back(std::move(a));
          ++result.pieces;
          continue;
        }
        p.checked = true;
      }
      if (p.k == deadline_) continue;
      // The actions of step k: fresh symbols over the action box.
      std::vector<Affine> u(static_cast<std::size_t>(m));
      for (int j = 0; j < m; ++j) {
        const double lo = actions.low()[j], hi = actions.high()[j];
        Affine a{0.5 * (lo + hi), Vector::Zero(p.symbols + 1), 0.0};
        a.g[p.symbols] = 0.5 * (hi - lo);
        a.r = 4.0 * kDoubleUnit * (std::abs(lo) + std::abs(hi)) + kTiny;
        p.input_symbol.push_back(p.symbols);
        p.input_lo.push_back(-1.0);
        p.input_hi.push_back(1.0);
        ++p.symbols;
        u[j] = std::move(a);
      }
      Piece next;
      try {
        next.x = model_.step(p.x, u);
      } catch (const DomainError&) {
        return open(result, p.k + 1);
      }
      next.k = p.k + 1;
      next.symbols = p.symbols;
      next.input_symbol = std::move(p.input_symbol);
      next.input_lo = std::move(p.input_lo);
      next.input_hi = std::move(p.input_hi);
      if (!within_limits(next)) continue;  // every state of the piece fails here
      renew_symbols(next, budget_.max_symbols);
      stack.push_back(std::move(next));
    }
    result.unreachable = true;
    return result;
  }

 private:
  static UnreachableResult open(UnreachableResult r, int k) {
    r.unreachable = false;
    r.open_step = std::max(k, 1);
    return r;
  }

  // Cuts the piece to the state limit; false if nothing of it is inside.
  bool within_limits(Piece& p) const {
    if (!task_.state_limit()) return true;
    const Box& limit = *task_.state_limit();
    for (std::size_t i = 0; i < p.x.size(); ++i) {
      Affine& a = p.x[i];
      const double lo = a.lower(), hi = a.upper();
      const double L = limit.low()[static_cast<Eigen::Index>(i)], H = limit.high()[static_cast<Eigen::Index>(i)];
      if (hi < L || lo > H) return false;
      const double cut_lo = std::max(lo, L), cut_hi = std::min(hi, H);
      // States outside the limit end their episode as failures; the rest lie in [cut_lo, cut_hi].
      if (cut_hi - cut_lo < 0.9 * (hi - lo)) {
        a.c = 0.5 * (cut_lo + cut_hi);
        a.g.setZero();
        a.r = up(up(cut_hi - a.c) + 2.0 * kDoubleUnit * std::abs(a.c)) + kTiny;
      }
    }
    return true;
  }

  // The symbol that moves the piece most towards the target's reference point.
  int split_symbol(const Piece& p, const Zonotope& z) const {
    Vector v = z.center - reference_point(task_.target(), z.center);
    if (v.norm() == 0.0) v = Vector::Ones(v.size());
    v.normalize();
    int best = -1;
    double best_value = 0.0;
    for (int s = 0; s < p.symbols; ++s) {
      const double value = std::abs(v.dot(z.generators.col(s))) + 1e-3 * z.generators.col(s).norm();
      if (value > best_value) {
        best_value = value;
        best = s;
      }
    }
    return best;
  }

  // Plays the piece's middle actions on the real plant: a reach by the deadline (within the
  // limits until then) proves the target reachable from s0.
  bool reaches(const Vector& s0, const Piece& p) const {
    const Box& actions = task_.actions().bounds();
    const int m = actions.dim();
    Vector x = s0, next(s0.size()), u(m);
    for (int k = 0; k < deadline_; ++k) {
      for (int j = 0; j < m; ++j) {
        const std::size_t index = static_cast<std::size_t>(k * m + j);
        double e = 0.0;
        if (index < p.input_lo.size()) e = 0.5 * (p.input_lo[index] + p.input_hi[index]);
        u[j] = actions.center()[j] + e * actions.half_width()[j];
      }
      if (!model_.plant_step(x, u, next) || !task_.within_limits(next)) return false;
      if (task_.target().contains(next)) return true;
      x.swap(next);
    }
    return false;
  }

  task::Task task_;
  ReachModel model_;
  int deadline_;
  ReachBudget budget_;
};

void check_budget(const ReachBudget& budget) {
  require(budget.max_pieces >= 1, "unreachable: max pieces must be >= 1 (got {})", budget.max_pieces);
  require(budget.max_symbols >= 1, "unreachable: max symbols must be >= 1 (got {})",
          budget.max_symbols);
}

}  // namespace

UnreachableResult certify_unreachable(const task::Task& task, int deadline, const Vector& s0,
                                      const ReachBudget& budget) {
  require(deadline >= 1, "unreachable: deadline must be >= 1 (got {})", deadline);
  require(s0.size() == task.state_dim() && s0.allFinite(),
          "unreachable: the initial state must have {} finite entries", task.state_dim());
  check_budget(budget);
  Certifier certifier(task, deadline, budget);
  return certifier.run(s0);
}

namespace {

// certify_unreachable on each state, spread over `threads` workers; results in the states' order.
std::vector<UnreachableResult> certify_states(const task::Task& task, int deadline,
                                              const std::vector<Vector>& states,
                                              const ReachBudget& budget, int threads) {
  { Certifier probe(task, deadline, budget); }  // checks the plant once, in this thread
  std::vector<UnreachableResult> results(states.size());
  parallel_for_index(
      static_cast<int>(states.size()), threads, [&] { return Certifier(task, deadline, budget); },
      [&](Certifier& certifier, int i) {
        results[static_cast<std::size_t>(i)] = certifier.run(states[static_cast<std::size_t>(i)]);
      });
  return results;
}

std::string tube_method(const task::Task& task, const ReachBudget& budget) {
  return fmt::format(
      "open-loop reachable tube in affine arithmetic over the plant's {} map, actions as fresh "
      "symbols per step, symbol splitting up to {} pieces per state; unsafe sets ignored",
      ReachModel(task).linear() ? "zero-order-hold" : "RK4", budget.max_pieces);
}

}  // namespace

UnreachableBound unreachable_bound(const task::Task& task, const UnreachableConfig& config) {
  require(config.points >= 1, "unreachable: points must be >= 1 (got {})", config.points);
  require(config.threads >= 1 && config.threads <= 256,
          "unreachable: threads must be in 1..256 (got {})", config.threads);
  require(config.deadline >= 0, "unreachable: deadline must be >= 0 (got {})", config.deadline);
  check_budget(config.budget);
  const int deadline = config.deadline == 0 ? task.deadline() : config.deadline;
  const auto start = std::chrono::steady_clock::now();
  // The states of eval::optimal_bracket: drawn in order from Rng(seed).
  Rng master(config.seed);
  std::vector<Vector> states(static_cast<std::size_t>(config.points), Vector(task.state_dim()));
  for (Vector& s : states) task.initial().sample(master, s);

  UnreachableBound out;
  out.task = task.name();
  out.deadline = deadline;
  out.points = config.points;
  out.per_point = certify_states(task, deadline, states, config.budget, config.threads);
  for (const UnreachableResult& r : out.per_point) {
    out.certified_unreachable += r.unreachable;
    out.reached += r.reached;
  }
  out.p_star_hi = 1.0 - static_cast<double>(out.certified_unreachable) / config.points;
  out.p_star_hi_ci =
      eval::wilson_interval(config.points - out.certified_unreachable, config.points,
                            config.confidence)
          .hi;
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  out.method = tube_method(task, config.budget);
  return out;
}

int tighten_upper_bound(const task::Task& task, eval::OptimalResult& bracket,
                        const ReachBudget& budget, int threads, double confidence) {
  require(threads >= 1 && threads <= 256, "unreachable: threads must be in 1..256 (got {})",
          threads);
  require(bracket.points >= 1 && bracket.per_point.size() == static_cast<std::size_t>(bracket.points),
          "unreachable: the bracket has no per-state results to tighten");
  check_budget(budget);
  std::vector<std::size_t> open;
  std::vector<Vector> states;
  for (std::size_t i = 0; i < bracket.per_point.size(); ++i) {
    if (bracket.per_point[i].status != eval::PointStatus::undecided) continue;
    open.push_back(i);
    states.push_back(bracket.per_point[i].initial_state);
  }
  const std::vector<UnreachableResult> results =
      certify_states(task, bracket.deadline, states, budget, threads);
  int added = 0;
  for (std::size_t k = 0; k < open.size(); ++k) {
    if (!results[k].unreachable) continue;
    bracket.per_point[open[k]].status = eval::PointStatus::unreachable;
    ++added;
  }
  eval::count_bracket(bracket, confidence);
  eval::add_upper_bound_method(bracket, tube_method(task, budget));
  return added;
}

nlohmann::json to_json(const UnreachableBound& b) {
  nlohmann::json per_point = nlohmann::json::array();
  for (const UnreachableResult& r : b.per_point) {
    per_point.push_back({{"status", r.unreachable ? "unreachable" : r.reached ? "reached" : "open"},
                         {"pieces", r.pieces},
                         {"open_step", r.open_step}});
  }
  return {{"task", b.task},
          {"deadline", b.deadline},
          {"points", b.points},
          {"certified_unreachable", b.certified_unreachable},
          {"reached", b.reached},
          {"p_star_hi", b.p_star_hi},
          {"p_star_hi_ci95", b.p_star_hi_ci},
          {"seconds", b.seconds},
          {"method", b.method},
          {"per_point", per_point}};
}

}  // namespace dsrl::verify
