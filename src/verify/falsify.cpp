#include "dsrl/verify/falsification/falsify.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlopt.h>

#include <Eigen/Cholesky>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <cmath>
#include <limits>
#include <set>

#include "dsrl/core/error.h"
#include "dsrl/spec/evaluate.h"
#include "dsrl/spec/parser.h"

namespace dsrl::verify {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

const std::vector<std::pair<FalsifyMethod, const char*>>& method_table() {
  static const std::vector<std::pair<FalsifyMethod, const char*>> table = {
      {FalsifyMethod::random, "random"}, {FalsifyMethod::global, "global"},
      {FalsifyMethod::crs2, "crs2"},     {FalsifyMethod::isres, "isres"},
      {FalsifyMethod::direct_l, "direct-l"}, {FalsifyMethod::mlsl, "mlsl"},
      {FalsifyMethod::local, "local"}};
  return table;
}

}  // namespace

std::string to_string(FalsifyMethod method) {
  for (const auto& [m, name] : method_table())
    if (m == method) return name;
  DSRL_ASSERT(false);
  return "";
}

std::vector<std::string> falsify_method_names() {
  std::vector<std::string> names;
  for (const auto& entry : method_table()) names.emplace_back(entry.second);
  return names;
}

FalsifyMethod parse_falsify_method(std::string_view name) {
  for (const auto& [m, text] : method_table())
    if (name == text) return m;
  throw InvalidArgument(fmt::format("unknown falsification method '{}' (expected one of: {})", name,
                                    fmt::join(falsify_method_names(), ", ")));
}

// ---------------------------------------------------------------------------------------------

EpisodeRobustness::EpisodeRobustness(const task::Task& task, int deadline)
    : formula_(spec::parse_formula(task.spec(deadline), task.signal_names())),
      limits_(task.state_limit()),
      signals_(task.state_dim()) {}

double EpisodeRobustness::operator()(const env::Trajectory& trajectory) {
  DSRL_ASSERT(!trajectory.states.empty());
  double limit = kInf;
  for (std::size_t k = 0; k < trajectory.states.size(); ++k) {
    const Vector& x = trajectory.states[k];
    if (!x.allFinite()) return -kInf;
    if (k == 0 || !limits_) continue;
    const double depth = (x - limits_->low()).cwiseMin(limits_->high() - x).minCoeff();
    limit = std::min(limit, depth);
  }
  values_.resize(trajectory.states.size() * static_cast<std::size_t>(signals_));
  for (std::size_t k = 0; k < trajectory.states.size(); ++k)
    for (int i = 0; i < signals_; ++i)
      values_[k * static_cast<std::size_t>(signals_) + static_cast<std::size_t>(i)] =
          trajectory.states[k][i];
  const spec::Trace trace(signals_, values_);
  const double rho = spec::robustness(formula_, trace, 0);
  return std::isnan(rho) ? -kInf : std::min(rho, limit);
}

// ---------------------------------------------------------------------------------------------

namespace {

// Plays episodes from given initial states in batches and keeps what the search needs.
class Simulator {
 public:
  Simulator(const Subject& subject, const FalsifyConfig& config, FalsifyResult& result)
      : subject_(subject),
        budget_(config.budget),
        stop_at_first_(config.stop_at_first),
        result_(result),
        robustness_(subject.env.task(), subject.env.deadline()),
        policy_(subject.policy()),
        envs_(static_cast<std::size_t>(env::kMaxPolicyBatch), subject.env),
        scratch_(subject.env, env::kMaxPolicyBatch),
        summaries_(static_cast<std::size_t>(env::kMaxPolicyBatch)),
        trajectories_(static_cast<std::size_t>(env::kMaxPolicyBatch)) {
    require(policy_ != nullptr, "falsify: the policy factory made no policy");
  }

  int remaining() const { return budget_ - result_.simulations; }
  bool done() const { return remaining() <= 0 || (stop_at_first_ && result_.first_counterexample); }

  /// Robustness of each episode (at most remaining() are played; the rest get +inf).
  void evaluate(std::span<const Vector> x0, std::span<double> rho) {
    std::size_t begin = 0;
    while (begin < x0.size()) {
      const std::size_t count = std::min<std::size_t>(
          {x0.size() - begin, static_cast<std::size_t>(env::kMaxPolicyBatch),
           static_cast<std::size_t>(std::max(0, remaining()))});
      if (count == 0) break;
      env::rollout_batch(envs_, *policy_, x0.subspan(begin, count), summaries_, scratch_,
                         trajectories_);
      for (std::size_t i = 0; i < count; ++i) {
        rho[begin + i] = record(x0[begin + i], summaries_[i], trajectories_[i]);
      }
      begin += count;
    }
    for (; begin < x0.size(); ++begin) rho[begin] = kInf;
  }

  double evaluate_one(const Vector& x0) {
    double rho = kInf;
    evaluate(std::span<const Vector>(&x0, 1), std::span<double>(&rho, 1));
    return rho;
  }

 private:
  double record(const Vector& x0, const env::EpisodeSummary& summary,
                const env::Trajectory& trajectory) {
    const int index = ++result_.simulations;
    const double rho = robustness_(trajectory);
    const eval::Outcome outcome = eval::classify(summary);
    if (rho < result_.min_robustness || result_.worst_x0.size() == 0) {
      result_.min_robustness = rho;
      result_.worst_x0 = x0;
      result_.worst_outcome = outcome;
      result_.worst_trajectory = trajectory;
    }
    if (outcome != eval::Outcome::deadline_safe) {
      if (!result_.first_counterexample) result_.first_counterexample = index;
      std::vector<double> key(x0.data(), x0.data() + x0.size());
      if (seen_.insert(std::move(key)).second) {
        result_.counterexamples.push_back(Counterexample{x0, rho, outcome, summary.reach_step,
                                                         summary.collision_step,
                                                         summary.failure_step, index});
      }
    }
    return rho;
  }

  const Subject& subject_;
  int budget_;
  bool stop_at_first_;
  FalsifyResult& result_;
  EpisodeRobustness robustness_;
  std::unique_ptr<env::Policy> policy_;
  std::vector<env::Env> envs_;
  env::RolloutScratch scratch_;
  std::vector<env::EpisodeSummary> summaries_;
  std::vector<env::Trajectory> trajectories_;
  std::set<std::vector<double>> seen_;
};

// The search box's free coordinates, mapped to the unit cube for the optimisers.
struct SearchSpace {
  Box box;
  std::vector<int> free;

  explicit SearchSpace(Box b) : box(std::move(b)) {
    for (int i = 0; i < box.dim(); ++i)
      if (box.high()[i] > box.low()[i]) free.push_back(i);
  }
  int dim() const { return static_cast<int>(free.size()); }
  Vector point(const double* z) const {
    Vector x = box.low();
    for (std::size_t k = 0; k < free.size(); ++k) {
      const int i = free[k];
      x[i] = std::clamp(box.low()[i] + z[k] * (box.high()[i] - box.low()[i]), box.low()[i],
                        box.high()[i]);
    }
    return x;
  }
};

void random_search(Simulator& sim, const SearchSpace& space, Rng& rng) {
  std::vector<Vector> batch;
  std::vector<double> rho;
  while (!sim.done()) {
    const auto count = static_cast<std::size_t>(std::min(sim.remaining(), env::kMaxPolicyBatch));
    batch.resize(count, Vector(space.box.dim()));
    for (Vector& x : batch) space.box.sample(rng, x);
    rho.resize(count);
    sim.evaluate(batch, rho);
  }
}

// The box's corners first, as Breach's global Nelder-Mead does: controllers trained on a box fail
// most often at its extreme states. The next corner is the one a first-order response surface
// (least squares of rho on the corners seen so far, slopes lightly shrunk) predicts lowest, so the
// search walks towards the corners of falling robustness; ties go in a seeded random order.
// Returns the unit-cube point of the smallest robustness seen (the corner the local search starts from).
std::vector<double> corner_phase(Simulator& sim, const SearchSpace& space, Rng& rng, int max_corners) {
  const int d = space.dim();
  std::vector<std::vector<double>> candidates;
  const bool all = d < 20 && (std::int64_t{1} << d) <= max_corners;
  if (all) {
    for (std::int64_t mask = 0; mask < (std::int64_t{1} << d); ++mask) {
      std::vector<double> z(static_cast<std::size_t>(d));
      for (int k = 0; k < d; ++k) z[static_cast<std::size_t>(k)] = (mask >> k) & 1 ? 1.0 : 0.0;
      candidates.push_back(std::move(z));
    }
  } else {
    std::set<std::vector<double>> drawn;
    while (static_cast<int>(drawn.size()) < max_corners) {
      std::vector<double> z(static_cast<std::size_t>(d));
      for (double& v : z) v = rng.uniform() < 0.5 ? 0.0 : 1.0;
      drawn.insert(std::move(z));
    }
    candidates.assign(drawn.begin(), drawn.end());
  }
  std::shuffle(candidates.begin(), candidates.end(), rng);

  std::vector<bool> visited(candidates.size(), false);
  std::vector<double> best(static_cast<std::size_t>(d), 0.5);
  double best_rho = kInf;
  // Rows [1, s_1..s_d] with s = 2z - 1 on the corners seen; rho at a corner that diverged is
  // left out of the fit (it is a counterexample already).
  auto features = [&](const std::vector<double>& z) {
    Vector f(d + 1);
    f[0] = 1.0;
    for (int k = 0; k < d; ++k) f[k + 1] = 2.0 * z[static_cast<std::size_t>(k)] - 1.0;
    return f;
  };
  Vector weights = Vector::Zero(d + 1);
  // The normal equations, accumulated one corner at a time; the slopes' ridge keeps them
  // solvable before d + 1 corners are seen.
  Eigen::MatrixXd normal = Eigen::MatrixXd::Zero(d + 1, d + 1);
  normal.diagonal().tail(d).array() = 1e-3;
  Vector moments = Vector::Zero(d + 1);
  for (std::size_t step = 0; step < candidates.size() && !sim.done(); ++step) {
    std::size_t next = candidates.size();
    double lowest = kInf;
    for (std::size_t c = 0; c < candidates.size(); ++c) {
      if (visited[c]) continue;
      const double predicted = features(candidates[c]).dot(weights);
      if (next == candidates.size() || predicted < lowest - 1e-12) {
        next = c;
        lowest = predicted;
      }
    }
    visited[next] = true;
    const double rho = sim.evaluate_one(space.point(candidates[next].data()));
    if (rho < best_rho) {
      best_rho = rho;
      best = candidates[next];
    }
    if (!std::isfinite(rho)) continue;
    const Vector f = features(candidates[next]);
    normal += f * f.transpose();
    moments += rho * f;
    weights = normal.ldlt().solve(moments);
  }
  return best;
}

struct Objective {
  Simulator* sim;
  const SearchSpace* space;
  nlopt_opt opt;
};

double objective(unsigned n, const double* z, double* /*gradient*/, void* data) {
  auto* o = static_cast<Objective*>(data);
  DSRL_ASSERT(static_cast<int>(n) == o->space->dim());
  if (o->sim->done()) {
    nlopt_force_stop(o->opt);
    return kInf;
  }
  const double rho = o->sim->evaluate_one(o->space->point(z));
  if (o->sim->done()) nlopt_force_stop(o->opt);
  // The optimisers need finite values: a diverged episode is the worst there is.
  return std::isfinite(rho) ? rho : (rho < 0 ? -std::numeric_limits<double>::max() : 1e300);
}

// Runs `algorithm` from `start` (unit-cube coordinates) on the remaining budget; `local` is the
// local optimiser MLSL refines with.
void run_nlopt(Simulator& sim, const SearchSpace& space, nlopt_algorithm algorithm,
               std::vector<double>& start, std::optional<nlopt_algorithm> local,
               std::uint64_t seed) {
  const unsigned d = static_cast<unsigned>(space.dim());
  nlopt_opt opt = nlopt_create(algorithm, d);
  require(opt != nullptr, "falsify: NLopt could not create its optimiser");
  struct Guard {
    nlopt_opt o;
    nlopt_opt l = nullptr;
    ~Guard() {
      nlopt_destroy(o);
      if (l != nullptr) nlopt_destroy(l);
    }
  } guard{opt};
  const std::vector<double> lower(d, 0.0), upper(d, 1.0);
  nlopt_set_lower_bounds(opt, lower.data());
  nlopt_set_upper_bounds(opt, upper.data());
  Objective data{&sim, &space, opt};
  nlopt_set_min_objective(opt, objective, &data);
  nlopt_set_maxeval(opt, sim.remaining());
  // A robustness below 0 is what falsification looks for; going further refines the worst case.
  nlopt_set_xtol_rel(opt, 1e-10);
  if (local) {
    guard.l = nlopt_create(*local, d);
    nlopt_set_xtol_rel(guard.l, 1e-4);
    nlopt_set_maxeval(guard.l, 20 * static_cast<int>(d) + 20);
    nlopt_set_local_optimizer(opt, guard.l);
  }
  if (nlopt_get_algorithm(opt) == NLOPT_LN_BOBYQA || nlopt_get_algorithm(opt) == NLOPT_LN_COBYLA ||
      nlopt_get_algorithm(opt) == NLOPT_LN_NELDERMEAD) {
    const std::vector<double> step(d, 0.25);
    nlopt_set_initial_step(opt, step.data());
  }
  nlopt_srand(static_cast<unsigned long>(seed));
  double value = 0.0;
  nlopt_optimize(opt, start.data(), &value);  // any result: the simulator kept what it saw
}

}  // namespace

FalsifyResult falsify(const Subject& subject, const FalsifyConfig& config) {
  require(config.budget >= 1, "falsify: the budget must be at least 1 simulation (got {})",
          config.budget);
  const task::Task& task = subject.env.task();
  const Box box = config.search_box.value_or(task.initial());
  require(box.dim() == task.state_dim() &&
              (box.low().array() >= task.initial().low().array()).all() &&
              (box.high().array() <= task.initial().high().array()).all(),
          "falsify: the search box must lie inside task '{}''s initial box", task.name());
  const auto start = std::chrono::steady_clock::now();
  FalsifyResult result;
  result.method = to_string(config.method);
  Simulator sim(subject, config, result);
  const SearchSpace space(box);
  Rng rng(config.seed);

  if (space.dim() == 0) {
    sim.evaluate_one(box.low());
  } else if (config.method == FalsifyMethod::random) {
    random_search(sim, space, rng);
  } else {
    std::optional<std::vector<double>> first_start;
    if (config.method == FalsifyMethod::global)
      first_start = corner_phase(sim, space, rng, std::max(1, std::min(256, config.budget / 2)));
    // Restarts: each run of the optimiser gets the budget that is left and a new start.
    for (std::uint64_t restart = 0; !sim.done(); ++restart) {
      std::vector<double> z(static_cast<std::size_t>(space.dim()));
      for (double& v : z) v = restart == 0 ? 0.5 : rng.uniform();
      if (restart == 0 && first_start) z = *first_start;
      const std::uint64_t seed = config.seed * 1'000'003 + restart;
      const int before = result.simulations;
      switch (config.method) {
        case FalsifyMethod::global:
          run_nlopt(sim, space, restart == 0 ? NLOPT_LN_BOBYQA : NLOPT_G_MLSL_LDS, z,
                    restart == 0 ? std::nullopt : std::optional(NLOPT_LN_BOBYQA), seed);
          break;
        case FalsifyMethod::crs2: run_nlopt(sim, space, NLOPT_GN_CRS2_LM, z, {}, seed); break;
        case FalsifyMethod::isres: run_nlopt(sim, space, NLOPT_GN_ISRES, z, {}, seed); break;
        case FalsifyMethod::direct_l:
          run_nlopt(sim, space, NLOPT_GN_DIRECT_L, z, {}, seed);
          break;
        case FalsifyMethod::mlsl:
          run_nlopt(sim, space, NLOPT_G_MLSL_LDS, z, NLOPT_LN_COBYLA, seed);
          break;
        case FalsifyMethod::local: run_nlopt(sim, space, NLOPT_LN_BOBYQA, z, {}, seed); break;
        case FalsifyMethod::random: DSRL_ASSERT(false);
      }
      // An optimiser that stopped without simulating (it had converged at once) must not make
      // the restarts loop forever: the start point itself counts as one simulation.
      if (result.simulations == before) sim.evaluate_one(space.point(z.data()));
    }
  }
  result.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

// ---------------------------------------------------------------------------------------------

namespace {

std::string step_text(const std::optional<int>& step) {
  return step ? std::to_string(*step) : std::string();
}

}  // namespace

namespace {

double finite(double x) {
  if (std::isfinite(x)) return x;
  return x < 0 ? std::numeric_limits<double>::lowest() : std::numeric_limits<double>::max();
}

nlohmann::json step_json(const std::optional<int>& step) {
  return step ? nlohmann::json(*step) : nlohmann::json(nullptr);
}

std::vector<double> entries(const Vector& v) { return {v.data(), v.data() + v.size()}; }

}  // namespace

nlohmann::json to_json(const FalsifyResult& r) {
  nlohmann::json counterexamples = nlohmann::json::array();
  for (const Counterexample& c : r.counterexamples) {
    counterexamples.push_back({{"x0", entries(c.x0)},
                               {"robustness", finite(c.robustness)},
                               {"outcome", eval::outcome_name(c.outcome)},
                               {"reach_step", step_json(c.reach_step)},
                               {"collision_step", step_json(c.collision_step)},
                               {"failure_step", step_json(c.failure_step)},
                               {"simulation", c.simulation}});
  }
  return {{"counterexamples", std::move(counterexamples)},
          {"min_robustness", finite(r.min_robustness)},
          {"simulations", r.simulations},
          {"first_counterexample", step_json(r.first_counterexample)},
          {"method", r.method},
          {"worst", {{"x0", entries(r.worst_x0)}, {"outcome", eval::outcome_name(r.worst_outcome)}}},
          {"seconds", r.seconds}};
}

void write_falsify_directory(const std::string& dir, const FalsifyResult& result, int state_dim) {
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) throw Error(fmt::format("--out {}: cannot create the directory: {}", dir, error.message()));
  auto write = [&](const std::string& name, auto&& body) {
    const std::string path = (std::filesystem::path(dir) / name).string();
    std::ofstream out(path, std::ios::trunc);
    if (!out) throw Error(fmt::format("{}: cannot write", path));
    body(out);
    if (!out) throw Error(fmt::format("{}: writing failed", path));
  };
  write("counterexamples.csv", [&](std::ostream& o) { write_counterexamples_csv(o, result, state_dim); });
  if (!result.worst_trajectory.states.empty())
    write("worst.csv", [&](std::ostream& o) { write_trajectory_csv(o, result.worst_trajectory); });
  write("falsify.json", [&](std::ostream& o) { o << to_json(result).dump(2) << '\n'; });
}

void write_counterexamples_csv(std::ostream& out, const FalsifyResult& result, int state_dim) {
  out << "simulation";
  for (int i = 1; i <= state_dim; ++i) out << ",x0_" << i;
  out << ",robustness,outcome,reach_step,collision_step,failure_step\n";
  for (const Counterexample& c : result.counterexamples) {
    DSRL_ASSERT(c.x0.size() == state_dim);
    out << c.simulation;
    for (int i = 0; i < state_dim; ++i) out << fmt::format(",{}", c.x0[i]);
    out << fmt::format(",{},{},{},{},{}\n", c.robustness, eval::outcome_name(c.outcome),
                       step_text(c.reach_step), step_text(c.collision_step),
                       step_text(c.failure_step));
  }
}

void write_trajectory_csv(std::ostream& out, const env::Trajectory& trajectory) {
  require(!trajectory.states.empty(), "trajectory: no states");
  const Eigen::Index n = trajectory.states.front().size();
  const Eigen::Index m = trajectory.actions.empty() ? 0 : trajectory.actions.front().size();
  out << "step";
  for (Eigen::Index i = 1; i <= n; ++i) out << ",x_" << i;
  for (Eigen::Index i = 1; i <= m; ++i) out << ",u_" << i;
  out << ",in_target,in_unsafe,outside_limits\n";
  for (std::size_t k = 0; k < trajectory.states.size(); ++k) {
    out << k;
    for (Eigen::Index i = 0; i < n; ++i) out << fmt::format(",{}", trajectory.states[k][i]);
    for (Eigen::Index i = 0; i < m; ++i) {
      out << ',';
      if (k < trajectory.actions.size()) out << fmt::format("{}", trajectory.actions[k][i]);
    }
    const env::StateMarks& mark = trajectory.marks[k];
    out << fmt::format(",{},{},{}\n", int(mark.in_target), int(mark.in_unsafe),
                       int(mark.outside_limits));
  }
}

}  // namespace dsrl::verify
