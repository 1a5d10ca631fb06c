#pragma once
// How a zonotope lies with respect to the sets of a task, decided so that the answer holds for
// the states env computes and for env's own membership tests (Ball::contains compares a squared
// norm computed in double: the tests keep a relative margin of 1e-12 from the boundary; Box::contains
// compares the coordinates exactly).
//
// Region is written against its public API. A region is a ball (exact tests on the zonotope) or,
// today, a box (exact tests on the hull). Where Region also offers is_box/box, is_half_space/
// half_space and members (unbounded boxes, half-spaces and unions), relate() uses them: exact tests
// for boxes and half-spaces, a ball over chosen coordinates tested as a ball on the zonotope's
// shadow there, a polytope inside when inside every row and disjoint when outside one, an
// expression set never decided (unknown), and for a union "inside some member" / "disjoint from
// every member".

#include <Eigen/Core>
#include <utility>

#include "dsrl/core/sets.h"
#include "zonotope_internal.h"

namespace dsrl::verify {

enum class Relation { inside, disjoint, unknown };

/// Where z lies with respect to region.
Relation relate(const Region& region, const Zonotope& z);
/// Where z lies with respect to a box (the state limit): inside, disjoint or unknown.
Relation relate(const Box& box, const Zonotope& z);

/// Bounds on min and max of ||x - c|| over z.
std::pair<double, double> distance_range(const Zonotope& z, const Vector& c);

/// A scalar bounded as c + coef . e + [lo, hi] over the zonotope's noise symbols e.
struct AffineScalar {
  double center = 0.0;
  Vector coef;  ///< one entry per noise symbol (fewer: the rest are 0)
  double lo = 0.0, hi = 0.0;

  /// The interval it lies in.
  std::pair<double, double> range() const;
};

AffineScalar constant_scalar(double value, int columns);
/// a - b, a + b, s a (s a constant), with the interval parts combined soundly.
AffineScalar operator-(const AffineScalar& a, const AffineScalar& b);
AffineScalar operator+(const AffineScalar& a, const AffineScalar& b);
AffineScalar scaled(const AffineScalar& a, double s);
/// One scalar that contains every one of `options` (their union): the first's symbolic part and an
/// interval part wide enough for the others. Precondition: options not empty.
AffineScalar hull_of(const std::vector<AffineScalar>& options);

/// d(x) = ||x - c|| over z as a linear function of z's noise symbols with a remainder: the tangent
/// of the norm at z's centre (d is convex, so the remainder is >= 0) and a bound on the remainder
/// from d's curvature (1 / d) or, near c, its Lipschitz constant (1).
AffineScalar linearized_distance(const Zonotope& z, const Vector& c);

}  // namespace dsrl::verify
