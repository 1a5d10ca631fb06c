#pragma once
// Falsification (in the style of S-TaLiRo and Breach): search the initial box for closed-loop
// trajectories of smallest robustness, and report every initial state whose episode is not
// deadline-safe.
//
// The objective is rho(x0) = min(rho_spec, rho_limits) of the episode that env::rollout_batch plays
// from x0: rho_spec is the robustness (spec/evaluate.h) of the task's STL specification at the
// deadline (the one `dsrl task show` prints) on the trace s_0..s_n, rho_limits the smallest depth
// of s_1..s_n inside the state limit (+inf without one; -inf for a state that is not finite). On the
// derived specification (F over the target, G outside every unsafe set) rho > 0 implies a
// deadline-safe episode and rho < 0 one that is not (tests/verify/falsify_test.cpp checks it on
// random trajectories); a counterexample is judged by the episode's outcome, never by the sign.
//
// A search point is a Scenario: today its initial state; a piecewise-constant disturbance on the
// control grid would add its values per step to the same search vector.

#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include "dsrl/core/sets.h"
#include "dsrl/env/env.h"
#include "dsrl/env/rollout.h"
#include "dsrl/eval/evaluate.h"
#include "dsrl/spec/formula.h"
#include "dsrl/verify/subject.h"

namespace dsrl::verify {

enum class FalsifyMethod {
  random,     ///< uniform samples from the initial box, in batches (the baseline)
  global,     ///< the box's corners first (Breach-style), then BOBYQA and MLSL (docs/VERIFY.md)
  crs2,       ///< NLopt controlled random search with local mutation (CRS2-LM)
  isres,      ///< NLopt improved stochastic ranking evolution strategy
  direct_l,   ///< NLopt DIRECT-L (deterministic, locally biased)
  mlsl,       ///< NLopt MLSL on a low-discrepancy sequence, local COBYLA
  local,      ///< restarts of a local derivative-free search (NLopt BOBYQA) from random points
};

/// "random", "global", "crs2", "isres", "direct-l", "mlsl", "local".
std::string to_string(FalsifyMethod method);
/// @throws InvalidArgument listing the valid names.
FalsifyMethod parse_falsify_method(std::string_view name);
std::vector<std::string> falsify_method_names();

struct FalsifyConfig {
  FalsifyMethod method = FalsifyMethod::global;
  int budget = 1000;       ///< simulations (episodes) at most
  std::uint64_t seed = 0;  ///< same seed, same searches, same result
  /// Stop at the first counterexample (to count the simulations it takes).
  bool stop_at_first = false;
  /// Where to search (default: the task's initial box); must lie inside the initial box.
  std::optional<Box> search_box;
};

/// One point of the search space.
struct Scenario {
  Vector x0;
};

/// An initial state whose episode is not deadline-safe.
struct Counterexample {
  Vector x0;
  double robustness = 0.0;
  eval::Outcome outcome = eval::Outcome::miss;
  std::optional<int> reach_step, collision_step, failure_step;
  int simulation = 0;  ///< 1-based index of the simulation that found it
};

struct FalsifyResult {
  std::string method;
  int simulations = 0;  ///< episodes simulated
  /// 1-based index of the first simulation whose episode was not deadline-safe.
  std::optional<int> first_counterexample;
  double min_robustness = std::numeric_limits<double>::infinity();
  Vector worst_x0;                 ///< the initial state of min_robustness
  eval::Outcome worst_outcome = eval::Outcome::deadline_safe;
  env::Trajectory worst_trajectory;  ///< its episode
  std::vector<Counterexample> counterexamples;  ///< in the order found; distinct x0
  double seconds = 0.0;
};

/// The robustness of episodes of one task at one deadline (see the file comment).
class EpisodeRobustness {
 public:
  /// Parses task.spec(deadline). @throws InvalidArgument / ParseError if it does not parse.
  EpisodeRobustness(const task::Task& task, int deadline);
  /// rho of an episode's trajectory (its states s_0..s_n; a failed last state included).
  double operator()(const env::Trajectory& trajectory);
  const spec::Formula& formula() const { return formula_; }

 private:
  spec::Formula formula_;
  std::optional<Box> limits_;
  int signals_;
  std::vector<double> values_;
};

/// Searches subject's initial box. @throws InvalidArgument if budget < 1, the search box does
/// not fit the task's initial box, or the task's spec does not parse; rethrows what the policy
/// throws.
FalsifyResult falsify(const Subject& subject, const FalsifyConfig& config);

/// {"counterexamples":[{"x0":[...],"robustness":r,"outcome":"...","reach_step","collision_step",
/// "failure_step" (null if none),"simulation"}],"min_robustness":r,"simulations":n,
/// "first_counterexample" (null if none),"method","worst":{"x0","outcome"},"seconds"}. Robustness
/// values that are not finite (a diverged episode) are written as +-1.7976931348623157e308.
nlohmann::json to_json(const FalsifyResult& result);

/// Writes DIR/counterexamples.csv, DIR/worst.csv (the worst episode's trajectory) and
/// DIR/falsify.json (to_json), creating DIR. @throws Error if a file cannot be written.
void write_falsify_directory(const std::string& dir, const FalsifyResult& result, int state_dim);

/// One row per counterexample: simulation, x0_1..x0_n, robustness, outcome, reach_step,
/// collision_step, failure_step (empty if none).
void write_counterexamples_csv(std::ostream& out, const FalsifyResult& result, int state_dim);
/// One row per step of a trajectory: step, x_1..x_n, u_1..u_m (empty on the last row),
/// in_target, in_unsafe, outside_limits (0/1).
void write_trajectory_csv(std::ostream& out, const env::Trajectory& trajectory);

}  // namespace dsrl::verify
