#pragma once
// Sound bounds on a controller network's outputs over a box of inputs, as the network is evaluated
// in float (docs/VERIFY.md, "Floating point"): interval bound propagation (IBP), symbolic zonotope
// propagation (DeepZ) intersected with it neuron by neuron, or in addition linear bounds by
// back-substitution (CROWN / DeepPoly) for every neuron and the outputs.

#include <string>
#include <string_view>

#include "dsrl/controller/network.h"
#include "dsrl/core/sets.h"
#include "dsrl/verify/subject.h"

namespace dsrl::verify {

enum class BoundMethod {
  interval,  ///< IBP
  zonotope,  ///< DeepZ and IBP
  linear,    ///< CROWN-style back-substitution, DeepZ and IBP (the tightest, the slowest)
};

/// "interval", "zonotope", "linear".
std::string to_string(BoundMethod method);
/// @throws InvalidArgument listing the valid names.
BoundMethod parse_bound_method(std::string_view name);

struct OutputBounds {
  Vector low, high;
};

/// Bounds that contain network(x), computed in float in any order, for every x in `inputs`.
/// @throws InvalidArgument if the box's dimension differs from the network's input size.
OutputBounds network_output_bounds(const controller::Network& network, const Box& inputs,
                                   BoundMethod method = BoundMethod::linear,
                                   const NetworkPrecision& precision = {});

}  // namespace dsrl::verify
