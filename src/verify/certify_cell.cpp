#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "certify_cell_internal.h"
#include "dsrl/controller/sac_export.h"
#include "dsrl/core/error.h"
#include "network_bounds_internal.h"
#include "rounding_internal.h"

namespace dsrl::verify {

namespace {

using env::ObservationKind;
using reward::RewardKind;

// The reference point of the rewards' distance d(s) = ||s - c||, where the region has one.
template <class R>
std::optional<Vector> reference_point(const R& region) {
  if constexpr (requires(const R& r) { r.has_center(); }) {
    if (!region.has_center()) return std::nullopt;
  }
  return Vector(region.center());
}

bool reward_has_history(RewardKind kind) {
  return kind == RewardKind::ds || kind == RewardKind::ds_pac || kind == RewardKind::pbrs ||
         kind == RewardKind::episodic;
}

}  // namespace

ClosedLoop::ClosedLoop(const Subject& subject, BoundMethod bounds)
    : subject_(subject),
      bounds_(bounds),
      plant_(dynamic_cast<const plant::LinearPlant*>(&subject.env.task().plant())),
      network_([&]() -> const controller::Network& {
        require(subject.network.has_value(), "certify: {} has no network form: {}",
                subject.description, subject.no_network_reason);
        return *subject.network;
      }()),
      action_box_(subject.env.action_low(), subject.env.action_high(), "action box"),
      n_(subject.env.task().state_dim()),
      m_(subject.env.action_dim()),
      T_(subject.env.deadline()),
      observation_(subject.env.config().observation),
      reward_(subject.env.config().reward),
      unit_(1.0 / std::abs(subject.env.config().reward_parameters.reach_reward)),
      mu_(subject.env.task().target().reach_threshold()),
      target_center_(reference_point(subject.env.task().target())) {
  const task::Task& task = subject.env.task();
  require(plant_ != nullptr,
          "certify: task '{}' has a nonlinear plant ('{}'); certify needs a linear one (dsrl "
          "falsify searches any plant, dsrl unreachable bounds P* on nonlinear ones)",
          task.name(), task.plant().kind());
  require(task.features().angles.empty(),
          "certify: task '{}' observes angles as (cos, sin); certify needs state observations",
          task.name());
  controller::check_fits(network_, subject.env, subject.description);
  const bool rmdp = observation_ == ObservationKind::rmdp;
  const bool compact = observation_ == ObservationKind::rmdp_compact;
  require(!rmdp || reward_has_history(reward_),
          "certify: '{}' observations with reward '{}' feed the controller rewards certify cannot "
          "bound (it bounds ds, ds-pac, pbrs and episodic); use plain, time or rmdp-compact "
          "observations",
          env::to_string(observation_), reward::to_string(reward_));
  const bool shaped = reward_ == RewardKind::ds || reward_ == RewardKind::ds_pac ||
                      (rmdp && reward_ == RewardKind::pbrs);
  needs_distances_ = (rmdp || compact) && shaped;
  reach_dependent_ = rmdp || compact;
  require(!needs_distances_ || target_center_.has_value(),
          "certify: the target of task '{}' has no centre, so the reward entries of '{}' "
          "observations are not bounded here; use plain or time observations",
          task.name(), env::to_string(observation_));
}

AffineScalar ClosedLoop::balance(int t, int columns, std::optional<int> reach) const {
  if (reward_ != RewardKind::ds && reward_ != RewardKind::ds_pac) return constant_scalar(0.0, columns);
  // Before the first reach: ds pays d(s_{i-1}) - d(s_i) (the sum telescopes), ds-pac mu - d(s_i).
  // At the reach nothing is added; afterwards the balance is paid back: b (T - t) / (T - j).
  const int last = reach ? *reach - 1 : t;
  AffineScalar b = constant_scalar(0.0, columns);
  if (reward_ == RewardKind::ds) {
    b = distances_[0] - distances_[static_cast<std::size_t>(last)];
  } else {
    for (int i = 1; i <= last; ++i)
      b = b + (constant_scalar(mu_, columns) - distances_[static_cast<std::size_t>(i)]);
  }
  double factor = unit_;
  if (reach) factor *= static_cast<double>(T_ - t) / static_cast<double>(T_ - *reach);
  AffineScalar out = scaled(b, factor);
  // env accumulates the balance reward by reward: t roundings of magnitudes up to |b|.
  const auto [lo, hi] = out.range();
  const double e = rounding_gamma(2 * t + 8) * std::max(std::abs(lo), std::abs(hi)) + kTiny;
  out.lo = down(out.lo - e);
  out.hi = up(out.hi + e);
  return out;
}

AffineScalar ClosedLoop::history(int t, int entry, int columns, std::optional<int> reach) const {
  // Entry `entry` (1-based) is r_entry / R_reach when it was paid before the first reach.
  const bool paid = entry <= t && (!reach || entry < *reach);
  if (!paid || reward_ == RewardKind::episodic) return constant_scalar(0.0, columns);
  const auto i = static_cast<std::size_t>(entry);
  AffineScalar r = reward_ == RewardKind::ds_pac
                       ? constant_scalar(mu_, columns) - distances_[i]
                       : distances_[i - 1] - distances_[i];
  return scaled(r, unit_);
}

Zonotope ClosedLoop::network_input(const Zonotope& x, int t, std::optional<int> reach) const {
  const int p = x.columns();
  const int dim = subject_.env.observation_dim();
  Zonotope in = Zonotope::point(Vector::Zero(dim), p);
  in.center.head(n_) = x.center;
  in.generators.topRows(n_) = x.generators;
  in.box.head(n_) = x.box;
  if (observation_ == ObservationKind::plain) return in;
  int row = n_;
  in.center[row++] = static_cast<double>(T_ - t) / T_;
  if (observation_ == ObservationKind::time) return in;
  // The reward entries: linear in the noise symbols with an interval part, which becomes a fresh
  // column (the network bound folds it).
  std::vector<std::pair<int, double>> fresh;
  auto put = [&](int r, const AffineScalar& value) {
    in.center[r] = value.center + 0.5 * (value.lo + value.hi);
    in.generators.row(r).head(value.coef.size()) = value.coef.transpose();
    const double half = up(0.5 * (value.hi - value.lo)) + std::abs(in.center[r]) * kDoubleUnit;
    if (half > 0.0) fresh.emplace_back(r, half);
  };
  if (observation_ == ObservationKind::rmdp) {
    for (int k = 1; k <= T_; ++k, ++row)
      if (needs_distances_) put(row, history(t, k, p, reach));
  } else {
    if (needs_distances_) put(row, balance(t, p, reach));
    ++row;
  }
  in.center[row] = reach ? 1.0 : 0.0;
  if (!fresh.empty()) {
    in.generators.conservativeResize(Eigen::NoChange, p + static_cast<Eigen::Index>(fresh.size()));
    in.generators.rightCols(static_cast<Eigen::Index>(fresh.size())).setZero();
    for (std::size_t c = 0; c < fresh.size(); ++c)
      in.generators(fresh[c].first, p + static_cast<Eigen::Index>(c)) = fresh[c].second;
  }
  return in;
}

Zonotope ClosedLoop::step(const Zonotope& x, int t, std::optional<int> reach) {
  const Matrix& Ad = plant_->Ad();
  const Matrix& Bd = plant_->Bd();
  NetworkImageOptions options;
  options.method = bounds_;
  options.clip = &action_box_;
  Zonotope u = network_image(network_, network_input(x, t, reach), x.columns(), subject_.precision,
                             options);
  promote_box(u);
  Zonotope next = affine_map(Ad, x, Vector::Zero(n_));
  const Zonotope pushed = affine_map(Bd, u, Vector::Zero(n_));
  pad_columns(next, pushed.columns());
  next.center += pushed.center;
  next.generators += pushed.generators;
  // The sum's rounding, and env's own rounding of Ad x + Bd u (the same size of bound).
  const Vector mx = x.center.cwiseAbs() + x.radius();
  const Vector mu = u.center.cwiseAbs() + u.radius();
  const Vector env_error = rounding_gamma(n_ + m_ + 2) * (Ad.cwiseAbs() * mx + Bd.cwiseAbs() * mu);
  for (int i = 0; i < n_; ++i) {
    const double sum_error =
        2.0 * kDoubleUnit * (std::abs(next.center[i]) + next.generators.row(i).cwiseAbs().sum());
    next.box[i] = inflate(next.box[i] + pushed.box[i] + sum_error + env_error[i], n_ + m_ + 4);
  }
  return next;
}

bool ClosedLoop::certainly_fails(const Zonotope& z) const {
  const task::Task& task = subject_.env.task();
  if (task.state_limit() && relate(*task.state_limit(), z) == Relation::disjoint) return true;
  for (const Region& unsafe : task.unsafe())
    if (relate(unsafe, z) == Relation::inside) return true;
  return false;
}

bool ClosedLoop::own_line(int j) const {
  return reach_dependent_ && (!main_reach_ || j < *main_reach_);
}

const std::vector<Zonotope>& ClosedLoop::branch(int j) {
  std::optional<std::vector<Zonotope>>& line = branches_[static_cast<std::size_t>(j)];
  if (!line) {
    // The trajectories that first reach at j see another observation from then on.
    line.emplace();
    const Zonotope* x = &main_[static_cast<std::size_t>(j)];
    for (int s = j; s < T_; ++s) {
      line->push_back(step(*x, s, j));
      x = &line->back();
      if (certainly_fails(*x)) break;
    }
  }
  return *line;
}

const Zonotope& ClosedLoop::scenario_set(int j, int step) {
  if (!own_line(j) || step <= j) return main_[static_cast<std::size_t>(step)];
  return branch(j)[static_cast<std::size_t>(step - j - 1)];
}

int ClosedLoop::scenario_length(int j) {
  const int main_last = static_cast<int>(main_.size()) - 1;
  if (!own_line(j)) return main_last;
  return j + static_cast<int>(branch(j).size());
}

namespace {

// The part of z where the first n symbols (the cell's coordinates) lie in [lo, hi] instead of
// [-1, 1]: those columns are rescaled and the centre moved.
Zonotope restricted(const Zonotope& z, int n, const Vector& lo, const Vector& hi) {
  Zonotope out = z;
  // A little wider than asked: the part's box in state coordinates is rounded.
  const Vector a = (lo.array() - 1e-12).max(-1.0).matrix(), b = (hi.array() + 1e-12).min(1.0).matrix();
  const Vector mid = 0.5 * (a + b), half = 0.5 * (b - a);
  const auto G = z.generators.leftCols(n);
  out.center += G * mid;
  out.generators.leftCols(n) = G * half.asDiagonal();
  out.box += rounding_gamma(n + 2) * (G.cwiseAbs() * (mid.cwiseAbs() + half) + z.center.cwiseAbs());
  return out;
}

}  // namespace

CellAnalysis ClosedLoop::decide(const Vector& lo, const Vector& hi, Vector* sensitivity) {
  const task::Task& task = subject_.env.task();
  const bool whole = (lo.array() == -1.0).all() && (hi.array() == 1.0).all();
  auto view = [&](const Zonotope& z) { return whole ? z : restricted(z, n_, lo, hi); };
  auto blame = [&](const Zonotope& z) {
    if (sensitivity == nullptr) return;
    for (int i = 0; i < n_; ++i) (*sensitivity)[i] += z.generators.col(i).norm();
  };
  // The possible first-reach steps of this part: steps whose set may meet the target, up to the
  // first whose set is inside it.
  std::vector<int> first;
  bool reaches = false;
  const int main_last = static_cast<int>(main_.size()) - 1;
  // target_ stops before a step at which the main line certainly fails.
  const int judged = static_cast<int>(target_.size()) - 1;
  for (int k = 1; k <= judged && !reaches; ++k) {
    Relation r = target_[static_cast<std::size_t>(k)];
    if (r == Relation::unknown && !whole) r = relate(task.target(), view(main_[static_cast<std::size_t>(k)]));
    if (r == Relation::unknown) blame(view(main_[static_cast<std::size_t>(k)]));
    if (r != Relation::disjoint) first.push_back(k);
    reaches = r == Relation::inside;
  }
  // No step may meet the target before the trajectories certainly fail or the deadline: none
  // reaches.
  if (first.empty()) return {CellStatus::fail, judged, {}, {}};
  // A part whose trajectories do not all reach is undecided (its scenarios' certain failures are
  // not looked for: the sets of a part that may miss are rarely tight enough to show them).
  if (!reaches || main_last < T_) return {};
  // Each scenario is deadline-safe if its sets avoid every unsafe set and stay inside the limit
  // at every step 1..T; it fails if one of them certainly does not.
  bool all_safe = true, all_fail = true;
  const int distinct = reach_dependent_ ? static_cast<int>(first.size()) : std::min<int>(1, static_cast<int>(first.size()));
  for (int s = 0; s < distinct; ++s) {
    const int j = reach_dependent_ ? first[static_cast<std::size_t>(s)] : first.front();
    const int length = scenario_length(j);
    bool safe = length == T_, fails = length < T_;
    for (int k = 1; k <= length && (safe || !fails); ++k) {
      const Zonotope z = view(scenario_set(j, k));
      bool open = false;
      if (task.state_limit()) {
        const Relation r = relate(*task.state_limit(), z);
        if (r == Relation::disjoint) fails = true;
        if (r != Relation::inside) open = true;
      }
      for (const Region& unsafe : task.unsafe()) {
        const Relation r = relate(unsafe, z);
        if (r == Relation::inside) fails = true;
        if (r != Relation::disjoint) open = true;
      }
      if (open) {
        safe = false;
        blame(z);
      }
    }
    all_safe = all_safe && safe;
    all_fail = all_fail && fails;
    if (!all_safe && !all_fail) break;
  }
  if (all_safe) return {CellStatus::safe, first.back(), {}, {}};
  if (all_fail) return {CellStatus::fail, first.front(), {}, {}};
  return {};
}

CellAnalysis ClosedLoop::analyze(const Box& cell, int refine_depth) {
  main_.clear();
  main_.reserve(static_cast<std::size_t>(T_) + 1);
  distances_.clear();
  target_.assign(1, Relation::unknown);
  main_reach_.reset();
  branches_.assign(static_cast<std::size_t>(T_) + 1, std::nullopt);
  main_.push_back(Zonotope::from_box(cell.low(), cell.high()));
  if (needs_distances_) distances_.push_back(linearized_distance(main_[0], *target_center_));

  for (int t = 0; t < T_; ++t) {
    Zonotope next = step(main_.back(), t, main_reach_);
    const bool fails = certainly_fails(next);
    main_.push_back(std::move(next));
    const Zonotope& z = main_.back();
    const int k = t + 1;
    // Before any trajectory may have reached, a certain failure fails the whole cell.
    const bool none_reached = std::all_of(target_.begin() + 1, target_.end(),
                                          [](Relation r) { return r == Relation::disjoint; });
    if (fails && none_reached) return {CellStatus::fail, k, {}, {}};
    if (fails) break;
    const Relation r = relate(subject_.env.task().target(), z);
    target_.push_back(r);
    if (needs_distances_) distances_.push_back(linearized_distance(z, *target_center_));
    if (!main_reach_ && r == Relation::inside) main_reach_ = k;
  }
  const Vector whole_lo = Vector::Constant(n_, -1.0), whole_hi = Vector::Constant(n_, 1.0);
  CellAnalysis result;
  result.sensitivity = Vector::Zero(n_);
  const CellAnalysis whole = decide(whole_lo, whole_hi, &result.sensitivity);
  if (whole.status != CellStatus::undecided || refine_depth == 0) {
    result.status = whole.status;
    result.step = whole.step;
    return result;
  }
  // Undecided: the sets are affine in the cell's coordinates plus bounded terms, so parts of the
  // cell can be decided from them without another pass through the network.
  std::vector<int> free;
  for (int i = 0; i < n_; ++i)
    if (cell.high()[i] > cell.low()[i]) free.push_back(i);
  struct Piece {
    Vector lo, hi;
    int depth;
  };
  std::vector<Piece> stack{{whole_lo, whole_hi, 0}};
  const Vector center = cell.center(), half = cell.half_width();
  auto to_box = [&](const Vector& lo, const Vector& hi) {
    Vector a = cell.low(), b = cell.high();
    for (int i : free) {
      a[i] = lo[i] == -1.0 ? cell.low()[i] : center[i] + half[i] * lo[i];
      b[i] = hi[i] == 1.0 ? cell.high()[i] : center[i] + half[i] * hi[i];
    }
    return Box(a, b);
  };
  bool any = false;
  std::vector<Cell> parts;
  while (!stack.empty() && !free.empty()) {
    Piece piece = std::move(stack.back());
    stack.pop_back();
    Vector weight = Vector::Zero(n_);
    const CellAnalysis a = piece.depth == 0 ? whole : decide(piece.lo, piece.hi, &weight);
    if (piece.depth == 0) weight = result.sensitivity;
    if (a.status != CellStatus::undecided || piece.depth == refine_depth) {
      any = any || a.status != CellStatus::undecided;
      parts.push_back(Cell{to_box(piece.lo, piece.hi), a.status, a.step, piece.depth});
      continue;
    }
    int split = free.front();
    for (int i : free)
      if (weight[i] * (piece.hi[i] - piece.lo[i]) > weight[split] * (piece.hi[split] - piece.lo[split]))
        split = i;
    const double mid = 0.5 * (piece.lo[split] + piece.hi[split]);
    Piece left = piece, right = piece;
    left.hi[split] = right.lo[split] = mid;
    left.depth = right.depth = piece.depth + 1;
    stack.push_back(std::move(right));
    stack.push_back(std::move(left));
  }
  if (any) result.parts = std::move(parts);
  return result;
}

}  // namespace dsrl::verify
