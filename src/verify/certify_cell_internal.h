#pragma once
// The closed loop of a network controller and a linear plant over one cell of initial states
// (verify/certification/certify.h describes what is over-approximated and how a cell is decided).

#include <optional>
#include <vector>

#include "dsrl/plant/plant.h"
#include "dsrl/verify/certification/certify.h"
#include "dsrl/verify/subject.h"
#include "region_internal.h"
#include "zonotope_internal.h"

namespace dsrl::verify {

struct CellAnalysis {
  CellStatus status = CellStatus::undecided;
  int step = 0;  ///< see Cell::step
  /// How much each initial coordinate contributed to the sets at the steps that stayed
  /// undecided: the coordinate to bisect is the largest.
  Vector sensitivity;
  /// An undecided cell that was partly decided from its sets: a partition of it (depth 0).
  std::vector<Cell> parts;
};

class ClosedLoop {
 public:
  /// @throws InvalidArgument (one line) for a plant that is not linear, a subject without a
  /// network, a task that observes angles, an observation whose reward entries it cannot bound.
  ClosedLoop(const Subject& subject, BoundMethod bounds);

  int state_dim() const { return n_; }
  /// Propagates the closed loop over the cell and decides it; an undecided cell is cut into up to
  /// 2^refine_depth parts decided from the same sets (CellAnalysis::parts).
  CellAnalysis analyze(const Box& cell, int refine_depth);

 private:
  // How the trajectories of the cell whose first reach is at step j (scenario j) go: their sets
  // at steps 1..T, or nothing after a step at which they certainly fail.
  const Zonotope& scenario_set(int j, int step);
  int scenario_length(int j);
  // Whether scenario j has sets of its own after step j (else it follows the main line), and
  // those sets, computed when first needed.
  bool own_line(int j) const;
  const std::vector<Zonotope>& branch(int j);
  // Decides the part of the last analysed cell whose coordinates, scaled to [-1, 1], lie in
  // [lo, hi], from the stored sets; adds the undecided steps' column norms to `sensitivity`.
  CellAnalysis decide(const Vector& lo, const Vector& hi, Vector* sensitivity);
  // The next set from x at time t (0-based) under scenario `reach` (the first reach step, or
  // none yet).
  Zonotope step(const Zonotope& x, int t, std::optional<int> reach);
  // The network input at time t for a set x under scenario `reach`.
  Zonotope network_input(const Zonotope& x, int t, std::optional<int> reach) const;
  AffineScalar balance(int t, int columns, std::optional<int> reach) const;
  AffineScalar history(int t, int entry, int columns, std::optional<int> reach) const;
  // Whether a set certainly fails (outside the limit, inside an unsafe set).
  bool certainly_fails(const Zonotope& z) const;

  const Subject& subject_;
  BoundMethod bounds_;
  const plant::LinearPlant* plant_;
  const controller::Network& network_;
  Box action_box_;
  int n_, m_, T_;
  env::ObservationKind observation_;
  reward::RewardKind reward_;
  double unit_;  ///< 1 / |R_reach|: the reward entries' unit
  double mu_;    ///< ds-pac's reach threshold
  std::optional<Vector> target_center_;
  bool needs_distances_;
  /// The observation depends on whether and when the target was reached (rmdp, rmdp-compact):
  /// each possible first-reach step is followed on its own.
  bool reach_dependent_;

  // Per cell. The main line: the trajectories not yet reached (until the first step whose set is
  // inside the target, main_reach_, after which they all have reached there), its sets at steps
  // 0..T (fewer after a certain failure), their relations to the target, their distances to its
  // centre. branches_[j]: for a step j < main_reach_ whose set may meet the target, the sets at
  // steps j+1..T of the trajectories that first reach there (reach-dependent observations; made
  // when a decision needs them).
  std::vector<Zonotope> main_;
  std::vector<Relation> target_;
  std::vector<AffineScalar> distances_;
  std::optional<int> main_reach_;
  std::vector<std::optional<std::vector<Zonotope>>> branches_;
};

}  // namespace dsrl::verify
