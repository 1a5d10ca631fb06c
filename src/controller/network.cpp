#include "dsrl/controller/network.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>

#include "dsrl/core/error.h"

namespace dsrl::controller {

std::string to_string(Activation activation) {
  switch (activation) {
    case Activation::identity: return "identity";
    case Activation::relu: return "relu";
    case Activation::tanh: return "tanh";
    case Activation::sigmoid: return "sigmoid";
  }
  DSRL_ASSERT(false);
  return "";
}

Activation parse_activation(std::string_view name) {
  for (Activation a : {Activation::identity, Activation::relu, Activation::tanh, Activation::sigmoid}) {
    if (to_string(a) == name) return a;
  }
  throw InvalidArgument(fmt::format(
      "unknown activation '{}' (expected one of: identity, relu, tanh, sigmoid)", name));
}

Network::Network(std::vector<Layer> layers, Vector output_scale, Vector output_offset,
                 std::vector<int> angle_inputs)
    : layers_(std::move(layers)),
      output_scale_(std::move(output_scale)),
      output_offset_(std::move(output_offset)),
      angle_inputs_(std::move(angle_inputs)) {
  require(!layers_.empty(), "network: no layers");
  for (std::size_t l = 0; l < layers_.size(); ++l) {
    const Layer& layer = layers_[l];
    require(layer.weight.rows() >= 1 && layer.weight.cols() >= 1, "network: layer {} is empty", l);
    require(layer.bias.size() == layer.weight.rows(),
            "network: layer {} has {} outputs but {} biases", l, layer.weight.rows(),
            layer.bias.size());
    require(l == 0 || layer.weight.cols() == layers_[l - 1].weight.rows(),
            "network: layer {} takes {} inputs but layer {} gives {}", l, layer.weight.cols(), l - 1,
            l == 0 ? 0 : layers_[l - 1].weight.rows());
    require(layer.weight.allFinite() && layer.bias.allFinite(),
            "network: layer {} has a value that is not finite", l);
  }
  const int angles = static_cast<int>(angle_inputs_.size());
  const int inputs = layers_.front().input_size() - 2 * angles;
  require(inputs >= 1, "network: the first layer takes {} values, too few for {} inputs and the "
          "cos and sin of {} angle inputs", layers_.front().input_size(), inputs, angles);
  for (int j = 0; j < angles; ++j) {
    require(angle_inputs_[j] >= 0 && angle_inputs_[j] < inputs && (j == 0 || angle_inputs_[j] > angle_inputs_[j - 1]),
            "network: angle inputs must be increasing input indices in 0..{} (got [{}])", inputs - 1,
            fmt::join(angle_inputs_, ", "));
  }
  const int out = output_size();
  if (output_scale_.size() == 0) output_scale_ = Vector::Ones(out);
  if (output_offset_.size() == 0) output_offset_ = Vector::Zero(out);
  require(output_scale_.size() == out && output_offset_.size() == out,
          "network: output map has {} scales and {} offsets for {} outputs", output_scale_.size(),
          output_offset_.size(), out);
  require(output_scale_.allFinite() && output_offset_.allFinite(),
          "network: output map has a value that is not finite");
  for (const Layer& layer : layers_) {
    weight_f_.push_back(layer.weight.cast<float>());
    bias_f_.push_back(layer.bias.cast<float>());
  }
  output_scale_f_ = output_scale_.cast<float>();
  output_offset_f_ = output_offset_.cast<float>();
}

Network Network::from_mlp(const nn::Mlp<float>& mlp) {
  const Activation hidden =
      mlp.activation() == nn::Activation::relu ? Activation::relu : Activation::tanh;
  std::vector<Layer> layers;
  for (int l = 0; l < mlp.num_layers(); ++l) {
    layers.push_back(Layer{mlp.weight(l).cast<double>(), mlp.bias(l).cast<double>(),
                           l + 1 < mlp.num_layers() ? hidden : Activation::identity});
  }
  return Network(std::move(layers));
}

bool Network::has_output_map() const {
  return !((output_scale_.array() == 1.0).all() && (output_offset_.array() == 0.0).all());
}

int Network::max_width() const {
  int width = layers_.front().input_size();
  for (const Layer& layer : layers_) width = std::max(width, layer.output_size());
  return width;
}

Vector Network::evaluate(const Eigen::Ref<const Vector>& x) const {
  Vector out(output_size());
  Evaluator<double>(*this)(x, out);
  return out;
}

Eigen::VectorXf Network::evaluate(const Eigen::Ref<const Eigen::VectorXf>& x) const {
  Eigen::VectorXf out(output_size());
  Evaluator<float>(*this)(x, out);
  return out;
}

double Network::flops() const {
  double flops = 0.0;
  for (const Layer& layer : layers_) {
    flops += 2.0 * static_cast<double>(layer.weight.size()) + static_cast<double>(layer.bias.size());
  }
  if (has_output_map()) flops += 2.0 * output_size();
  return flops;
}

namespace {

template <class T>
void activate(Activation activation, Eigen::Ref<Eigen::Matrix<T, Eigen::Dynamic, 1>> v) {
  switch (activation) {
    case Activation::identity: return;
    case Activation::relu: v = v.cwiseMax(T(0)); return;
    case Activation::tanh: v = v.array().tanh(); return;
    case Activation::sigmoid: v = (T(1) / (T(1) + (-v.array()).exp())).matrix(); return;
  }
}

}  // namespace

template <class T>
Evaluator<T>::Evaluator(const Network& network)
    : network_(&network), a_(network.max_width()), b_(network.max_width()) {}

template <class T>
void Evaluator<T>::operator()(const Eigen::Ref<const VectorT>& in, Eigen::Ref<VectorT> out) {
  const Network& net = *network_;
  require(in.size() == net.input_size() && out.size() == net.output_size(),
          "network: expected {} inputs and {} outputs, got {} and {}", net.input_size(),
          net.output_size(), in.size(), out.size());
  a_.head(in.size()) = in;
  const std::vector<int>& angles = net.angle_inputs();
  const Eigen::Index k = in.size(), m = static_cast<Eigen::Index>(angles.size());
  for (Eigen::Index j = 0; j < m; ++j) {
    const T x = in[angles[static_cast<std::size_t>(j)]];
    a_[k + j] = std::cos(x);
    a_[k + m + j] = std::sin(x);
  }
  for (int l = 0; l < net.num_layers(); ++l) {
    const Layer& layer = net.layer(l);
    const Eigen::Index rows = layer.output_size(), cols = layer.input_size();
    if constexpr (std::is_same_v<T, float>) {
      b_.head(rows).noalias() = net.weight_f(l) * a_.head(cols);
      b_.head(rows) += net.bias_f(l);
    } else {
      b_.head(rows).noalias() = layer.weight * a_.head(cols);
      b_.head(rows) += layer.bias;
    }
    activate<T>(layer.activation, b_.head(rows));
    a_.swap(b_);
  }
  const Eigen::Index n = net.output_size();
  if constexpr (std::is_same_v<T, float>) {
    out = a_.head(n).cwiseProduct(net.output_scale_f()) + net.output_offset_f();
  } else {
    out = a_.head(n).cwiseProduct(net.output_scale()) + net.output_offset();
  }
}

template class Evaluator<float>;
template class Evaluator<double>;

}  // namespace dsrl::controller
