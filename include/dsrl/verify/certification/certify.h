#pragma once
// Certification of a controller on a linear plant: which part of the initial box is guaranteed
// deadline-safe, which part guaranteed not, under env's semantics (docs/SEMANTICS.md).
//
// The initial box is cut into cells. For a cell, the closed loop is over-approximated step by step
// by a zonotope: the plant's exact zero-order-hold map x' = Ad x + Bd u is applied exactly, the
// network is bounded for every input in the set (CertifyConfig::bounds: interval bound
// propagation, symbolic zonotope propagation (DeepZ: each unstable ReLU, tanh or sigmoid gets a
// linear relaxation with a fresh error term) intersected with it, or CROWN-style linear bounds by
// back-substitution as well), the action box's clip is relaxed the same way, and
// the observation's extra entries follow the trajectory: the time left exactly, the distances
// behind the balance and reward history linearised with a sound remainder, the reached flag from
// which steps certainly or possibly reached. Rounding is covered by stated margins (the network's
// float evaluation, the plant's double arithmetic, the set tests; docs/VERIFY.md).
//
// A cell is certified deadline-safe when its set is inside the target at some step k <= T and
// disjoint from every unsafe set and inside the state limit at every step 1..T; certified failing
// when its set misses the target at every step, or lies inside an unsafe set or outside the limit
// at some step. Parts of an undecided cell are first decided from its sets (they are affine in the
// cell's coordinates); the undecided rest is bisected (largest first) until the undecided volume
// is below the tolerance or a budget runs out.

#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "dsrl/core/sets.h"
#include "dsrl/verify/certification/bounds.h"
#include "dsrl/verify/subject.h"

namespace dsrl::verify {

enum class CellStatus { safe, fail, undecided };
/// "safe", "fail", "undecided".
std::string to_string(CellStatus status);

struct CertifyConfig {
  /// Stop when the undecided part of the box's volume is at most this.
  double tolerance = 0.001;
  double max_seconds = 60.0;  ///< wall clock (the result depends on the machine when it binds)
  std::int64_t max_cells = 10'000'000;  ///< cells analysed at most (deterministic budget)
  int max_depth = 60;  ///< bisections of one cell at most
  /// The box to certify (default: the task's initial box); must lie inside the initial box.
  std::optional<Box> box;
  /// How the network is bounded at each step (bounds.h). linear is the tightest per cell but so much
  /// slower that zonotope decides more of the box in the same time on trained networks
  /// (docs/VERIFY.md, "Measured").
  BoundMethod bounds = BoundMethod::zonotope;
  /// An undecided cell's sets are affine in its coordinates: up to 2^refine_depth parts of it are
  /// decided from them before the undecided ones are analysed again (0: plain bisection).
  int refine_depth = 4;
  /// Worker threads (1..256); the result does not depend on them (only how fast it comes).
  int threads = 1;
};

struct Cell {
  Box box;
  CellStatus status = CellStatus::undecided;
  /// safe: the first step whose set is inside the target; fail: the step that decided it (the
  /// first step in an unsafe set or outside the limit, or T when the target is missed throughout).
  int step = 0;
  int depth = 0;
};

struct CertifyResult {
  std::string task;
  int deadline = 0;
  /// Fractions of the box's volume (over its coordinates of non-zero width).
  double certified_safe_fraction = 0.0;  ///< a lower bound on the deadline-safe fraction
  double certified_fail_fraction = 0.0;  ///< so 1 - this is an upper bound
  double undecided_fraction = 1.0;
  std::int64_t cells = 0;  ///< cells analysed (every bisection analyses two)
  double seconds = 0.0;
  /// Why it stopped: "decided" (no undecided cell left), "tolerance", "max-seconds",
  /// "max-cells", "max-depth" (only cells at the depth limit were left undecided).
  std::string stopped_by;
  std::vector<Cell> leaves;  ///< the partition of the box at the end

  /// The status of the leaf containing x (the first in order if x lies on a shared face), or
  /// nothing if x is outside the box.
  std::optional<CellStatus> status_at(const Eigen::Ref<const Vector>& x) const;
};

/// Certifies subject's initial box (or config.box).
/// @throws InvalidArgument with one line if the plant is not linear, the subject has no network
/// (a discrete-action policy), the observation carries rewards it cannot bound (reward
/// `distance`, `stl` or `native` on `rmdp`), a budget is not positive, refine_depth is not in
/// 0..20 or threads not in 1..256.
CertifyResult certify(const Subject& subject, const CertifyConfig& config);

/// {"certified_safe_fraction","certified_fail_fraction","undecided_fraction","cells","seconds",
/// "task","deadline","stopped_by","leaves" (the number of cells of the final partition)}.
nlohmann::json to_json(const CertifyResult& result);

/// One row per leaf: low_1..low_n, high_1..high_n, status, step, depth.
void write_cells_csv(std::ostream& out, const CertifyResult& result);

/// A 2-D slice through the leaves: coordinates `x` and `y` (0-based), the others fixed at `at`
/// (n entries; its x and y entries are ignored), coloured by status. Writes PNG_PATH, and beside
/// it PNG_PATH's stem with .dat and .gp, and runs gnuplot.
/// @throws InvalidArgument on a bad coordinate or size; Error if a file cannot be written or
/// gnuplot fails (naming its log).
void plot_cells_slice(const CertifyResult& result, int x, int y, const Vector& at,
                      const std::string& png_path);

}  // namespace dsrl::verify
