#include "dsrl/controller/onnx.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <onnx/onnx_pb.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

#include "dsrl/core/archive.h"
#include "dsrl/core/error.h"

namespace dsrl::controller {

namespace {

constexpr int kOpset = 13;
constexpr int kIrVersion = 7;  // the IR version of opset 13 (ONNX 1.8)

void add_float_tensor(onnx::GraphProto& graph, const std::string& name, std::vector<std::int64_t> dims,
                      const std::vector<float>& values) {
  onnx::TensorProto* t = graph.add_initializer();
  t->set_name(name);
  t->set_data_type(onnx::TensorProto::FLOAT);
  for (std::int64_t d : dims) t->add_dims(d);
  // raw_data is little-endian IEEE 754, which is what float is on every target dsrl builds for.
  static_assert(sizeof(float) == 4);
  t->set_raw_data(std::string(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(float)));
}

void add_int64_tensor(onnx::GraphProto& graph, const std::string& name, const std::vector<int>& values) {
  onnx::TensorProto* t = graph.add_initializer();
  t->set_name(name);
  t->set_data_type(onnx::TensorProto::INT64);
  t->add_dims(static_cast<std::int64_t>(values.size()));
  for (int v : values) t->add_int64_data(v);
}

onnx::AttributeProto* add_int_attribute(onnx::NodeProto* node, const std::string& name, std::int64_t value) {
  onnx::AttributeProto* a = node->add_attribute();
  a->set_name(name);
  a->set_type(onnx::AttributeProto::INT);
  a->set_i(value);
  return a;
}

std::vector<float> row_major(const Matrix& m) {
  std::vector<float> out;
  out.reserve(static_cast<std::size_t>(m.size()));
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    for (Eigen::Index j = 0; j < m.cols(); ++j) out.push_back(static_cast<float>(m(i, j)));
  }
  return out;
}

std::vector<float> to_floats(const Vector& v) {
  std::vector<float> out(static_cast<std::size_t>(v.size()));
  for (Eigen::Index i = 0; i < v.size(); ++i) out[static_cast<std::size_t>(i)] = static_cast<float>(v[i]);
  return out;
}

onnx::NodeProto* add_node(onnx::GraphProto& graph, const std::string& op, const std::string& name,
                          std::vector<std::string> inputs, const std::string& output) {
  onnx::NodeProto* node = graph.add_node();
  node->set_op_type(op);
  node->set_name(name);
  for (const std::string& in : inputs) node->add_input(in);
  node->add_output(output);
  return node;
}

void set_io(onnx::ValueInfoProto* info, const std::string& name, int batch, int width) {
  info->set_name(name);
  onnx::TypeProto_Tensor* tensor = info->mutable_type()->mutable_tensor_type();
  tensor->set_elem_type(onnx::TensorProto::FLOAT);
  onnx::TensorShapeProto* shape = tensor->mutable_shape();
  if (batch == 0) {
    shape->add_dim()->set_dim_param("batch");
  } else {
    shape->add_dim()->set_dim_value(batch);
  }
  shape->add_dim()->set_dim_value(width);
}

}  // namespace

std::string to_onnx(const Network& network, const MetadataProperties& metadata,
                    const OnnxOptions& options) {
  require(options.batch >= 0, "ONNX export: batch must be >= 0 (0: symbolic), got {}", options.batch);
  onnx::ModelProto model;
  model.set_ir_version(kIrVersion);
  model.set_producer_name("dsrl");
  model.set_producer_version("0.1.0");
  onnx::OperatorSetIdProto* opset = model.add_opset_import();
  opset->set_domain("");
  opset->set_version(kOpset);
  for (const auto& [key, value] : metadata) {
    onnx::StringStringEntryProto* entry = model.add_metadata_props();
    entry->set_key(key);
    entry->set_value(value);
  }
  onnx::GraphProto& graph = *model.mutable_graph();
  graph.set_name("dsrl_controller");

  std::string signal = "obs";
  if (network.has_angle_inputs()) {
    // features = [obs, cos(obs[:, angles]), sin(obs[:, angles])], what the first layer takes.
    add_int64_tensor(graph, "angles.index", network.angle_inputs());
    add_int_attribute(add_node(graph, "Gather", "angles_gather", {"obs", "angles.index"}, "angles"), "axis", 1);
    add_node(graph, "Cos", "angles_cos", {"angles"}, "angles_cos");
    add_node(graph, "Sin", "angles_sin", {"angles"}, "angles_sin");
    add_int_attribute(add_node(graph, "Concat", "features", {"obs", "angles_cos", "angles_sin"}, "features"),
                      "axis", 1);
    signal = "features";
  }
  for (int l = 0; l < network.num_layers(); ++l) {
    const Layer& layer = network.layer(l);
    const std::string prefix = fmt::format("layer{}", l);
    add_float_tensor(graph, prefix + ".weight", {layer.output_size(), layer.input_size()},
                     row_major(layer.weight));
    add_float_tensor(graph, prefix + ".bias", {layer.output_size()}, to_floats(layer.bias));
    onnx::NodeProto* gemm = add_node(graph, "Gemm", prefix + "_gemm",
                                     {signal, prefix + ".weight", prefix + ".bias"}, prefix + "_linear");
    add_int_attribute(gemm, "transB", 1);
    signal = prefix + "_linear";
    const char* op = nullptr;
    switch (layer.activation) {
      case Activation::identity: break;
      case Activation::relu: op = "Relu"; break;
      case Activation::tanh: op = "Tanh"; break;
      case Activation::sigmoid: op = "Sigmoid"; break;
    }
    if (op != nullptr) {
      add_node(graph, op, prefix + "_" + to_string(layer.activation), {signal}, prefix + "_out");
      signal = prefix + "_out";
    }
  }
  if (network.has_output_map()) {
    const int m = network.output_size();
    add_float_tensor(graph, "output.scale", {m}, to_floats(network.output_scale()));
    add_float_tensor(graph, "output.offset", {m}, to_floats(network.output_offset()));
    add_node(graph, "Mul", "output_scale", {signal, "output.scale"}, "output_scaled");
    add_node(graph, "Add", "output_offset", {"output_scaled", "output.offset"}, "action");
  } else {
    // The last node's output is the graph's output.
    graph.mutable_node(graph.node_size() - 1)->set_output(0, "action");
  }
  set_io(graph.add_input(), "obs", options.batch, network.input_size());
  set_io(graph.add_output(), "action", options.batch, network.output_size());

  std::string bytes;
  const bool serialized = model.SerializeToString(&bytes);
  DSRL_ASSERT(serialized);
  return bytes;
}

void write_onnx(const Network& network, const MetadataProperties& metadata, const std::string& path,
                const OnnxOptions& options) {
  const std::string bytes = to_onnx(network, metadata, options);
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) throw Error(fmt::format("{}: cannot write the ONNX file", path));
}

void write_onnx(const ExportedPolicy& policy, const std::string& path, const OnnxOptions& options) {
  write_onnx(policy.network, metadata_properties(policy.metadata), path, options);
}

bool ImportedController::has_dsrl_metadata() const {
  for (const auto& [key, value] : metadata) {
    if (key == "dsrl.inputs") return true;
  }
  return false;
}

namespace {

/// A constant tensor in double, row-major, with its dims.
struct Constant {
  std::vector<std::int64_t> dims;
  std::vector<double> values;
};

[[noreturn]] void fail(std::string_view what, const std::string& message) {
  throw ParseError(fmt::format("{}: {}", what, message));
}

std::string describe(const onnx::NodeProto& node, int index) {
  const std::string name = node.name().empty() ? fmt::format("#{}", index) : "'" + node.name() + "'";
  return fmt::format("node {} ({})", name, node.op_type());
}

Constant read_tensor(const onnx::TensorProto& t, std::string_view what, const std::string& where) {
  Constant c;
  std::int64_t count = 1;
  for (std::int64_t d : t.dims()) {
    if (d < 0) fail(what, fmt::format("{}: tensor '{}' has a negative dimension", where, t.name()));
    c.dims.push_back(d);
    count *= d;
  }
  if (t.data_location() == onnx::TensorProto::EXTERNAL) {
    fail(what, fmt::format("{}: tensor '{}' keeps its data in an external file, which is not "
                           "supported", where, t.name()));
  }
  const std::size_t n = static_cast<std::size_t>(count);
  if (t.data_type() == onnx::TensorProto::FLOAT) {
    if (t.has_raw_data()) {
      if (t.raw_data().size() != n * sizeof(float)) {
        fail(what, fmt::format("{}: tensor '{}' has {} bytes of data, expected {}", where, t.name(),
                               t.raw_data().size(), n * sizeof(float)));
      }
      std::vector<float> f(n);
      std::memcpy(f.data(), t.raw_data().data(), n * sizeof(float));
      c.values.assign(f.begin(), f.end());
    } else {
      c.values.assign(t.float_data().begin(), t.float_data().end());
    }
  } else if (t.data_type() == onnx::TensorProto::DOUBLE) {
    if (t.has_raw_data()) {
      if (t.raw_data().size() != n * sizeof(double)) {
        fail(what, fmt::format("{}: tensor '{}' has {} bytes of data, expected {}", where, t.name(),
                               t.raw_data().size(), n * sizeof(double)));
      }
      c.values.resize(n);
      std::memcpy(c.values.data(), t.raw_data().data(), n * sizeof(double));
    } else {
      c.values.assign(t.double_data().begin(), t.double_data().end());
    }
  } else {
    fail(what, fmt::format("{}: tensor '{}' has element type {}; only float and double are "
                           "supported", where, t.name(), onnx::TensorProto_DataType_Name(t.data_type())));
  }
  if (c.values.size() != n) {
    fail(what, fmt::format("{}: tensor '{}' has {} values for shape [{}]", where, t.name(),
                           c.values.size(), fmt::join(c.dims, ", ")));
  }
  for (double v : c.values) {
    if (!std::isfinite(v)) fail(what, fmt::format("{}: tensor '{}' has a value that is not finite", where, t.name()));
  }
  return c;
}

/// Builds the layers while walking the chain: an open layer collects Add/Mul before its
/// activation; element-wise maps after an activation wait (pending) for the next Gemm or the end.
class ChainBuilder {
 public:
  explicit ChainBuilder(int width) : width_(width), scale_(Vector::Ones(width)), shift_(Vector::Zero(width)) {}

  int width() const { return width_; }

  /// x -> W x + b after the current signal (W is out x width).
  void linear(Matrix w, Vector b) {
    close_open_layer();
    // W (s .* x + a) + b = (W diag s) x + (W a + b): fold the pending element-wise map in.
    b += w * shift_;
    w = w * scale_.asDiagonal();
    width_ = static_cast<int>(w.rows());
    open_ = Layer{std::move(w), std::move(b), Activation::identity};
    scale_ = Vector::Ones(width_);
    shift_ = Vector::Zero(width_);
  }

  /// x -> s .* x + a (s, a have width() entries).
  void elementwise(const Vector& s, const Vector& a) {
    if (open_) {
      open_->weight = s.asDiagonal() * open_->weight;
      open_->bias = s.cwiseProduct(open_->bias) + a;
    } else {
      shift_ = s.cwiseProduct(shift_) + a;
      scale_ = s.cwiseProduct(scale_);
    }
  }

  void activation(Activation act) {
    if (!open_) {
      // An activation straight after another one (or on the input): a diagonal layer carries the
      // pending element-wise map.
      open_ = Layer{Matrix(scale_.asDiagonal()), shift_, Activation::identity};
      scale_ = Vector::Ones(width_);
      shift_ = Vector::Zero(width_);
    }
    open_->activation = act;
    layers_.push_back(std::move(*open_));
    open_.reset();
  }

  Network finish(std::vector<int> angle_inputs) {
    close_open_layer();
    if (layers_.empty()) {
      layers_.push_back(Layer{Matrix(scale_.asDiagonal()), shift_, Activation::identity});
      return Network(std::move(layers_), {}, {}, std::move(angle_inputs));
    }
    return Network(std::move(layers_), scale_, shift_, std::move(angle_inputs));
  }

 private:
  void close_open_layer() {
    if (open_) {
      layers_.push_back(std::move(*open_));
      open_.reset();
    }
  }

  int width_;
  std::vector<Layer> layers_;
  std::optional<Layer> open_;
  Vector scale_, shift_;  // the pending element-wise map when no layer is open
};

const onnx::AttributeProto* find_attribute(const onnx::NodeProto& node, const std::string& name) {
  for (const onnx::AttributeProto& a : node.attribute()) {
    if (a.name() == name) return &a;
  }
  return nullptr;
}

std::vector<std::int64_t> read_int64_tensor(const onnx::TensorProto& t, std::string_view what,
                                            const std::string& where) {
  if (t.has_raw_data()) {
    if (t.raw_data().size() % sizeof(std::int64_t) != 0) {
      fail(what, fmt::format("{}: tensor '{}' has {} bytes of int64 data", where, t.name(), t.raw_data().size()));
    }
    std::vector<std::int64_t> v(t.raw_data().size() / sizeof(std::int64_t));
    std::memcpy(v.data(), t.raw_data().data(), t.raw_data().size());
    return v;
  }
  return {t.int64_data().begin(), t.int64_data().end()};
}

/// The angle features [x, cos x_A, sin x_A] that dsrl writes before the first layer: a Gather of
/// the input's columns A, Cos and Sin of them, and a Concat of the input, the cosines and the sines.
struct AngleFeatures {
  std::vector<int> inputs;  ///< A, increasing
  std::string output;       ///< the Concat's output: the signal the chain starts from
  std::vector<int> nodes;   ///< the four nodes' indices
};

std::optional<AngleFeatures> angle_features(const onnx::GraphProto& graph, const std::string& input, int rank,
                                            int width, const std::map<std::string, std::vector<std::int64_t>>& ints,
                                            std::string_view what) {
  int gather = -1;
  for (int k = 0; k < graph.node_size(); ++k) {
    if (graph.node(k).op_type() == "Gather" && graph.node(k).input_size() == 2 && graph.node(k).input(0) == input) {
      gather = k;
      break;
    }
  }
  if (gather < 0) return std::nullopt;
  const onnx::NodeProto& g = graph.node(gather);
  const std::string where = describe(g, gather);
  auto unsupported = [&](const std::string& why) {
    fail(what, fmt::format("{}: {}; a Gather is read only as angle features [x, cos x_A, sin x_A] "
                           "(Gather of the input's columns A, Cos and Sin of them, Concat of the input, "
                           "the cosines and the sines)", where, why));
  };
  const onnx::AttributeProto* axis = find_attribute(g, "axis");
  const std::int64_t a = axis == nullptr ? 0 : axis->i();
  if (a != rank - 1 && a != -1) unsupported(fmt::format("axis {} is not the input's last", a));
  const auto found = ints.find(g.input(1));
  if (found == ints.end()) unsupported("its indices are not a constant int64 tensor");
  AngleFeatures f;
  for (std::int64_t i : found->second) {
    if (i < 0 || i >= width || (!f.inputs.empty() && i <= f.inputs.back())) {
      unsupported(fmt::format("its indices [{}] are not increasing columns 0..{}", fmt::join(found->second, ", "), width - 1));
    }
    f.inputs.push_back(static_cast<int>(i));
  }
  if (f.inputs.empty()) unsupported("it gathers no column");
  std::string cos, sin;
  int concat = -1;
  f.nodes.push_back(gather);
  for (int k = 0; k < graph.node_size(); ++k) {
    const onnx::NodeProto& node = graph.node(k);
    const bool on_angles = node.input_size() == 1 && node.input(0) == g.output(0);
    if (on_angles && node.op_type() == "Cos" && cos.empty()) {
      cos = node.output(0);
      f.nodes.push_back(k);
    } else if (on_angles && node.op_type() == "Sin" && sin.empty()) {
      sin = node.output(0);
      f.nodes.push_back(k);
    }
  }
  for (int k = 0; k < graph.node_size(); ++k) {
    const onnx::NodeProto& node = graph.node(k);
    if (node.op_type() == "Concat" && node.input_size() == 3 && node.input(0) == input &&
        !cos.empty() && node.input(1) == cos && !sin.empty() && node.input(2) == sin) {
      const onnx::AttributeProto* c = find_attribute(node, "axis");
      if (c == nullptr || (c->i() != rank - 1 && c->i() != -1)) unsupported("the Concat is not along the input's last axis");
      concat = k;
    }
  }
  if (concat < 0) unsupported("no Cos, Sin and Concat(input, cos, sin) follow it");
  f.nodes.push_back(concat);
  f.output = graph.node(concat).output(0);
  return f;
}

}  // namespace

ImportedController parse_onnx(const std::string& bytes, std::string_view what) {
  onnx::ModelProto model;
  if (bytes.empty() || !model.ParseFromString(bytes)) {
    fail(what, "not an ONNX model (truncated, or not a protobuf file)");
  }
  if (!model.has_graph() || model.ir_version() <= 0 || model.opset_import_size() == 0) {
    fail(what, "not an ONNX model (no graph, IR version or opset)");
  }
  for (const onnx::OperatorSetIdProto& opset : model.opset_import()) {
    if ((opset.domain().empty() || opset.domain() == "ai.onnx") && opset.version() < 1) {
      fail(what, "not an ONNX model (opset version < 1)");
    }
  }
  const onnx::GraphProto& graph = model.graph();

  std::map<std::string, Constant> constants;
  std::map<std::string, std::vector<std::int64_t>> ints;  // index tensors (angle features)
  for (const onnx::TensorProto& t : graph.initializer()) {
    if (t.data_type() == onnx::TensorProto::INT64) {
      ints[t.name()] = read_int64_tensor(t, what, "initializer");
    } else {
      constants[t.name()] = read_tensor(t, what, "initializer");
    }
  }
  for (int k = 0; k < graph.node_size(); ++k) {
    const onnx::NodeProto& node = graph.node(k);
    const onnx::AttributeProto* value = node.op_type() == "Constant" ? find_attribute(node, "value") : nullptr;
    if (value != nullptr && value->has_t() && value->t().data_type() == onnx::TensorProto::INT64 &&
        node.output_size() == 1) {
      ints[node.output(0)] = read_int64_tensor(value->t(), what, describe(node, k));
    }
  }
  std::vector<const onnx::ValueInfoProto*> inputs;
  for (const onnx::ValueInfoProto& in : graph.input()) {
    if (!constants.contains(in.name())) inputs.push_back(&in);
  }
  if (inputs.size() != 1) {
    fail(what, fmt::format("a controller has one input, this graph has {}", inputs.size()));
  }
  if (graph.output_size() != 1) {
    fail(what, fmt::format("a controller has one output, this graph has {}", graph.output_size()));
  }
  const onnx::ValueInfoProto& input = *inputs.front();
  const onnx::TypeProto_Tensor& type = input.type().tensor_type();
  if (!input.type().has_tensor_type() ||
      (type.elem_type() != onnx::TensorProto::FLOAT && type.elem_type() != onnx::TensorProto::DOUBLE)) {
    fail(what, fmt::format("input '{}' is not a float or double tensor", input.name()));
  }
  const onnx::TensorShapeProto& shape = type.shape();
  const int rank = shape.dim_size();
  if (rank < 1 || rank > 2 || !shape.dim(rank - 1).has_dim_value() || shape.dim(rank - 1).dim_value() < 1) {
    fail(what, fmt::format("input '{}' must have shape [n] or [batch, n] with n known", input.name()));
  }
  if (rank == 2 && shape.dim(0).has_dim_value() && shape.dim(0).dim_value() < 1) {
    fail(what, fmt::format("input '{}' has an empty batch dimension", input.name()));
  }
  const int n = static_cast<int>(shape.dim(rank - 1).dim_value());

  const std::optional<AngleFeatures> angles = angle_features(graph, input.name(), rank, n, ints, what);
  ChainBuilder chain(angles ? n + 2 * static_cast<int>(angles->inputs.size()) : n);
  std::string signal = angles ? angles->output : input.name();
  for (int k = 0; k < graph.node_size(); ++k) {
    const onnx::NodeProto& node = graph.node(k);
    const std::string where = describe(node, k);
    const std::string& op = node.op_type();
    if (angles && std::find(angles->nodes.begin(), angles->nodes.end(), k) != angles->nodes.end()) continue;
    if (op == "Constant" && node.output_size() == 1 && ints.contains(node.output(0))) continue;
    if (!node.domain().empty() && node.domain() != "ai.onnx") {
      fail(what, fmt::format("{}: operator domain '{}' is not supported", where, node.domain()));
    }
    if (op == "Constant") {
      const onnx::AttributeProto* value = find_attribute(node, "value");
      const onnx::AttributeProto* value_float = find_attribute(node, "value_float");
      const onnx::AttributeProto* value_floats = find_attribute(node, "value_floats");
      if (node.output_size() != 1) fail(what, fmt::format("{}: expected one output", where));
      if (value != nullptr && value->has_t()) {
        constants[node.output(0)] = read_tensor(value->t(), what, where);
      } else if (value_float != nullptr) {
        constants[node.output(0)] = Constant{{}, {static_cast<double>(value_float->f())}};
      } else if (value_floats != nullptr) {
        Constant c{{value_floats->floats_size()}, {}};
        c.values.assign(value_floats->floats().begin(), value_floats->floats().end());
        constants[node.output(0)] = std::move(c);
      } else {
        fail(what, fmt::format("{}: only tensor and float constants are supported", where));
      }
      continue;
    }
    // Every other node must take the network's signal and constants only.
    int data = -1;
    for (int i = 0; i < node.input_size(); ++i) {
      if (node.input(i) == signal) {
        if (data >= 0) fail(what, fmt::format("{}: takes the signal twice", where));
        data = i;
      } else if (!node.input(i).empty() && !constants.contains(node.input(i))) {
        fail(what, fmt::format("{}: input '{}' is neither the network's signal nor a constant "
                               "(only feed-forward chains are supported)", where, node.input(i)));
      }
    }
    if (data < 0) {
      fail(what, fmt::format("{}: does not take the network's signal '{}' (only feed-forward "
                             "chains are supported)", where, signal));
    }
    if (node.output_size() != 1) fail(what, fmt::format("{}: expected one output", where));
    const int w = chain.width();
    auto constant = [&](int i) -> const Constant& { return constants.at(node.input(i)); };
    // A scalar or a vector of `width` entries, broadcast along the signal.
    auto broadcast = [&](const Constant& c, int width, const char* role) {
      std::int64_t count = 1;
      for (std::int64_t d : c.dims) count *= d;
      const bool scalar = count == 1 && (c.dims.empty() || c.dims.back() == 1);
      const bool vector = count == width && !c.dims.empty() && c.dims.back() == width;
      if (!scalar && !vector) {
        fail(what, fmt::format("{}: {} of shape [{}] does not broadcast to width {}", where, role,
                               fmt::join(c.dims, ", "), width));
      }
      return scalar ? Vector::Constant(width, c.values[0])
                    : Vector(Eigen::Map<const Vector>(c.values.data(), width));
    };
    auto matrix = [&](const Constant& c) {
      if (c.dims.size() != 2) {
        fail(what, fmt::format("{}: weight '{}' has rank {}, expected 2", where,
                               node.input(data == 0 ? 1 : 0), c.dims.size()));
      }
      return Matrix(Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
          c.values.data(), c.dims[0], c.dims[1]));
    };
    auto mismatch = [&](Eigen::Index expected) {
      fail(what, fmt::format("{}: shape mismatch: takes {} inputs but the signal has width {}", where,
                             expected, w));
    };

    if (op == "Gemm" || op == "MatMul") {
      if (data != 0) fail(what, fmt::format("{}: the signal must be the first input", where));
      if (node.input_size() < 2) fail(what, fmt::format("{}: no weight input", where));
      const onnx::AttributeProto* trans_a = find_attribute(node, "transA");
      const onnx::AttributeProto* trans_b = find_attribute(node, "transB");
      const onnx::AttributeProto* alpha = find_attribute(node, "alpha");
      const onnx::AttributeProto* beta = find_attribute(node, "beta");
      if (op == "Gemm" && trans_a != nullptr && trans_a->i() != 0) {
        fail(what, fmt::format("{}: transA = {} is not supported", where, trans_a->i()));
      }
      const Matrix b = matrix(constant(1));
      const bool transposed = op == "Gemm" && trans_b != nullptr && trans_b->i() != 0;
      // y = x B (+ C): the layer's weight (out x in) is B^T, or B itself when transB = 1.
      Matrix weight = transposed ? b : Matrix(b.transpose());
      if (weight.cols() != w) mismatch(weight.cols());
      if (alpha != nullptr) weight *= static_cast<double>(alpha->f());
      Vector bias = Vector::Zero(weight.rows());
      if (op == "Gemm" && node.input_size() >= 3 && !node.input(2).empty()) {
        bias = broadcast(constant(2), static_cast<int>(weight.rows()), "bias");
        if (beta != nullptr) bias *= static_cast<double>(beta->f());
      }
      chain.linear(std::move(weight), std::move(bias));
    } else if (op == "Add" || op == "Mul") {
      if (node.input_size() != 2) fail(what, fmt::format("{}: expected two inputs", where));
      const Vector c = broadcast(constant(1 - data), w, "constant");
      if (op == "Add") {
        chain.elementwise(Vector::Ones(w), c);
      } else {
        chain.elementwise(c, Vector::Zero(w));
      }
    } else if (op == "Relu" || op == "Tanh" || op == "Sigmoid") {
      chain.activation(op == "Relu" ? Activation::relu : op == "Tanh" ? Activation::tanh : Activation::sigmoid);
    } else if (op == "Identity") {
    } else if (op == "Flatten") {
      const onnx::AttributeProto* axis = find_attribute(node, "axis");
      if (axis != nullptr && axis->i() != 1 && !(rank == 1 && axis->i() == 0)) {
        fail(what, fmt::format("{}: axis = {} is not supported (only 1)", where, axis->i()));
      }
    } else {
      fail(what, fmt::format("{}: unsupported operator '{}' (supported: Gemm, MatMul, Add, Mul, "
                             "Relu, Tanh, Sigmoid, Identity, Flatten, Constant; Gather, Cos, Sin and "
                             "Concat as angle features of the input)", where, op));
    }
    signal = node.output(0);
  }
  if (signal != graph.output(0).name()) {
    fail(what, fmt::format("the graph output '{}' is not the end of the chain from input '{}'",
                           graph.output(0).name(), input.name()));
  }
  ImportedController result{chain.finish(angles ? angles->inputs : std::vector<int>{}), {}, input.name(),
                             graph.output(0).name()};
  for (const onnx::StringStringEntryProto& entry : model.metadata_props()) {
    result.metadata.emplace_back(entry.key(), entry.value());
  }
  return result;
}

ImportedController read_onnx(const std::string& path) {
  if (std::string problem = input_file_problem(path, "ONNX file"); !problem.empty())
    throw ParseError(problem);
  return parse_onnx(read_text_file(path, "ONNX file"), path);
}

}  // namespace dsrl::controller
