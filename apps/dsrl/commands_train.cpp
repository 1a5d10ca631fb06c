// dsrl train: SAC on a task (issue 4). Every hyper-parameter is an option and a key of the TOML
// file given with --config (keys are the option names without dashes); options given on the command
// line win over the file. The resolved configuration is written to OUT/config.toml, and --resume
// without
// --config reads it back, so `dsrl train --out DIR --resume [--steps N]` continues a run.

#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <toml++/toml.h>

#include "command.h"
#include "dsrl/agent/dgpq.h"
#include "dsrl/agent/sac_train.h"
#include "dsrl/core/error.h"
#include "dsrl/env/env.h"
#include "dsrl/task/registry.h"

namespace dsrl::cli {
namespace {

struct TrainSettings {
  std::string task, reward = "ds", observation = "rmdp-compact", agent = "sac", out, config;
  std::string hidden = "256,256";
  int deadline = 0;
  std::int64_t steps = 100'000;
  std::uint64_t seed = 0, eval_seed = 1'000'003;
  std::int64_t eval_every = 5'000;
  std::int64_t checkpoint_every = 0;
  int eval_points = 20;
  int episodes = 0;
  int threads = 1;
  bool resume = false, json = false, fixed_ent_coef = false;
  std::optional<double> gamma, target_entropy;
  agent::SacConfig sac;
  reward::RewardParameters reward_parameters;
};

std::vector<int> parse_hidden(const std::string& text) {
  std::vector<int> sizes;
  for (double v : parse_number_list(text, "--hidden")) {
    require(v >= 1 && v <= 1 << 16 && v == std::floor(v),
            fmt::format("--hidden: layer sizes must be whole numbers in 1..65536, got {}", v));
    sizes.push_back(static_cast<int>(v));
  }
  return sizes;
}

// One option: how it reads from TOML and how it prints back.
struct Key {
  CLI::Option* option;
  std::function<void(const toml::node&)> read;
  std::function<void(toml::table&)> write;
};

template <class T>
Key make_key(CLI::Option* option, T& target, const std::string& key) {
  Key k{option, nullptr, nullptr};
  k.read = [&target, key](const toml::node& node) {
    if constexpr (std::is_same_v<T, bool>) {
      auto v = node.value<bool>();
      require(v.has_value(), fmt::format("config: '{}' must be true or false", key));
      target = *v;
    } else if constexpr (std::is_integral_v<T>) {
      auto v = node.value<std::int64_t>();
      require(v.has_value(), fmt::format("config: '{}' must be an integer", key));
      target = static_cast<T>(*v);
    } else if constexpr (std::is_floating_point_v<T>) {
      auto v = node.value<double>();
      require(v.has_value(), fmt::format("config: '{}' must be a number", key));
      target = *v;
    } else if constexpr (std::is_same_v<T, std::optional<double>>) {
      auto v = node.value<double>();
      require(v.has_value(), fmt::format("config: '{}' must be a number", key));
      target = *v;
    } else {
      if (const auto* arr = node.as_array()) {  // hidden = [256, 256]
        std::string joined;
        for (const auto& e : *arr) {
          auto v = e.value<std::int64_t>();
          require(v.has_value(), fmt::format("config: '{}' must list integers", key));
          joined += (joined.empty() ? "" : ",") + std::to_string(*v);
        }
        target = joined;
      } else {
        auto v = node.value<std::string>();
        require(v.has_value(), fmt::format("config: '{}' must be a string", key));
        target = *v;
      }
    }
  };
  k.write = [&target, key](toml::table& t) {
    if constexpr (std::is_same_v<T, std::optional<double>>) {
      if (target) t.insert_or_assign(key, *target);
    } else if constexpr (std::is_same_v<T, std::uint64_t>) {
      t.insert_or_assign(key, static_cast<std::int64_t>(target));
    } else if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) {
      t.insert_or_assign(key, static_cast<std::int64_t>(target));
    } else {
      t.insert_or_assign(key, target);
    }
  };
  return k;
}

// DGPQ (discrete actions): episodes instead of steps; its progress.csv has one row per evaluation.
void run_train_dgpq(const TrainSettings& o, const env::Env& env) {
  require(env.discrete_actions(),
          fmt::format("train: --agent dgpq needs a task with a discrete action set; '{}' has continuous "
                      "actions (use --agent sac)", env.task().name()));
  agent::DgpqConfig config = agent::default_dgpq_config(env);
  config.learner.gamma = o.gamma.value_or(env.default_gamma());
  config.eval_points = o.eval_points;
  config.eval_seed = o.eval_seed;
  const int episodes = o.episodes > 0 ? o.episodes
                                      : static_cast<int>(std::max<std::int64_t>(1, o.steps / env.deadline()));
  Rng rng(o.seed);
  std::filesystem::create_directories(o.out);
  const agent::DgpqTrainResult r = agent::train_dgpq(env, config, episodes, rng);
  agent::write_dgpq_progress_csv(o.out + "/progress.csv", r);
  const double final_return = r.rows.empty() ? 0.0 : r.rows.back().mean_return;
  const double steps_per_s = r.wall_s > 0 ? static_cast<double>(r.steps) / r.wall_s : 0.0;
  if (o.json) {
    print_json({{"agent", "dgpq"},
                {"episodes", r.episodes},
                {"steps", r.steps},
                {"wall_s", r.wall_s},
                {"steps_per_s", steps_per_s},
                {"delayed_updates", r.delayed_updates},
                {"peak_ds_rate", r.peak_ds_rate},
                {"episodes_to_peak", r.episodes_to_peak},
                {"final_ds_rate", r.final_ds_rate},
                {"final_eval_return", final_return},
                {"out", o.out}});
  } else {
    fmt::print("DGPQ: {} episodes ({} steps) in {:.2f} s: final ds_rate {:.3f}, peak {:.3f} after {} "
               "episodes; {}/progress.csv\n",
               r.episodes, r.steps, r.wall_s, r.final_ds_rate, r.peak_ds_rate, r.episodes_to_peak, o.out);
  }
}

void run_train(TrainSettings& o, std::map<std::string, Key>& keys) {
  std::string config_path = o.config;
  if (config_path.empty() && o.resume && !o.out.empty() &&
      std::filesystem::exists(o.out + "/config.toml"))
    config_path = o.out + "/config.toml";
  if (!config_path.empty()) {
    toml::table table;
    try {
      table = toml::parse_file(config_path);
    } catch (const toml::parse_error& e) {
      throw ParseError(fmt::format("{}: {}", config_path, e.description()),
                       static_cast<int>(e.source().begin.line),
                       static_cast<int>(e.source().begin.column));
    }
    for (const auto& [name, node] : table) {
      const std::string key(name.str());
      auto it = keys.find(key);
      require(it != keys.end() && key != "config",
              fmt::format("{}: unknown key '{}' (keys are the option names of dsrl train)",
                          config_path, key));
      if (it->second.option->count() == 0) it->second.read(node);
    }
  }
  require(!o.task.empty(), "train: --task is required (or --config / --resume with a config.toml)");
  require(!o.out.empty(), "train: --out is required");
  require(o.agent == "sac" || o.agent == "dgpq",
          fmt::format("train: --agent must be sac or dgpq (got '{}')", o.agent));
  o.sac.hidden = parse_hidden(o.hidden);
  o.sac.threads = o.threads;
  o.sac.target_entropy = o.target_entropy;
  o.sac.learn_ent_coef = !o.fixed_ent_coef;

  env::EnvConfig env_config;
  env_config.reward = reward::parse_reward_kind(o.reward);
  env_config.observation = env::parse_observation_kind(o.observation);
  require(o.deadline >= 0, fmt::format("--deadline must be >= 1 (got {})", o.deadline));
  env_config.deadline = o.deadline;
  env_config.reward_parameters = o.reward_parameters;
  env::Env env(task::load_task(o.task), env_config);
  o.sac.gamma = o.gamma.value_or(env.default_gamma());

  agent::TrainOptions options;
  options.steps = o.steps;
  options.eval_every = o.eval_every;
  options.checkpoint_every = o.checkpoint_every;
  options.eval_points = o.eval_points;
  options.seed = o.seed;
  options.eval_seed = o.eval_seed;
  options.out_dir = o.out;
  options.resume = o.resume;
  options.progress_line = o.json ? 0 : -1;
  options.validate();
  o.sac.validate();

  std::filesystem::create_directories(o.out);
  {
    toml::table resolved;
    for (auto& [name, key] : keys)
      if (name != "config" && name != "resume" && name != "json" && name != "gamma")
        key.write(resolved);
    resolved.insert_or_assign("gamma", o.sac.gamma);
    std::ofstream out(o.out + "/config.toml", std::ios::trunc);
    out << "# dsrl train, fully resolved: dsrl train --config " << o.out << "/config.toml\n"
        << resolved << '\n';
  }

  if (o.agent == "dgpq") {
    run_train_dgpq(o, env);
    return;
  }
  const agent::TrainResult r = agent::train_sac(env, o.sac, options);
  if (o.json) {
    print_json({{"steps", r.steps},
                {"episodes", r.episodes},
                {"updates", r.updates},
                {"wall_s", r.wall_s},
                {"eval_s", r.eval_s},
                {"checkpoint_s", r.checkpoint_s},
                {"checkpoints", r.checkpoints},
                {"steps_per_s", r.steps_per_s},
                {"train_steps_per_s", r.train_steps_per_s},
                {"final_ds_rate", r.final_ds_rate},
                {"final_eval_return", r.final_eval_return},
                {"out", o.out}});
  } else {
    fmt::print(
        "trained {} steps in {:.2f} s ({:.0f} steps/s; {:.0f} without evaluation and "
        "checkpoints): ds_rate {:.3f}, eval return {:.3f}; {}/progress.csv, {}/policy.dsrl\n",
        r.steps, r.wall_s, r.steps_per_s, r.train_steps_per_s, r.final_ds_rate, r.final_eval_return,
        o.out, o.out);
  }
}

void add_train(CLI::App& app) {
  auto* cmd =
      app.add_subcommand("train", "Train a controller with SAC (progress.csv, policy.dsrl)");
  auto o = std::make_shared<TrainSettings>();
  auto keys = std::make_shared<std::map<std::string, Key>>();
  auto add = [&](const std::string& name, auto& target, const std::string& help) {
    CLI::Option* opt = cmd->add_option("--" + name, target, help);
    if constexpr (!std::is_same_v<std::decay_t<decltype(target)>, std::optional<double>>)
      opt->capture_default_str();
    keys->emplace(name, make_key(opt, target, name));
  };
  auto flag = [&](const std::string& name, bool& target, const std::string& help) {
    CLI::Option* opt = cmd->add_flag("--" + name, target, help);
    keys->emplace(name, make_key(opt, target, name));
  };
  add("task", o->task, "Built-in task name or .toml task file");
  add("deadline", o->deadline, "Deadline T (0: the task's)");
  add("reward", o->reward, "ds, ds-pac, pbrs, episodic, distance, stl, native");
  add("obs", o->observation, "plain, time, rmdp, rmdp-compact");
  add("agent", o->agent, "sac (continuous actions) or dgpq (discrete actions)");
  add("episodes", o->episodes, "dgpq: training episodes (0: --steps / deadline)");
  add("steps", o->steps, "Environment steps in total (a resume continues up to it)");
  add("seed", o->seed, "Random seed (networks, exploration, batches)");
  add("out", o->out, "Run directory (config.toml, progress.csv, policy.dsrl)");
  add("hidden", o->hidden, "Hidden layer sizes of actor and critics, e.g. 256,256");
  add("batch", o->sac.batch_size, "Batch size");
  add("buffer-size", o->sac.buffer_size, "Replay buffer capacity");
  add("learning-starts", o->sac.learning_starts, "Uniform random actions for this many steps");
  add("lr", o->sac.learning_rate, "Adam learning rate (actor, critics, entropy coefficient)");
  add("gamma", o->gamma,
      "Discount (default: 1 for ds/ds-pac with time in the observation, else 0.99)");
  add("tau", o->sac.tau, "Polyak coefficient of the target critics");
  add("train-freq", o->sac.train_freq, "Environment steps between updates");
  add("gradient-steps", o->sac.gradient_steps, "Updates each time");
  add("ent-coef", o->sac.initial_ent_coef, "Initial entropy coefficient");
  flag("fixed-ent-coef", o->fixed_ent_coef, "Keep the entropy coefficient at --ent-coef");
  add("target-entropy", o->target_entropy, "Target entropy (default: -dim(A))");
  add("eval-every", o->eval_every, "Steps between evaluations (each writes a progress row)");
  add("checkpoint-every", o->checkpoint_every,
      "Steps between checkpoints (at the next evaluation; 0: at every one; always at the end)");
  add("eval-points", o->eval_points, "Initial states of the evaluation");
  add("eval-seed", o->eval_seed, "Seed of the evaluation's initial states");
  add("threads", o->threads, "Threads per update (1 or 2; results do not depend on it)");
  add("reach-reward", o->reward_parameters.reach_reward, "R_reach");
  add("fail-reward", o->reward_parameters.fail_reward, "R_fail (ds-pac)");
  add("unsafe-weight", o->reward_parameters.unsafe_weight, "w_u (distance)");
  add("unsafe-margin", o->reward_parameters.unsafe_margin, "m (distance)");
  add("config", o->config, "TOML file whose keys are these option names");
  flag("resume", o->resume, "Continue the run in --out from its policy.dsrl");
  flag("json", o->json, "Print one JSON object at the end (and no progress line)");
  cmd->callback([o, keys] { run_train(*o, *keys); });
}

}  // namespace
}  // namespace dsrl::cli

DSRL_REGISTER_COMMANDS(50, dsrl::cli::add_train)
