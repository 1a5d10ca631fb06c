#include "dsrl/controller/sac_export.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <nlohmann/json.hpp>

#include "dsrl/core/error.h"
#include "dsrl/core/text.h"

namespace dsrl::controller {

std::string input_name(const InputSlot& slot) {
  switch (slot.kind) {
    case InputKind::state: return fmt::format("x{}", slot.index + 1);
    case InputKind::time_left: return "time_left";
    case InputKind::balance: return "balance";
    case InputKind::reward_history: return fmt::format("r{}", slot.index + 1);
    case InputKind::reached: return "reached";
  }
  DSRL_ASSERT(false);
  return "";
}

InputSlot parse_input_name(std::string_view name) {
  if (name == "time_left") return {InputKind::time_left, 0};
  if (name == "balance") return {InputKind::balance, 0};
  if (name == "reached") return {InputKind::reached, 0};
  if (name.size() >= 2 && (name[0] == 'x' || name[0] == 'r')) {
    int k = 0;
    const auto [end, ec] = std::from_chars(name.data() + 1, name.data() + name.size(), k);
    if (ec == std::errc() && end == name.data() + name.size() && k >= 1) {
      return {name[0] == 'x' ? InputKind::state : InputKind::reward_history, k - 1};
    }
  }
  throw InvalidArgument(fmt::format(
      "unknown controller input '{}' (expected x<i>, time_left, balance, r<k> or reached)", name));
}

int PolicyMetadata::state_dim() const {
  return static_cast<int>(std::count_if(inputs.begin(), inputs.end(), [](const InputSlot& s) {
    return s.kind == InputKind::state;
  }));
}

PolicyMetadata policy_metadata(const env::Env& env) {
  const task::Task& task = env.task();
  require(!task.actions().is_discrete(),
          "task '{}' has discrete actions: only continuous-action policies can be exported",
          task.name());
  PolicyMetadata m;
  m.task = task.name();
  const env::ObservationKind kind = env.config().observation;
  m.observation = env::to_string(kind);
  for (int i = 0; i < task.state_dim(); ++i) m.inputs.push_back({InputKind::state, i});
  if (kind != env::ObservationKind::plain) m.inputs.push_back({InputKind::time_left, 0});
  if (kind == env::ObservationKind::rmdp) {
    for (int k = 0; k < env.deadline(); ++k) m.inputs.push_back({InputKind::reward_history, k});
  }
  if (kind == env::ObservationKind::rmdp_compact) m.inputs.push_back({InputKind::balance, 0});
  if (kind == env::ObservationKind::rmdp || kind == env::ObservationKind::rmdp_compact) {
    m.inputs.push_back({InputKind::reached, 0});
  }
  DSRL_ASSERT(static_cast<int>(m.inputs.size()) == controller_input_dim(env));
  m.dt = task.dt();
  m.deadline = env.deadline();
  m.action_low = env.action_low();
  m.action_high = env.action_high();
  m.spec = task.spec(env.deadline());
  m.reward = reward::to_string(env.config().reward);
  m.reach_reward = env.config().reward_parameters.reach_reward;
  m.fail_reward = env.config().reward_parameters.fail_reward;
  return m;
}

namespace {

/// The first layer on the controller's inputs [x (unscaled), the other features] and, for angle
/// states, on their cos and sin (Network's angle features), from the actor's first layer on
/// dsrl's observation, in which state i is (x_i - c_i) / h_i (scaled tasks) or x_i, and an angle
/// state is (cos x_i, sin x_i) in place. W obs + b with obs_i = (x_i - c_i) / h_i is
/// (W_i / h_i) x_i + (b - W_i c_i / h_i): exact in double.
Layer input_layer(const Layer& first, const env::Env& env) {
  const task::Task& task = env.task();
  const std::vector<int>& angles = task.features().angles;
  const int n = task.state_dim(), m = static_cast<int>(angles.size());
  const int k = controller_input_dim(env);
  const Box* box = task.features().scale ? &env.observation_scale() : nullptr;
  Layer out{Matrix::Zero(first.output_size(), k + 2 * m), first.bias, first.activation};
  int position = 0, angle = 0;
  for (int i = 0; i < n; ++i) {
    if (std::find(angles.begin(), angles.end(), i) != angles.end()) {
      out.weight.col(k + angle) = first.weight.col(position);
      out.weight.col(k + m + angle) = first.weight.col(position + 1);
      ++angle;
      position += 2;
    } else if (box != nullptr) {
      const double h = box->half_width()[i], c = box->center()[i];
      out.weight.col(i) = first.weight.col(position) / h;
      out.bias -= first.weight.col(position) * (c / h);
      ++position;
    } else {
      out.weight.col(i) = first.weight.col(position++);
    }
  }
  for (int e = n; e < k; ++e) out.weight.col(e) = first.weight.col(position++);
  DSRL_ASSERT(position == env.observation_dim());
  return out;
}

/// The angle states in increasing order: the network's angle inputs.
std::vector<int> angle_states(const task::Task& task) {
  std::vector<int> angles = task.features().angles;
  std::sort(angles.begin(), angles.end());
  return angles;
}

}  // namespace

std::optional<std::string> export_limitation(const task::Task& task) {
  if (task.features().angles.empty()) return std::nullopt;
  std::vector<std::string> angles;
  for (int i : task.features().angles) angles.push_back(fmt::format("x{}", i + 1));
  return fmt::format("task '{}' observes {} as (cos, sin): its policy exports to onnx and c, not to "
                     "polar or verisig (they take only affine input layers)",
                     task.name(), fmt::join(angles, ", "));
}

int controller_input_dim(const env::Env& env) {
  return env.observation_dim() - static_cast<int>(env.task().features().angles.size());
}

ExportedPolicy export_sac_policy(const nn::Mlp<float>& actor, const env::Env& env) {
  PolicyMetadata metadata = policy_metadata(env);
  const int n = env.observation_dim(), a = env.action_dim();
  require(actor.input_size() == n && actor.output_size() == 2 * a,
          "SAC actor is {} -> {}, but task '{}' with '{}' observations needs {} -> {} (means, then "
          "log-stds)",
          actor.input_size(), actor.output_size(), env.task().name(), metadata.observation, n, 2 * a);
  Network mlp = Network::from_mlp(actor);
  std::vector<Layer> layers = mlp.layers();

  // The means are the first A rows of the output layer; tanh squashes them.
  Layer& out = layers.back();
  out.weight = Matrix(out.weight.topRows(a));
  out.bias = Vector(out.bias.head(a));
  out.activation = Activation::tanh;

  layers.front() = input_layer(layers.front(), env);

  // low + (y + 1)/2 (high - low) = y (high - low)/2 + (high + low)/2.
  const Vector scale = 0.5 * (metadata.action_high - metadata.action_low);
  const Vector offset = 0.5 * (metadata.action_high + metadata.action_low);
  return {Network(std::move(layers), scale, offset, angle_states(env.task())), std::move(metadata)};
}

void controller_input(const env::Env& env, Eigen::Ref<Vector> out) {
  const int k = controller_input_dim(env), n = env.task().state_dim();
  require(out.size() == k, "controller input: buffer has {} entries, expected {}", out.size(), k);
  out.head(n) = env.state();
  out.tail(k - n) = env.observation().tail(k - n);
}

void check_fits(const Network& network, const env::Env& env, std::string_view what) {
  require(!env.discrete_actions(), "{}: task '{}' has discrete actions; a controller network "
          "gives continuous ones", what, env.task().name());
  require(network.input_size() == controller_input_dim(env),
          "{}: controller takes {} inputs, but task '{}' with '{}' observations gives {}", what,
          network.input_size(), env.task().name(), env::to_string(env.config().observation),
          controller_input_dim(env));
  require(network.output_size() == env.action_dim(),
          "{}: controller gives {} outputs, but task '{}' takes {} actions", what,
          network.output_size(), env.task().name(), env.action_dim());
}

namespace {

std::string json_array(const Vector& v) {
  return nlohmann::json(std::vector<double>(v.data(), v.data() + v.size())).dump();
}

std::string number(double x) { return fmt::format("{}", x); }

}  // namespace

std::vector<std::pair<std::string, std::string>> metadata_properties(const PolicyMetadata& m) {
  std::vector<std::string> names;
  for (const InputSlot& slot : m.inputs) names.push_back(input_name(slot));
  return {{"dsrl.task", m.task},
          {"dsrl.observation", m.observation},
          {"dsrl.inputs", fmt::format("{}", fmt::join(names, ","))},
          {"dsrl.dt", number(m.dt)},
          {"dsrl.deadline", std::to_string(m.deadline)},
          {"dsrl.action_low", json_array(m.action_low)},
          {"dsrl.action_high", json_array(m.action_high)},
          {"dsrl.spec", m.spec},
          {"dsrl.reward", m.reward},
          {"dsrl.reach_reward", number(m.reach_reward)},
          {"dsrl.fail_reward", number(m.fail_reward)}};
}

PolicyMetadata parse_metadata_properties(
    const std::vector<std::pair<std::string, std::string>>& properties) {
  auto get = [&](const std::string& key) -> const std::string& {
    for (const auto& [k, v] : properties) {
      if (k == key) return v;
    }
    throw InvalidArgument(fmt::format("controller metadata: no '{}'", key));
  };
  auto to_double = [&](const std::string& key) {
    const std::string& text = get(key);
    double x = 0.0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), x);
    require(ec == std::errc() && end == text.data() + text.size() && std::isfinite(x),
            "controller metadata: '{}' is not a number: '{}'", key, text);
    return x;
  };
  auto to_vector = [&](const std::string& key) {
    const nlohmann::json j = nlohmann::json::parse(get(key), nullptr, false);
    require(j.is_array(), "controller metadata: '{}' is not a JSON array", key);
    Vector v(static_cast<Eigen::Index>(j.size()));
    for (std::size_t i = 0; i < j.size(); ++i) {
      require(j[i].is_number(), "controller metadata: '{}' has a non-number", key);
      v[static_cast<Eigen::Index>(i)] = j[i].get<double>();
    }
    return v;
  };
  PolicyMetadata m;
  m.task = get("dsrl.task");
  m.observation = get("dsrl.observation");
  env::parse_observation_kind(m.observation);
  const std::string& inputs = get("dsrl.inputs");
  for (std::string_view name : split(inputs)) m.inputs.push_back(parse_input_name(name));
  m.dt = to_double("dsrl.dt");
  m.deadline = static_cast<int>(to_double("dsrl.deadline"));
  m.action_low = to_vector("dsrl.action_low");
  m.action_high = to_vector("dsrl.action_high");
  require(m.action_low.size() == m.action_high.size(),
          "controller metadata: action_low and action_high differ in size");
  m.spec = get("dsrl.spec");
  m.reward = get("dsrl.reward");
  reward::parse_reward_kind(m.reward);
  m.reach_reward = to_double("dsrl.reach_reward");
  m.fail_reward = to_double("dsrl.fail_reward");
  return m;
}

}  // namespace dsrl::controller
