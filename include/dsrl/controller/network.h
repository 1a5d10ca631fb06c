#pragma once
// A feed-forward controller network as a plain value: optional angle features, dense layers
// y = act(W x + b), then an optional element-wise output map z = scale .* y + offset. This is what
// dsrl exports (ONNX, POLAR, YAML, C), what it imports from ONNX, and what a verifier bounds.
//
// Angle features. A network with angle inputs a_1 < .. < a_m feeds its first layer
// f(x) = [x_1 .. x_k, cos x_{a_1} .. cos x_{a_m}, sin x_{a_1} .. sin x_{a_m}] (k + 2m entries)
// instead of x: the policy of a task that observes angles as (cos, sin) taking the angle itself.
// No affine layer expresses f, so the formats that take only affine input layers (POLAR, Verisig)
// and the interval bounds refuse such networks; ONNX (Gather, Cos, Sin, Concat) and C take them.
//
// The parameters are stored in double (exact for anything that came from float) with a float copy
// made once at construction, so float and double evaluation cost the same and allocate nothing
// through an Evaluator.

#include <Eigen/Core>
#include <string>
#include <string_view>
#include <vector>

#include "dsrl/core/sets.h"
#include "dsrl/nn/mlp.h"

namespace dsrl::controller {

enum class Activation { identity, relu, tanh, sigmoid };

/// "identity", "relu", "tanh", "sigmoid".
std::string to_string(Activation activation);
/// @throws InvalidArgument listing the valid names.
Activation parse_activation(std::string_view name);

/// One dense layer: activation(weight * x + bias); weight is out x in.
struct Layer {
  Matrix weight;
  Vector bias;
  Activation activation = Activation::identity;

  int input_size() const { return static_cast<int>(weight.cols()); }
  int output_size() const { return static_cast<int>(weight.rows()); }
};

class Network {
 public:
  /// Layers in order; output_scale / output_offset empty means 1 / 0 (no output map);
  /// angle_inputs the inputs whose cos and sin the first layer takes (see the top of this file;
  /// empty: none, the first layer takes the input itself).
  /// @throws InvalidArgument if there is no layer, a layer is empty, a bias size differs from its
  /// layer's rows, consecutive sizes do not chain, the output map has the wrong size, a value is
  /// not finite, or the angle inputs are not increasing or not inputs (the first layer must take
  /// k + 2m values for k >= 1 inputs).
  explicit Network(std::vector<Layer> layers, Vector output_scale = {}, Vector output_offset = {},
                   std::vector<int> angle_inputs = {});

  /// The same function as an nn::Mlp: its hidden activation on every hidden layer, a linear output.
  static Network from_mlp(const nn::Mlp<float>& mlp);

  /// The network's inputs (the first layer takes input_size() + 2 * angle_inputs().size()).
  int input_size() const {
    return layers_.front().input_size() - 2 * static_cast<int>(angle_inputs_.size());
  }
  /// 0-based, increasing: the inputs whose cos and sin the first layer takes.
  const std::vector<int>& angle_inputs() const { return angle_inputs_; }
  bool has_angle_inputs() const { return !angle_inputs_.empty(); }
  int output_size() const { return layers_.back().output_size(); }
  int num_layers() const { return static_cast<int>(layers_.size()); }
  const std::vector<Layer>& layers() const { return layers_; }
  const Layer& layer(int l) const { return layers_.at(static_cast<std::size_t>(l)); }
  /// output_size() entries (ones when there is no output map).
  const Vector& output_scale() const { return output_scale_; }
  /// output_size() entries (zeros when there is no output map).
  const Vector& output_offset() const { return output_offset_; }
  /// False when the output map is the identity (scale 1, offset 0).
  bool has_output_map() const;
  /// Widest layer input or output (for scratch buffers).
  int max_width() const;

  /// The output for one input (allocates; use an Evaluator in loops).
  /// @throws InvalidArgument if x has the wrong size.
  Vector evaluate(const Eigen::Ref<const Vector>& x) const;
  Eigen::VectorXf evaluate(const Eigen::Ref<const Eigen::VectorXf>& x) const;

  /// Floating-point operations of one evaluation: 2 per weight (multiply-add), 1 per bias, and per
  /// output of an output map 2; activations and angle features are not counted.
  double flops() const;

  /// The float copy of layer l's parameters (what the float evaluation uses).
  const Eigen::MatrixXf& weight_f(int l) const { return weight_f_.at(static_cast<std::size_t>(l)); }
  const Eigen::VectorXf& bias_f(int l) const { return bias_f_.at(static_cast<std::size_t>(l)); }
  const Eigen::VectorXf& output_scale_f() const { return output_scale_f_; }
  const Eigen::VectorXf& output_offset_f() const { return output_offset_f_; }

 private:
  std::vector<Layer> layers_;
  Vector output_scale_, output_offset_;
  std::vector<int> angle_inputs_;
  std::vector<Eigen::MatrixXf> weight_f_;
  std::vector<Eigen::VectorXf> bias_f_;
  Eigen::VectorXf output_scale_f_, output_offset_f_;
};

/// Evaluates a network in precision T (float or double) without allocating. Keeps a reference to
/// the network: the network must outlive it.
template <class T>
class Evaluator {
 public:
  using VectorT = Eigen::Matrix<T, Eigen::Dynamic, 1>;
  explicit Evaluator(const Network& network);

  /// out <- network(in). @throws InvalidArgument on wrong sizes.
  void operator()(const Eigen::Ref<const VectorT>& in, Eigen::Ref<VectorT> out);

 private:
  const Network* network_;
  VectorT a_, b_;
};

}  // namespace dsrl::controller
