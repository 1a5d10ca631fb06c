#pragma once
// Sound bounds on a controller network over a set of inputs: interval bound propagation and
// symbolic zonotope propagation (DeepZ, Singh et al. 2018), intersected neuron by neuron, with a
// margin for the network's float evaluation (any summation order, with or without FMA; tanh and
// sigmoid within kFloatActivationError of the exact function).

#include <optional>

#include "dsrl/controller/network.h"
#include "dsrl/verify/certification/bounds.h"
#include "dsrl/verify/subject.h"
#include "zonotope_internal.h"

namespace dsrl::verify {

/// A bound on |computed - exact| of one float tanh or sigmoid (Eigen's vectorised float tanh and
/// 1 / (1 + expf(-x)) are within a few units in the last place; tests/verify check the bound on a
/// dense grid).
inline constexpr double kFloatActivationError = 2e-6;

struct NetworkImageOptions {
  BoundMethod method = BoundMethod::linear;
  /// Clip the output to this box afterwards (what env does with an action), if given.
  const Box* clip = nullptr;
  /// If given, receive interval bounds on the output (before the clip) that hold independently
  /// of the returned set: the returned set's hull may be wider.
  Vector* interval_low = nullptr;
  Vector* interval_high = nullptr;
};

/// A set containing network(x) as the policy computes it, for every x in `input` (one row per
/// network input). The result has the input's first `shared` columns (the noise symbols the
/// caller keeps, with their coefficients) and an interval part holding everything else: the
/// relaxations' fresh terms, the input's other columns, the margins.
Zonotope network_image(const controller::Network& network, const Zonotope& input, int shared,
                       const NetworkPrecision& precision, const NetworkImageOptions& options = {});

/// The row-wise relaxation of an element-wise activation on rows whose values lie in [lo, hi]:
/// y = lambda x + mu + beta e_new (a fresh column per relaxed row), with the interval bounds of y
/// written back into lo, hi. Exposed for tests.
void relax_activation(controller::Activation activation, Zonotope& z, Vector& lo, Vector& hi);

}  // namespace dsrl::verify
