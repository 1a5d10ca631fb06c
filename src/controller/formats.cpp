#include "dsrl/controller/formats.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cctype>
#include <cmath>
#include <span>
#include <fstream>
#include <optional>

#include "dsrl/core/error.h"
#include "dsrl/reward/reward.h"

namespace dsrl::controller {

namespace {

// Shortest text that reads back as the same double.
std::string real(double x) { return fmt::format("{}", x); }

/// POLAR's (offset, scale) with scale * (y - offset) = s .* y + a, when s and a are uniform.
std::optional<std::pair<double, double>> polar_output_map(const Network& net) {
  const Vector& s = net.output_scale();
  const Vector& a = net.output_offset();
  if (!net.has_output_map()) return std::pair{0.0, 1.0};
  if (s[0] == 0.0 || (s.array() != s[0]).any() || (a.array() != a[0]).any()) return std::nullopt;
  const double offset = -a[0] / s[0];
  return std::pair{offset == 0.0 ? 0.0 : offset, s[0]};  // not "-0"
}

/// The layers with the output map as one more identity layer (for formats without an output map).
std::vector<Layer> layers_with_output_map(const Network& net) {
  std::vector<Layer> layers = net.layers();
  if (net.has_output_map()) {
    layers.push_back(Layer{Matrix(net.output_scale().asDiagonal()), net.output_offset(),
                           Activation::identity});
  }
  return layers;
}

const char* polar_activation(Activation a) {
  switch (a) {
    case Activation::identity: return "Affine";
    case Activation::relu: return "ReLU";
    case Activation::tanh: return "tanh";
    case Activation::sigmoid: return "sigmoid";
  }
  DSRL_ASSERT(false);
  return "";
}

const char* yaml_activation(Activation a) {
  switch (a) {
    case Activation::identity: return "Linear";
    case Activation::relu: return "ReLU";
    case Activation::tanh: return "Tanh";
    case Activation::sigmoid: return "Sigmoid";
  }
  DSRL_ASSERT(false);
  return "";
}

/// POLAR and Verisig read networks whose first layer is affine in the input.
void require_affine_inputs(const Network& net, const char* format) {
  require(!net.has_angle_inputs(),
          "{} export: the network takes the cos and sin of inputs [{}] (a task that observes "
          "angles), which no affine input layer can express; export to onnx or c instead",
          format, fmt::join(net.angle_inputs(), ", "));
}

}  // namespace

std::string to_polar(const Network& net) {
  require_affine_inputs(net, "POLAR");
  const std::optional<std::pair<double, double>> map = polar_output_map(net);
  const std::vector<Layer> layers = map ? net.layers() : layers_with_output_map(net);
  const auto [offset, scale] = map.value_or(std::pair{0.0, 1.0});
  std::string out;
  auto line = [&](const std::string& text) {
    out += text;
    out += '\n';
  };
  line(std::to_string(net.input_size()));
  line(std::to_string(net.output_size()));
  line(std::to_string(layers.size() - 1));
  for (std::size_t l = 0; l + 1 < layers.size(); ++l) line(std::to_string(layers[l].output_size()));
  for (const Layer& layer : layers) line(polar_activation(layer.activation));
  for (const Layer& layer : layers) {
    for (Eigen::Index i = 0; i < layer.weight.rows(); ++i) {
      for (Eigen::Index j = 0; j < layer.weight.cols(); ++j) line(real(layer.weight(i, j)));
      line(real(layer.bias[i]));
    }
  }
  line(real(offset));
  line(real(scale));
  return out;
}

std::string to_verisig_yaml(const Network& net) {
  require_affine_inputs(net, "Verisig");
  const std::vector<Layer> layers = layers_with_output_map(net);
  std::vector<std::string> activations;
  for (std::size_t l = 0; l < layers.size(); ++l) {
    activations.push_back(fmt::format("{}: {}", l + 1, yaml_activation(layers[l].activation)));
  }
  std::string out = fmt::format("activations: {{{}}}\noffsets:\n", fmt::join(activations, ", "));
  auto list = [](const auto& values) {
    std::vector<std::string> items;
    for (Eigen::Index i = 0; i < values.size(); ++i) items.push_back(real(values[i]));
    return fmt::format("[{}]", fmt::join(items, ", "));
  };
  for (std::size_t l = 0; l < layers.size(); ++l) out += fmt::format("  {}: {}\n", l + 1, list(layers[l].bias));
  out += "weights:\n";
  for (std::size_t l = 0; l < layers.size(); ++l) {
    out += fmt::format("  {}:\n", l + 1);
    for (Eigen::Index i = 0; i < layers[l].weight.rows(); ++i) {
      out += fmt::format("  - {}\n", list(Vector(layers[l].weight.row(i).transpose())));
    }
  }
  return out;
}

bool is_c_identifier(std::string_view name) {
  if (name.empty() || std::isdigit(static_cast<unsigned char>(name[0]))) return false;
  for (char c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') return false;
  }
  return true;
}

namespace {

// A float literal that reads back as the same float (9 significant digits).
std::string c_float(double x) {
  std::string text = fmt::format("{:.9g}", static_cast<float>(x));
  if (text.find_first_of(".e") == std::string::npos) text += ".0";
  return text + "f";
}

std::string c_double(double x) {
  std::string text = fmt::format("{:.17g}", x);
  if (text.find_first_of(".e") == std::string::npos) text += ".0";
  return text;
}

std::string c_array(const Vector& v, std::string (*literal)(double)) {
  std::vector<std::string> items;
  for (Eigen::Index i = 0; i < v.size(); ++i) items.push_back(literal(v[i]));
  return fmt::format("{{{}}}", fmt::join(items, ", "));
}

std::string act_source(const Network& net, const std::string& name) {
  std::string s;
  for (int l = 0; l < net.num_layers(); ++l) {
    const Layer& layer = net.layer(l);
    s += fmt::format("static const float {}_w{}[{}][{}] = {{\n", name, l, layer.output_size(), layer.input_size());
    for (Eigen::Index i = 0; i < layer.weight.rows(); ++i) {
      s += fmt::format("  {},\n", c_array(Vector(layer.weight.row(i).transpose()), c_float));
    }
    s += "};\n";
    s += fmt::format("static const float {}_b{}[{}] = {};\n", name, l, layer.output_size(),
                     c_array(layer.bias, c_float));
  }
  if (net.has_output_map()) {
    s += fmt::format("static const float {}_out_scale[{}] = {};\n", name, net.output_size(),
                     c_array(net.output_scale(), c_float));
    s += fmt::format("static const float {}_out_offset[{}] = {};\n", name, net.output_size(),
                     c_array(net.output_offset(), c_float));
  }
  const std::vector<int>& angles = net.angle_inputs();
  if (!angles.empty()) {
    std::vector<std::string> indices;
    for (int a : angles) indices.push_back(std::to_string(a));
    s += fmt::format("static const int {}_angle[{}] = {{{}}};\n", name, angles.size(), fmt::join(indices, ", "));
  }
  s += fmt::format("\nvoid {0}_act(const float obs[{0}_OBS_DIM], float act[{0}_ACT_DIM]) {{\n", name);
  s += fmt::format("  float h[2][{}];\n  int i, j;\n", net.max_width());
  if (!angles.empty()) {
    // The first layer takes [obs, cos of the angle inputs, sin of them].
    const int k = net.input_size(), m = static_cast<int>(angles.size());
    s += fmt::format(
        "  float f[{1}];\n"
        "  for (i = 0; i < {2}; ++i) f[i] = obs[i];\n"
        "  for (i = 0; i < {3}; ++i) {{\n"
        "    f[{2} + i] = cosf(obs[{0}_angle[i]]);\n"
        "    f[{2} + {3} + i] = sinf(obs[{0}_angle[i]]);\n"
        "  }}\n",
        name, k + 2 * m, k, m);
  }
  for (int l = 0; l < net.num_layers(); ++l) {
    const Layer& layer = net.layer(l);
    const std::string in = l == 0 ? (angles.empty() ? "obs" : "f") : fmt::format("h[{}]", (l - 1) % 2);
    const bool last = l + 1 == net.num_layers();
    const std::string out = last && !net.has_output_map() ? "act" : fmt::format("h[{}]", l % 2);
    std::string value;
    switch (layer.activation) {
      case Activation::identity: value = "s"; break;
      case Activation::relu: value = "s > 0.0f ? s : 0.0f"; break;
      case Activation::tanh: value = "tanhf(s)"; break;
      case Activation::sigmoid: value = "1.0f / (1.0f + expf(-s))"; break;
    }
    s += fmt::format(
        "  for (i = 0; i < {1}; ++i) {{\n"
        "    float s = {0}_b{2}[i];\n"
        "    for (j = 0; j < {3}; ++j) s += {0}_w{2}[i][j] * {4}[j];\n"
        "    {5}[i] = {6};\n"
        "  }}\n",
        name, layer.output_size(), l, layer.input_size(), in, out, value);
  }
  if (net.has_output_map()) {
    s += fmt::format("  for (i = 0; i < {1}; ++i) act[i] = {0}_out_scale[i] * h[{2}][i] + {0}_out_offset[i];\n",
                     name, net.output_size(), (net.num_layers() - 1) % 2);
  }
  s += "}\n";
  return s;
}

/// A double literal; infinite bounds as HUGE_VAL (math.h), which C99 makes a constant expression.
std::string c_bound(double x) {
  if (std::isinf(x)) return x > 0 ? "HUGE_VAL" : "-HUGE_VAL";
  return c_double(x);
}

/// The target's d(s) and membership in C: NAME_distance and NAME_in_target over float states, in
/// double, as core/sets.h defines them for each form (ball, box with finite or infinite bounds,
/// half-space, ball over chosen coordinates, polytope, union; not an expression set).
std::string target_source(const Region& target, const std::string& name, int n) {
  std::string s = "\n";
  const std::span<const Region> members = target.members();
  require(target.has_euclidean_distance(),
          "C export: the target has an expression set (expr), which the generated C does not evaluate; "
          "write it as a ball, box, half-space or polytope to export the rewards' d(s)");
  // Only sets without a centre take d(s) from their members (unused static functions would not
  // compile with -Werror).
  const bool member_distances = !target.has_center();
  for (std::size_t k = 0; k < members.size(); ++k) {
    const Region& m = members[k];
    const std::string p = fmt::format("{}_target{}", name, k);
    if (m.is_ball()) {
      s += fmt::format("static const double {}_center[{}] = {};\nstatic const double {}_radius = {};\n", p, n,
                       c_array(m.ball().center(), c_double), p, c_double(m.ball().radius()));
      s += fmt::format(
          "static double {0}_norm(const float x[{1}_STATE_DIM]) {{\n"
          "  double sum = 0.0;\n  int i;\n"
          "  for (i = 0; i < {1}_STATE_DIM; ++i) {{\n"
          "    const double d = (double)x[i] - {0}_center[i];\n    sum += d * d;\n  }}\n"
          "  return sum;\n}}\n"
          "static int {0}_contains(const float x[{1}_STATE_DIM]) {{\n"
          "  return {0}_norm(x) <= {0}_radius * {0}_radius;\n}}\n",
          p, name);
      if (member_distances) {
        s += fmt::format(
            "static double {0}_distance(const float x[{1}_STATE_DIM]) {{\n"
            "  const double d = sqrt({0}_norm(x)) - {0}_radius;\n  return d > 0.0 ? d : 0.0;\n}}\n",
            p, name);
      }
    } else if (m.is_box()) {
      s += fmt::format("static const double {}_low[{}] = {};\nstatic const double {}_high[{}] = {};\n", p, n,
                       c_array(m.box().low(), c_bound), p, n, c_array(m.box().high(), c_bound));
      s += fmt::format(
          "static int {0}_contains(const float x[{1}_STATE_DIM]) {{\n  int i;\n"
          "  for (i = 0; i < {1}_STATE_DIM; ++i) {{\n"
          "    if (!((double)x[i] >= {0}_low[i] && (double)x[i] <= {0}_high[i])) return 0;\n"
          "  }}\n  return 1;\n}}\n",
          p, name);
      if (member_distances) {
        s += fmt::format(
            "static double {0}_distance(const float x[{1}_STATE_DIM]) {{\n"
            "  double sum = 0.0;\n  int i;\n"
            "  for (i = 0; i < {1}_STATE_DIM; ++i) {{\n"
            "    const double below = {0}_low[i] - (double)x[i], above = (double)x[i] - {0}_high[i];\n"
            "    const double excess = below > above ? below : above;\n"
            "    if (excess > 0.0) sum += excess * excess;\n  }}\n"
            "  return sqrt(sum);\n}}\n",
            p, name);
      }
    } else if (m.is_coordinate_ball()) {
      const CoordinateBall& ball = m.coordinate_ball();
      std::vector<std::string> dims;
      for (int i : ball.dims()) dims.push_back(std::to_string(i));
      const std::size_t k = ball.dims().size();
      s += fmt::format(
          "static const int {0}_dims[{1}] = {{{2}}};\nstatic const double {0}_center[{1}] = {3};\n"
          "static const double {0}_radius = {4};\n",
          p, k, fmt::join(dims, ", "), c_array(ball.center(), c_double), c_double(ball.radius()));
      s += fmt::format(
          "static double {0}_norm(const float x[{1}_STATE_DIM]) {{\n"
          "  double sum = 0.0;\n  int i;\n"
          "  for (i = 0; i < {2}; ++i) {{\n"
          "    const double d = (double)x[{0}_dims[i]] - {0}_center[i];\n    sum += d * d;\n  }}\n"
          "  return sum;\n}}\n"
          "static int {0}_contains(const float x[{1}_STATE_DIM]) {{\n"
          "  return {0}_norm(x) <= {0}_radius * {0}_radius;\n}}\n"
          "static double {0}_distance(const float x[{1}_STATE_DIM]) {{\n"
          "  const double d = sqrt({0}_norm(x)) - {0}_radius;\n  return d > 0.0 ? d : 0.0;\n}}\n",
          p, name, k);
    } else if (m.is_polytope()) {
      const Polytope& poly = m.polytope();
      std::string rows;
      for (Eigen::Index r = 0; r < poly.A().rows(); ++r) {
        rows += fmt::format("  {},\n", c_array(Vector(poly.A().row(r).transpose()), c_double));
      }
      s += fmt::format(
          "static const double {0}_A[{1}][{2}] = {{\n{3}}};\nstatic const double {0}_b[{1}] = {4};\n"
          "static const double {0}_norms[{1}] = {5};\n",
          p, poly.A().rows(), n, rows, c_array(poly.b(), c_double),
          c_array(Vector(poly.A().rowwise().norm()), c_double));
      s += fmt::format(
          "static double {0}_row(const float x[{1}_STATE_DIM], int r) {{\n"
          "  double sum = 0.0;\n  int i;\n"
          "  for (i = 0; i < {1}_STATE_DIM; ++i) sum += {0}_A[r][i] * (double)x[i];\n"
          "  return sum;\n}}\n"
          "static int {0}_contains(const float x[{1}_STATE_DIM]) {{\n  int r;\n"
          "  for (r = 0; r < {2}; ++r) {{\n    if (!({0}_row(x, r) <= {0}_b[r])) return 0;\n  }}\n  return 1;\n}}\n"
          "static double {0}_distance(const float x[{1}_STATE_DIM]) {{\n"
          "  double d = 0.0;\n  int r;\n"
          "  for (r = 0; r < {2}; ++r) {{\n"
          "    const double e = ({0}_row(x, r) - {0}_b[r]) / {0}_norms[r];\n    if (e > d) d = e;\n  }}\n"
          "  return d;\n}}\n",
          p, name, poly.A().rows());
    } else {
      DSRL_ASSERT(m.is_half_space());
      const HalfSpace& h = m.half_space();
      s += fmt::format(
          "static const double {}_a[{}] = {};\nstatic const double {}_b = {};\nstatic const double {}_norm = {};\n",
          p, n, c_array(h.a(), c_double), p, c_double(h.b()), p, c_double(h.a().norm()));
      s += fmt::format(
          "static double {0}_dot(const float x[{1}_STATE_DIM]) {{\n"
          "  double sum = 0.0;\n  int i;\n"
          "  for (i = 0; i < {1}_STATE_DIM; ++i) sum += {0}_a[i] * (double)x[i];\n"
          "  return sum;\n}}\n"
          "static int {0}_contains(const float x[{1}_STATE_DIM]) {{ return {0}_dot(x) <= {0}_b; }}\n"
          "static double {0}_distance(const float x[{1}_STATE_DIM]) {{\n"
          "  const double d = ({0}_dot(x) - {0}_b) / {0}_norm;\n  return d > 0.0 ? d : 0.0;\n}}\n",
          p, name);
    }
  }
  std::vector<std::string> contains;
  for (std::size_t k = 0; k < members.size(); ++k) contains.push_back(fmt::format("{}_target{}_contains(x)", name, k));
  s += fmt::format("\nstatic int {0}_in_target(const float x[{0}_STATE_DIM]) {{\n  return {1};\n}}\n\n", name,
                   fmt::join(contains, " || "));
  if (target.has_center()) {
    s += fmt::format(
        "/* d(s): the distance to the target's centre. */\n"
        "static const double {0}_target_center[{1}] = {2};\n"
        "static double {0}_distance(const float x[{0}_STATE_DIM]) {{\n"
        "  double sum = 0.0;\n  int i;\n"
        "  for (i = 0; i < {0}_STATE_DIM; ++i) {{\n"
        "    const double d = (double)x[i] - {0}_target_center[i];\n    sum += d * d;\n  }}\n"
        "  return sqrt(sum);\n}}\n\n",
        name, n, c_array(target.center(), c_double));
  } else {
    std::string body = fmt::format("  double d = {}_target0_distance(x);\n", name);
    for (std::size_t k = 1; k < members.size(); ++k) {
      body += fmt::format("  {{\n    const double e = {}_target{}_distance(x);\n    if (e < d) d = e;\n  }}\n",
                          name, k);
    }
    s += fmt::format(
        "/* d(s): the distance to the target set (0 inside){1}. */\n"
        "static double {0}_distance(const float x[{0}_STATE_DIM]) {{\n{2}  return d;\n}}\n\n",
        name, members.size() > 1 ? ", the smallest over the union's members" : "", body);
  }
  return s;
}

std::string header_top(const Network& net, const std::string& name, const std::string& about) {
  std::string upper = name;
  for (char& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return fmt::format(
      "/* {0}.h: a feed-forward controller generated by dsrl.{3}\n"
      " * C99, no allocation, no global state written, only {6} from libm. */\n"
      "#ifndef {1}_H\n#define {1}_H\n\n#ifdef __cplusplus\nextern \"C\" {{\n#endif\n\n"
      "#define {0}_OBS_DIM {4}\n#define {0}_ACT_DIM {5}\n\n"
      "/* act = network(obs). {2} floating-point operations per call (a multiply-add counts 2,\n"
      " * a bias 1; activations are not counted). */\n"
      "void {0}_act(const float obs[{0}_OBS_DIM], float act[{0}_ACT_DIM]);\n",
      name, upper, fmt::format("{:.0f}", net.flops()), about, net.input_size(), net.output_size(),
      net.has_angle_inputs() ? "tanhf, expf, cosf and sinf" : "tanhf and expf");
}

std::string header_bottom(const std::string& name) {
  std::string upper = name;
  for (char& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return fmt::format("\n#ifdef __cplusplus\n}}\n#endif\n\n#endif /* {}_H */\n", upper);
}

}  // namespace

CExport to_c(const Network& network, std::string_view name_view) {
  require(is_c_identifier(name_view), "C export: '{}' is not a C identifier", name_view);
  const std::string name(name_view);
  CExport code;
  code.name = name;
  code.flops = network.flops();
  code.header = header_top(network, name, "") + header_bottom(name);
  code.source = fmt::format("#include \"{}.h\"\n\n#include <math.h>\n\n", name) + act_source(network, name);
  return code;
}

CExport to_c(const ExportedPolicy& policy, const task::Task& task, std::string_view name_view) {
  require(is_c_identifier(name_view), "C export: '{}' is not a C identifier", name_view);
  const PolicyMetadata& m = policy.metadata;
  require(task.name() == m.task && task.state_dim() == m.state_dim(),
          "C export: the policy was made for task '{}' with {} states, not '{}' with {}", m.task,
          m.state_dim(), task.name(), task.state_dim());
  const std::string name(name_view);
  const Network& net = policy.network;
  const env::ObservationKind kind = env::parse_observation_kind(m.observation);
  const reward::RewardKind rew = reward::parse_reward_kind(m.reward);
  const bool ds = rew == reward::RewardKind::ds || rew == reward::RewardKind::ds_pac;
  const bool rmdp = kind == env::ObservationKind::rmdp;
  const bool compact = kind == env::ObservationKind::rmdp_compact;
  const bool history_known = ds || rew == reward::RewardKind::pbrs || rew == reward::RewardKind::episodic;

  const std::string about = fmt::format(" Task '{}', {} observations, reward {}, deadline {}, dt {} s.",
                                        m.task, m.observation, m.reward, m.deadline, real(m.dt));
  CExport code;
  code.name = name;
  code.flops = net.flops();
  code.source = fmt::format("#include \"{}.h\"\n\n#include <math.h>\n\n", name) + act_source(net, name);
  code.header = header_top(net, name, about);
  const int n = m.state_dim(), T = m.deadline;
  if (kind == env::ObservationKind::plain) {
    code.header += fmt::format(
        "\n/* Plain observations: obs is the state x_1..x_{} itself (a state-feedback controller). */\n", n);
  } else if (rmdp && !history_known) {
    code.header += fmt::format(
        "\n/* No episode functions: the reward history of reward '{0}' is not reproduced in C. The\n"
        " * embedded loop builds obs itself: x_1..x_{1}, (T - t)/T, r_1/R..r_{2}/R with R = {3} (the\n"
        " * rewards paid before the first reach, 0 from then on), and 1 once the target was reached. */\n",
        m.reward, n, T, real(m.reach_reward));
  } else {
    code.has_episode = true;
    code.header += fmt::format(
        "\n/* The episode an embedded loop keeps: {0}_reset(&e, x0); then each step\n"
        " * {0}_control(&e, x, u), apply u for one period, {0}_advance(&e, x_next); for t < T. It\n"
        " * builds obs = (x, (T - t)/T{1}, reached) as dsrl does. The reward rule is {2}; collisions and\n"
        " * failures end an episode and are not modelled. {0}_advance uses sqrt for the distance to the\n"
        " * target (to its centre for a ball or a bounded box, to the set otherwise, as dsrl's d(s)). */\n"
        "#define {0}_STATE_DIM {3}\n#define {0}_DEADLINE {4}\n\n"
        "typedef struct {{\n"
        "  int t;                    /* steps taken */\n"
        "  int reached;              /* 1 once some x_k, 1 <= k <= t, was in the target */\n"
        "  double balance;           /* shaping rewards paid and not yet paid back */\n"
        "  double previous_distance; /* d(s) of the last state: the distance to the target */\n"
        "{5}"
        "}} {0}_episode;\n\n"
        "void {0}_reset({0}_episode* e, const float x0[{0}_STATE_DIM]);\n"
        "void {0}_control(const {0}_episode* e, const float x[{0}_STATE_DIM], float act[{0}_ACT_DIM]);\n"
        "void {0}_advance({0}_episode* e, const float x[{0}_STATE_DIM]);\n",
        name, rmdp ? ", r_1/R..r_T/R" : compact ? ", balance/R" : "", m.reward, n, T,
        rmdp ? fmt::format("  double history[{}_DEADLINE]; /* rewards paid before the first reach */\n", name) : "");

    code.source += target_source(task.target(), name, n);
    std::string& s = code.source;
    s += fmt::format(
        "void {0}_reset({0}_episode* e, const float x0[{0}_STATE_DIM]) {{\n"
        "  e->t = 0;\n  e->reached = 0;\n  e->balance = 0.0;\n  e->previous_distance = {0}_distance(x0);\n"
        "{1}}}\n\n",
        name, rmdp ? fmt::format("  {{\n    int k;\n    for (k = 0; k < {}_DEADLINE; ++k) e->history[k] = 0.0;\n  }}\n", name) : "");
    const double unit = 1.0 / std::abs(m.reach_reward);
    s += fmt::format(
        "void {0}_control(const {0}_episode* e, const float x[{0}_STATE_DIM], float act[{0}_ACT_DIM]) {{\n"
        "  float obs[{0}_OBS_DIM];\n  int i;\n"
        "  for (i = 0; i < {0}_STATE_DIM; ++i) obs[i] = x[i];\n"
        "  obs[{0}_STATE_DIM] = (float)((double)({0}_DEADLINE - e->t) / {0}_DEADLINE);\n",
        name);
    if (rmdp) {
      s += fmt::format(
          "  for (i = 0; i < {0}_DEADLINE; ++i) obs[{0}_STATE_DIM + 1 + i] = (float)(e->history[i] * {1});\n"
          "  obs[{0}_STATE_DIM + 1 + {0}_DEADLINE] = e->reached ? 1.0f : 0.0f;\n",
          name, c_double(unit));
    } else if (compact) {
      s += fmt::format(
          "  obs[{0}_STATE_DIM + 1] = (float)(e->balance * {1});\n"
          "  obs[{0}_STATE_DIM + 2] = e->reached ? 1.0f : 0.0f;\n",
          name, c_double(unit));
    }
    s += fmt::format("  {}_act(obs, act);\n}}\n\n", name);

    const std::string rule = c_reward_rule(m, task.target().reach_threshold(), "e");
    s += fmt::format(
        "void {0}_advance({0}_episode* e, const float x[{0}_STATE_DIM]) {{\n"
        "  const int T = {0}_DEADLINE;\n"
        "  const int t = e->t + 1;\n"
        "  const double d = {0}_distance(x);\n"
        "  const int in_target = {0}_in_target(x);\n"
        "  const int reached_before = e->reached;\n"
        "  const int first_reach = in_target && !reached_before;\n"
        "  double r = 0.0;\n"
        "{1}"
        "{2}"
        "  (void)T;\n  (void)r;\n"
        "  if (first_reach) e->reached = 1;\n"
        "  e->previous_distance = d;\n"
        "  e->t = t;\n"
        "}}\n",
        name, rule, rmdp ? "  if (!reached_before && !first_reach) e->history[t - 1] = r;\n" : "");
  }
  code.header += header_bottom(name);
  return code;
}

std::string c_reward_rule(const PolicyMetadata& m, double reach_threshold, std::string_view episode) {
  // The reward r_t of docs/SEMANTICS.md for the transition to x at step t (collisions and failures
  // end the episode before a controller would need the next observation).
  const env::ObservationKind kind = env::parse_observation_kind(m.observation);
  const reward::RewardKind rew = reward::parse_reward_kind(m.reward);
  const bool ds = rew == reward::RewardKind::ds || rew == reward::RewardKind::ds_pac;
  const bool rmdp = kind == env::ObservationKind::rmdp;
  const bool compact = kind == env::ObservationKind::rmdp_compact;
  const std::string R = c_double(m.reach_reward);
  if (ds && (rmdp || compact)) {
    const std::string before_reach =
        rew == reward::RewardKind::ds
            ? fmt::format("r = {}->previous_distance - d;", episode)
            : fmt::format("r = t < T ? {} - d : {} - {}->balance;", c_double(reach_threshold),
                          c_double(m.fail_reward), episode);
    return fmt::format(
        "  if (first_reach) {{\n"
        "    r = t < T ? {0} : {0} - {2}->balance;\n"
        "    if (t == T) {2}->balance = 0.0;\n"
        "  }} else if (!reached_before) {{\n"
        "    {1}\n"
        "    {2}->balance += r;\n"
        "  }} else {{\n"
        "    /* equal instalments pay the balance back by the deadline */\n"
        "    r = -{2}->balance / (double)(T - t + 1);\n"
        "    {2}->balance += r;\n"
        "  }}\n",
        R, before_reach, episode);
  }
  if (rmdp && rew == reward::RewardKind::pbrs) {
    return fmt::format("  r = t == T && in_target ? {} : {}->previous_distance - d;\n", R, episode);
  }
  if (rmdp && rew == reward::RewardKind::episodic) return fmt::format("  r = t == T && in_target ? {} : 0.0;\n", R);
  return "";
}

CExport with_header_file(CExport code, std::string_view header_file) {
  require(!header_file.empty() && header_file.find('"') == std::string_view::npos,
          "C export: '{}' cannot be a header file name", header_file);
  const std::string include = fmt::format("#include \"{}.h\"\n", code.name);
  DSRL_ASSERT(code.source.starts_with(include));
  code.source.replace(0, include.size(), fmt::format("#include \"{}\"\n", header_file));
  return code;
}

void write_text_file(const std::string& path, std::string_view text) {
  std::ofstream out(path, std::ios::binary);
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  out.close();
  if (!out) throw Error(fmt::format("{}: cannot write the file", path));
}

void write_c(const CExport& code, const std::string& directory) {
  write_text_file(directory + "/" + code.name + ".h", code.header);
  write_text_file(directory + "/" + code.name + ".c", code.source);
}

}  // namespace dsrl::controller
