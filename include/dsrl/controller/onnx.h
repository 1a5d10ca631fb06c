#pragma once
// ONNX controllers, written and read with Debian's libonnx (the onnx-ml protobuf messages).
//
// Written: opset 13, IR version 7; one input "obs" [rows, n] float, one output "action"
// [rows, m]; for a network with angle inputs first Gather (the angle columns), Cos, Sin and Concat
// of [obs, cos, sin]; per layer a Gemm (transB = 1, W stored out x in) and its activation (Relu,
// Tanh, Sigmoid, or none), then Mul and Add for the output map when there is one. Metadata goes
// into metadata_props.
//
// Read: any feed-forward chain from the graph's one non-constant input to its one output, made of
// Gemm (transA = 0, transB 0 or 1, alpha, beta, C a scalar or a vector), MatMul (by a constant on
// the right), Add and Mul by a constant scalar or vector, Relu, Tanh, Sigmoid, Identity, Flatten
// (axis 1), optionally after those angle features (a Gather of increasing input columns along
// the last axis, Cos and Sin of it, Concat of the input, the cosines and the sines: Network's angle
// inputs); constants are initializers or Constant nodes, float or double (int64 for the Gather's
// indices). The result is evaluated by Network, not by an ONNX runtime.

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "dsrl/controller/network.h"
#include "dsrl/controller/sac_export.h"

namespace dsrl::controller {

struct OnnxOptions {
  /// Rows of the input and output: 1 gives [1, n]; N > 1 gives [N, n]; 0 a symbolic first
  /// dimension named "batch".
  int batch = 1;
};

using MetadataProperties = std::vector<std::pair<std::string, std::string>>;

/// The serialized model. @throws InvalidArgument if options.batch < 0.
std::string to_onnx(const Network& network, const MetadataProperties& metadata,
                    const OnnxOptions& options = {});
/// Writes to_onnx(...) to path. @throws Error if the file cannot be written.
void write_onnx(const Network& network, const MetadataProperties& metadata, const std::string& path,
                const OnnxOptions& options = {});
/// The policy with metadata_properties(policy.metadata).
void write_onnx(const ExportedPolicy& policy, const std::string& path, const OnnxOptions& options = {});

struct ImportedController {
  Network network;
  MetadataProperties metadata;  ///< the model's metadata_props, in file order
  std::string input_name, output_name;
  /// True if the metadata carries dsrl's keys (parse them with parse_metadata_properties).
  bool has_dsrl_metadata() const;
};

/// Reads an ONNX controller from path.
/// @throws ParseError, one line naming the path: the file does not exist, is a directory or cannot
/// be opened (input_file_problem's line), is not an ONNX model (truncated, not protobuf, no graph),
/// or has an unsupported operator, attribute or shape, naming the node.
ImportedController read_onnx(const std::string& path);
/// The same from bytes in memory; `what` names them in errors.
ImportedController parse_onnx(const std::string& bytes, std::string_view what);

}  // namespace dsrl::controller
