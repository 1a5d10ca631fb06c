#pragma once

#include <algorithm>
#include <memory>
#include <optional>
#include <vector>

#include "dsrl/reward/reward.h"

namespace dsrl::reward {

/// The termination rule of the rewards with a per-step cost (reward.h): continuing steps pay at
/// least `floor`; a step that ends the episode early pays floor for itself and every step left.
struct TerminationRule {
  bool enabled = true;
  double floor = 0.0;
  int deadline = 1;

  double apply(double r, const Transition& tr) const {
    if (!enabled) return r;
    if (tr.collision || tr.failure) return floor * static_cast<double>(deadline - tr.t + 1);
    return std::max(r, floor);
  }
};

/// The corners of a bounded box (all of them up to 12 dimensions, else 4096 drawn with a fixed
/// seed) and its centre: where a reward's floor is looked for.
std::vector<Vector> probe_points(const Box& box);

/// A region measured in the scaled metric |(x - y) / h| (entry by entry): signed_distance is the
/// signed distance from x to the set in that metric, positive outside and negative inside, as
/// Region::signed_distance is in the Euclidean one (a ball becomes an axis-aligned ellipsoid, and
/// so does a ball over chosen coordinates in those coordinates; a polytope's rows are scaled and it
/// keeps Polytope::signed_distance's form; an expression set keeps g(x), which has no metric; for
/// a union, the smallest over its members). Storage is sized on construction; signed_distance
/// does not allocate.
class ScaledRegion {
 public:
  /// @throws InvalidArgument if h has the wrong size or an entry is not > 0 and finite.
  ScaledRegion(const Region& region, const Vector& h);
  double signed_distance(const Eigen::Ref<const Vector>& x) const;

 private:
  struct Member {
    Region::Kind kind;
    Vector center, semi_axes;  // ball, ball over dims: the ellipsoid in scaled coordinates
    std::vector<int> dims;     // ball over dims: its coordinates
    mutable Vector offset_on_dims;  // ball over dims: scratch
    std::optional<Box> box;
    std::optional<Polytope> polytope;         // scaled rows a_i * h
    std::optional<ExpressionSet> expression;  // evaluated on x itself
    Vector normal;             // half-space a * h
    double offset = 0.0;       // half-space b
    double normal_norm = 1.0;
  };
  double ellipsoid(const Member& m, const Eigen::Ref<const Vector>& z) const;

  Vector h_;
  std::vector<Member> members_;
  mutable Vector z_, p_;  ///< scratch
};

/// The signed distance from p (relative to the centre) to the boundary of the axis-aligned
/// ellipsoid with semi-axes e, negative inside (exposed for tests).
double ellipsoid_signed_distance(const Eigen::Ref<const Vector>& p, const Eigen::Ref<const Vector>& e);

/// Baseline 1, the dense STL reward in the reading `parameters.stl_variant` (stl_reward.cpp).
std::unique_ptr<Reward> make_stl_reward(const task::Task& task, int deadline,
                                        const RewardParameters& parameters);

}  // namespace dsrl::reward
