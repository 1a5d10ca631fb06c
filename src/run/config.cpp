#include "dsrl/run/config.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <sstream>
#include <toml++/toml.h>
#include <type_traits>

#include "dsrl/core/archive.h"
#include "dsrl/core/error.h"
#include "dsrl/core/toml.h"
#include "dsrl/reward/reward.h"
#include "dsrl/run/agents.h"
#include "dsrl/task/registry.h"

namespace dsrl::run {

namespace {

// The config's discount, or the reward's and observation's default when none is given.
double gamma_or_default(const RunConfig& c) {
  return c.gamma.value_or(env::default_gamma(reward::parse_reward_kind(c.reward),
                                             env::parse_observation_kind(c.obs)));
}

}  // namespace

agent::SacConfig sac_settings(const RunConfig& c) {
  agent::SacConfig s;
  s.hidden = c.hidden;
  s.batch_size = c.batch;
  s.buffer_size = c.buffer_size;
  s.learning_starts = c.learning_starts;
  s.learning_rate = c.lr;
  s.gamma = gamma_or_default(c);
  s.tau = c.tau;
  s.train_freq = c.train_freq;
  s.gradient_steps = c.gradient_steps;
  s.initial_ent_coef = c.ent_coef;
  s.learn_ent_coef = !c.fixed_ent_coef;
  s.target_entropy = c.target_entropy;
  s.threads = c.threads;
  if (c.guide == "witnesses") {
    s.demo_share = c.demo_share;
    s.bc_weight = c.bc_weight;
  }
  return s;
}

namespace {

// ---- writing -----------------------------------------------------------------------------------

std::string value_text(const std::string& v) { return toml_string(v); }
std::string value_text(bool v) { return v ? "true" : "false"; }
std::string value_text(double v) {
  // Shortest text that reads back to the same double; a TOML float needs a '.' or an exponent.
  std::string text = fmt::format("{}", v);
  if (text.find_first_of(".eEin") == std::string::npos) text += ".0";
  return text;
}
template <class T>
  requires std::is_integral_v<T>
std::string value_text(T v) {
  return fmt::format("{}", v);
}
template <class T>
std::string value_text(const std::vector<T>& v) {
  std::vector<std::string> items;
  for (const T& x : v) items.push_back(value_text(x));
  return fmt::format("[{}]", fmt::join(items, ", "));
}

template <class T>
bool has_value(const T& v) {
  if constexpr (is_optional_field<T>) {
    return v.has_value();
  } else {
    return true;
  }
}
template <class T>
std::string field_text(const T& v) {
  if constexpr (is_optional_field<T>) {
    return value_text(*v);
  } else {
    return value_text(v);
  }
}

// ---- reading -----------------------------------------------------------------------------------

[[noreturn]] void wrong_type(std::string_view source, std::string_view key, std::string_view what) {
  throw InvalidArgument(fmt::format("{}: '{}' must be {}", source, key, what));
}

void read_value(const toml::node& node, std::string& out, std::string_view source,
                std::string_view key) {
  if (!node.is_string()) wrong_type(source, key, "a string");
  out = *node.value<std::string>();
}
void read_value(const toml::node& node, bool& out, std::string_view source, std::string_view key) {
  if (!node.is_boolean()) wrong_type(source, key, "true or false");
  out = *node.value<bool>();
}
void read_value(const toml::node& node, double& out, std::string_view source,
                std::string_view key) {
  if (!node.is_number()) wrong_type(source, key, "a number");
  out = *node.value<double>();
}
template <class T>
  requires std::is_integral_v<T>
void read_value(const toml::node& node, T& out, std::string_view source, std::string_view key) {
  if (!node.is_integer()) wrong_type(source, key, "a whole number");
  const std::int64_t v = *node.value<std::int64_t>();
  if constexpr (std::is_unsigned_v<T>) {
    if (v < 0) wrong_type(source, key, "a whole number >= 0");
  } else {
    if (v < std::numeric_limits<T>::min() || v > std::numeric_limits<T>::max())
      wrong_type(source, key, fmt::format("a whole number in [{}, {}]",
                                          std::numeric_limits<T>::min(),
                                          std::numeric_limits<T>::max()));
  }
  out = static_cast<T>(v);
}
template <class T>
void read_value(const toml::node& node, std::vector<T>& out, std::string_view source,
                std::string_view key) {
  const toml::array* array = node.as_array();
  if (array == nullptr) {
    // "64,64" as a string, the way the command line writes lists.
    if (!node.is_string()) wrong_type(source, key, "a list like [64, 64]");
    out.clear();
    std::stringstream items(*node.value<std::string>());
    std::string item;
    while (std::getline(items, item, ',')) {
      toml::table parsed;
      try {
        parsed = parse_toml("v = " + item, source);
      } catch (const ParseError&) {
        wrong_type(source, key, "a list like [64, 64]");
      }
      T value{};
      read_value(*parsed.get("v"), value, source, key);
      out.push_back(value);
    }
    return;
  }
  out.clear();
  for (const toml::node& item : *array) {
    T value{};
    read_value(item, value, source, key);
    out.push_back(value);
  }
}
template <class T>
void read_value(const toml::node& node, std::optional<T>& out, std::string_view source,
                std::string_view key) {
  T value{};
  read_value(node, value, source, key);
  out = value;
}

// Result fields only, or result and budget fields, as TOML lines.
std::string fields_text(const RunConfig& c, bool with_budget) {
  std::string out;
  visit_fields(c, [&](const FieldInfo& f, const auto& value) {
    if (!field_applies(f.scope, c) || !has_value(value)) return;
    if (f.role == FieldRole::operational || (f.role == FieldRole::budget && !with_budget)) return;
    out += fmt::format("{} = {}\n", f.name, field_text(value));
  });
  return out;
}

}  // namespace

bool field_applies(FieldScope scope, const RunConfig& config) {
  if (scope == FieldScope::common) return true;
  const AgentDescriptor* agent = find_agent(config.agent);
  if (agent == nullptr) return false;
  if (scope == FieldScope::guided) return agent->guided && config.guide != "none";
  return agent->fields == scope;
}

std::vector<std::string> field_names() {
  std::vector<std::string> names;
  RunConfig c;
  visit_fields(c, [&](const FieldInfo& f, auto&) { names.emplace_back(f.name); });
  return names;
}

void RunConfig::validate() const {
  require(!task.empty(), "train: --task is required (or --config / --resume with a config.toml)");
  const AgentDescriptor& learner = agent_descriptor(agent);
  reward::parse_reward_kind(reward);
  env::parse_observation_kind(obs);
  require(!deadline || *deadline >= 1, "deadline must be >= 1 (got {})", deadline.value_or(0));
  require(seed <= std::uint64_t{std::numeric_limits<std::int64_t>::max()},
          "seed must be below 2^63 (got {})", seed);
  require(eval_seed <= std::uint64_t{std::numeric_limits<std::int64_t>::max()},
          "eval-seed must be below 2^63 (got {})", eval_seed);
  require(std::isfinite(reach_reward) && std::isfinite(fail_reward) && reach_reward > fail_reward,
          "reach-reward ({}) must be finite and exceed fail-reward ({})", reach_reward,
          fail_reward);
  require(std::isfinite(unsafe_weight) && unsafe_weight >= 0, "unsafe-weight must be >= 0 (got {})",
          unsafe_weight);
  require(std::isfinite(unsafe_margin) && unsafe_margin >= 0, "unsafe-margin must be >= 0 (got {})",
          unsafe_margin);
  if (stl_variant) {
    reward::parse_stl_variant(*stl_variant);
    require(reward == "stl", "stl-variant applies to the reward stl, not '{}'", reward);
  }
  require(!termination_penalty || reward::has_step_cost(reward::parse_reward_kind(reward)),
          "termination-penalty applies to the rewards with a per-step cost (distance, stl, "
          "native), not '{}'",
          reward);
  require(!gamma || (*gamma >= 0 && *gamma <= 1), "gamma must be in [0, 1] (got {})",
          gamma.value_or(0));
  require(steps >= 1, "steps must be >= 1 (got {})", steps);
  require(!episodes || *episodes >= 1, "episodes must be >= 1 (got {})", episodes.value_or(0));
  require(!eval_every || *eval_every >= 1, "eval-every must be >= 1 (got {})",
          eval_every.value_or(0));
  require(eval_points >= 1, "eval-points must be >= 1 (got {})", eval_points);
  require(checkpoint_every >= 0, "checkpoint-every must be >= 0 (got {})", checkpoint_every);
  for (int h : hidden)
    require(h >= 1 && h <= (1 << 16), "hidden: layer sizes must be in 1..65536 (got {})", h);
  require(std::isfinite(epsilon1) && epsilon1 > 0, "epsilon1 must be > 0 (got {})", epsilon1);
  require(std::isfinite(lipschitz) && lipschitz >= 0, "lipschitz must be >= 0 (got {})",
          lipschitz);
  require(std::isfinite(sigma2_tol) && sigma2_tol > 0, "sigma2-tol must be > 0 (got {})",
          sigma2_tol);
  require(std::isfinite(bandwidth) && bandwidth > 0, "bandwidth must be > 0 (got {})", bandwidth);
  require(std::isfinite(gp_signal_variance) && gp_signal_variance > 0,
          "gp-signal-variance must be > 0 (got {})", gp_signal_variance);
  require(std::isfinite(noise) && noise > 0, "noise must be > 0 (got {})", noise);
  require(gp_budget >= 1, "gp-budget must be >= 1 (got {})", gp_budget);
  require(envelope_capacity >= 1, "envelope-capacity must be >= 1 (got {})", envelope_capacity);
  for (double w : feature_weights) require(std::isfinite(w), "feature-weights must be finite");
  require(std::isfinite(pac_epsilon) && pac_epsilon > 0, "pac-epsilon must be > 0 (got {})",
          pac_epsilon);
  require(pac_delta > 0 && pac_delta < 1, "pac-delta must be in (0, 1) (got {})", pac_delta);
  // The learner's own checks (SAC's threads, batch, ...; DGPQ's observation size) run when it is
  // built; the ones that need nothing but the config run here, so a bad value fails before a task
  // is loaded.
  require(std::find(std::begin(kGuideNames), std::end(kGuideNames), guide) !=
              std::end(kGuideNames),
          "guide must be one of {} (got '{}')", fmt::join(kGuideNames, ", "), guide);
  if (guide == "witnesses" && !learner.guided) {
    std::vector<std::string_view> guided;
    for (const AgentDescriptor& a : agents())
      if (a.guided) guided.push_back(a.name);
    throw InvalidArgument(
        fmt::format("guide witnesses applies to --agent {}", fmt::join(guided, " or ")));
  }
  require(guide_points >= 1, "guide-points must be >= 1 (got {})", guide_points);
  require(guide_starts >= 1, "guide-starts must be >= 1 (got {})", guide_starts);
  require(guide_iterations >= 1, "guide-iterations must be >= 1 (got {})", guide_iterations);
  require(curriculum_share >= 0 && curriculum_share <= 1,
          "curriculum-share must be in [0, 1] (got {})", curriculum_share);
  learner.validate(*this);
}

RunConfig resolved(const RunConfig& config, const task::Task& task) {
  config.validate();
  RunConfig c = config;
  c.deadline = env::resolve_deadline(task, c.deadline);
  if (c.reward == "stl" && !c.stl_variant) c.stl_variant = reward::to_string(reward::StlVariant::prefix);
  if (reward::has_step_cost(reward::parse_reward_kind(c.reward)) && !c.termination_penalty)
    c.termination_penalty = true;
  c.gamma = gamma_or_default(c);
  const AgentDescriptor& agent = agent_descriptor(c.agent);
  if (c.guide == "auto") c.guide = agent.guided ? "witnesses" : "none";
  if (!c.eval_every) c.eval_every = agent.default_eval_every;
  agent.resolve(c, task);
  return c;
}

std::string unresolved_field(const RunConfig& config) {
  std::vector<std::string_view> names = {"deadline", "gamma", "eval-every"};
  if (const AgentDescriptor* agent = find_agent(config.agent)) {
    const std::span<const std::string_view> own = agent->task_defaults(config);
    names.insert(names.end(), own.begin(), own.end());
  }
  for (std::string_view name : names) {
    bool missing = false;
    visit_fields(config, [&](const FieldInfo& f, const auto& value) {
      if (f.name == name) missing = !has_value(value);
    });
    if (missing) return std::string(name);
  }
  return "";
}

std::string to_toml(const RunConfig& config, std::string_view comment) {
  std::string out;
  if (!comment.empty()) out += fmt::format("# {}\n", comment);
  visit_fields(config, [&](const FieldInfo& f, const auto& value) {
    if (!field_applies(f.scope, config) || !has_value(value)) return;
    out += fmt::format("{} = {}\n", f.name, field_text(value));
  });
  return out;
}

RunConfig from_toml(std::string_view text, std::string_view source, const RunConfig& base) {
  const toml::table table = parse_toml(text, source);
  RunConfig c = base;
  const std::vector<std::string> names = field_names();
  for (const auto& [key, value_node] : table) {
    const std::string name(key.str());
    const toml::node& node = value_node;  // a structured binding cannot be captured (clang 14)
    if (std::find(names.begin(), names.end(), name) == names.end())
      throw InvalidArgument(fmt::format(
          "{}: unknown key '{}' (keys are the option names of dsrl train, e.g. buffer-size)",
          source, name));
    visit_fields(c, [&](const FieldInfo& f, auto& value) {
      if (f.name == name) read_value(node, value, source, name);
    });
  }
  return c;
}

RunConfig read_config_file(const std::string& path, const RunConfig& base) {
  return from_toml(read_text_file(path, "config file"), path, base);
}

void set_field(RunConfig& config, std::string_view name, std::string_view toml_value) {
  const std::vector<std::string> names = field_names();
  require(std::find(names.begin(), names.end(), name) != names.end(),
          "unknown field '{}' (fields are the option names of dsrl train)", name);
  const toml::table parsed = parse_toml(fmt::format("v = {}", toml_value), name);
  visit_fields(config, [&](const FieldInfo& f, auto& value) {
    if (f.name == name) read_value(*parsed.get("v"), value, "", name);
  });
}

std::string identity_hash(const RunConfig& config) {
  return fmt::format("{:016x}", checksum64(fields_text(config, true)));
}

std::string result_hash(const RunConfig& config) {
  return fmt::format("{:016x}", checksum64(fields_text(config, false)));
}

std::vector<std::string> result_differences(const RunConfig& a, const RunConfig& b) {
  std::vector<std::string> diffs;
  std::vector<std::pair<std::string_view, std::string>> left;
  visit_fields(a, [&](const FieldInfo& f, const auto& value) {
    if (f.role == FieldRole::result && field_applies(f.scope, a))
      left.emplace_back(f.name, has_value(value) ? field_text(value) : "(default)");
  });
  std::size_t i = 0;
  visit_fields(b, [&](const FieldInfo& f, const auto& value) {
    if (f.role != FieldRole::result || !field_applies(f.scope, a)) return;
    const std::string right = has_value(value) ? field_text(value) : "(default)";
    if (i < left.size() && left[i].second != right)
      diffs.push_back(fmt::format("{}: {} vs {}", f.name, left[i].second, right));
    ++i;
  });
  return diffs;
}

env::EnvConfig env_config(const RunConfig& c) {
  env::EnvConfig e;
  e.reward = reward::parse_reward_kind(c.reward);
  e.observation = env::parse_observation_kind(c.obs);
  e.deadline = c.deadline;
  e.reward_parameters.reach_reward = c.reach_reward;
  e.reward_parameters.fail_reward = c.fail_reward;
  e.reward_parameters.unsafe_weight = c.unsafe_weight;
  e.reward_parameters.unsafe_margin = c.unsafe_margin;
  if (c.stl_variant) e.reward_parameters.stl_variant = reward::parse_stl_variant(*c.stl_variant);
  e.reward_parameters.termination_penalty = c.termination_penalty.value_or(true);
  return e;
}

std::optional<double> default_target_entropy(const RunConfig& c, const task::Task& task) {
  if (c.guide == "witnesses") return std::nullopt;
  return -static_cast<double>(task.actions().dim());
}

agent::SacConfig sac_config(const RunConfig& c, const task::Task& task) {
  agent::SacConfig s = sac_settings(c);
  if (!s.target_entropy) s.target_entropy = default_target_entropy(c, task);
  return s;
}

agent::DgpqConfig dgpq_config(const RunConfig& c) {
  agent::DgpqConfig d;
  d.relative_to_balance = c.relative_to_balance;
  d.feature_weights = c.feature_weights;
  d.theorem = c.theorem;
  d.pac_epsilon = c.pac_epsilon;
  d.pac_delta = c.pac_delta;
  d.learner.epsilon1 = c.epsilon1;
  d.learner.lipschitz = c.lipschitz;
  d.learner.variance_tolerance = c.sigma2_tol;
  d.learner.gamma = gamma_or_default(c);
  d.learner.envelope_capacity = c.envelope_capacity;
  d.learner.gp.length_scale = c.bandwidth;
  d.learner.gp.signal_variance = c.gp_signal_variance;
  d.learner.gp.noise_variance = c.noise;
  d.learner.gp.budget = c.gp_budget;
  return d;
}

}  // namespace dsrl::run
