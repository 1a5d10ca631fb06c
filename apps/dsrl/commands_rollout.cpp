// dsrl rollout (episodes under a run's policy, an ONNX controller or a fixed policy) and dsrl props
// (Propositions IV.1 and IV.2).

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cmath>
#include <memory>
#include <numeric>
#include <optional>

#include "command.h"
#include "controller_options.h"
#include "shield_options.h"
#include "dsrl/core/error.h"
#include "dsrl/core/text.h"
#include "dsrl/env/env.h"
#include "dsrl/env/policy.h"
#include "dsrl/env/propositions.h"
#include "dsrl/env/rollout.h"
#include "dsrl/env/trajectory_csv.h"
#include "dsrl/eval/evaluate.h"
#include "dsrl/eval/record.h"
#include "dsrl/run/controller.h"
#include "dsrl/shield/shielded_episodes.h"
#include "dsrl/task/registry.h"

namespace dsrl::cli {
namespace {

void add_rollout(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "rollout", "Play episodes of a task under a trained run's policy, an ONNX controller or a fixed "
                 "policy: states, actions, rewards and per step the marks (target, unsafe, outside "
                 "the limits)");
  struct Options {
    std::shared_ptr<ControllerOptions> controller = std::make_shared<ControllerOptions>();
    std::string reward = "ds", observation = "time", policy = "random";
    int episodes = 10;
    std::uint64_t seed = 0;
    reward::RewardParameters parameters;
    std::string trajectories_csv;
    std::shared_ptr<ShieldOptions> shield = std::make_shared<ShieldOptions>();
    bool json = false;
  };
  auto o = std::make_shared<Options>();
  auto& c = o->controller;
  cmd->add_option("--run", c->run, "Run directory: play its deterministic policy (SAC or DGPQ) on its own task");
  add_controller_options(cmd, c, "on", "as in training");
  cmd->add_option_function<std::string>(
      "--task", [c](const std::string& t) { c->task = t; },
      "Built-in task name or .toml file (with --run: instead of the run's own task)");
  cmd->add_option_function<int>(
      "--deadline", [c](int d) { c->deadline = d; }, "Deadline T (default: the task's, the run's or the file's)");
  auto* reward = cmd->add_option("--reward", o->reward, "ds, ds-pac, pbrs, episodic, distance, stl, native")
                     ->capture_default_str();
  auto* obs = cmd->add_option("--obs", o->observation, "plain, time, rmdp, rmdp-compact")->capture_default_str();
  auto* policy = cmd->add_option("--policy", o->policy, "random (uniform actions) or zero (the action nearest 0)")
                     ->capture_default_str();
  cmd->add_option("--episodes", o->episodes, "Number of episodes")->capture_default_str();
  cmd->add_option("--seed", o->seed, "Random seed (initial states and random actions)")->capture_default_str();
  std::vector<CLI::Option*> parameters = {
      cmd->add_option("--reach-reward", o->parameters.reach_reward, "R_reach (--policy)")->capture_default_str(),
      cmd->add_option("--fail-reward", o->parameters.fail_reward, "R_fail (ds-pac; --policy)")->capture_default_str(),
      cmd->add_option("--unsafe-weight", o->parameters.unsafe_weight, "w_u (distance; --policy)")->capture_default_str(),
      cmd->add_option("--unsafe-margin", o->parameters.unsafe_margin, "m (distance; --policy)")->capture_default_str()};
  cmd->add_option("--trajectories", o->trajectories_csv,
                  "CSV file: every episode's states, inputs, rewards and marks, with the task (dsrl plot "
                  "--trajectories draws it)");
  add_shield_options(cmd, o->shield);
  cmd->add_flag("--json", o->json,
                "Print one JSON object (each episode with its trajectory; with --shield its \"shield\" part)");
  cmd->callback([o, reward, obs, policy, parameters] {
    require(o->episodes >= 1 && o->episodes <= 10'000'000,
            "--episodes must be in 1..10000000 (got {})", o->episodes);
    const ControllerOptions& c = *o->controller;
    const bool closed_loop = !c.run.empty() || !c.controller.empty();
    require(!c.run.empty() || c.task, "--task is required (or --run DIR for a trained run)");
    require(!closed_loop || policy->count() == 0, "--policy plays a fixed policy; it cannot go with {}",
            c.run.empty() ? "--controller" : "--run");
    require(c.run.empty() || (reward->count() == 0 && obs->count() == 0),
            "--run plays the run's own reward and observation: --reward and --obs cannot go with it");
    for (const CLI::Option* p : parameters)
      require(!closed_loop || p->count() == 0, "{} is for --policy (a run or a controller has its own)",
              p->get_name());
    require(closed_loop || c.clip == "on", "--clip is for --run and --controller (fixed policies act inside the box)");
    require(o->policy == "random" || o->policy == "zero",
            "--policy must be random or zero (got '{}')", o->policy);
    // Outlives `actor`: a run's policies use the parameters its factory holds.
    std::optional<run::Controller> controller;
    Rng rng(o->seed);
    ControllerOptions options = c;
    if (!closed_loop || obs->count() > 0) options.observation = o->observation;
    if (!closed_loop || reward->count() > 0) options.reward = o->reward;
    run::ControllerSpec spec = options.spec();
    if (!closed_loop) {
      spec.policy_name = fmt::format("policy {}", o->policy);
      spec.reward_parameters = o->parameters;
      // Random actions come from the episodes' generator, as they always have.
      spec.policy = [&controller, &rng, zero = o->policy == "zero"]() -> std::unique_ptr<env::Policy> {
        const task::ActionSpace& actions = controller->env.task().actions();
        if (zero) return std::make_unique<env::ZeroPolicy>(actions);
        return std::make_unique<env::RandomPolicy>(actions, rng);
      };
    }
    controller.emplace(run::open_controller(spec));
    for (const std::string& note : controller->notes) fmt::print(stderr, "dsrl: note: {}\n", note);
    const std::unique_ptr<env::Policy> actor = controller->policy();
    env::Env env = controller->env;
    std::string description = controller->description;
    std::vector<env::Trajectory> trajectories;
    std::vector<env::EpisodeSummary> summaries;
    std::vector<shield::ShieldedEpisode> shielded;
    if (o->shield->on) {
      shielded = shield::play_shielded(env, *actor, rng, o->episodes, o->shield->config());
      for (shield::ShieldedEpisode& e : shielded) {
        summaries.push_back(e.episode);
        trajectories.push_back(std::move(e.trajectory));
      }
      description += ", shielded";
    } else {
      summaries = env::play_episodes(env, *actor, rng, o->episodes, &trajectories);
    }
    if (!o->trajectories_csv.empty()) {
      std::vector<int> labels(summaries.size());
      std::iota(labels.begin(), labels.end(), 0);
      env::write_trajectories_csv_file(
          o->trajectories_csv, env.task(), trajectories, labels,
          fmt::format("dsrl rollout: {}, {} episodes (seed {}), T = {}", description, o->episodes, o->seed,
                      env.deadline()));
    }
    const int safe = eval::count_deadline_safe(summaries);
    const double rate = eval::deadline_safe_rate(summaries);
    const std::string reward_name = reward::to_string(env.config().reward);
    if (o->json) {
      nlohmann::json episodes = nlohmann::json::array();
      for (std::size_t e = 0; e < summaries.size(); ++e) {
        nlohmann::json ep = eval::episode_json(summaries[e]);
        ep.update(run::trajectory_json(trajectories[e]));
        if (!shielded.empty()) ep["shield"] = shield::to_json(shielded[e], env.task().dt());
        episodes.push_back(std::move(ep));
      }
      print_json({{"task", env.task().name()},
                  {"deadline", env.deadline()},
                  {"reward", reward_name},
                  {"obs", env::to_string(env.config().observation)},
                  {"controller", description},
                  {"clip", env.config().clip_actions},
                  {"episodes", episodes},
                  {"ds_rate", rate}});
      return;
    }
    fmt::print("task {} (T = {}, dt = {} s), reward {}, {} observations, {}{}, {} episodes (seed {})\n",
               env.task().name(), env.deadline(), env.task().dt(), reward_name,
               env::to_string(env.config().observation), description,
               env.config().clip_actions ? "" : ", actions not clipped", o->episodes, o->seed);
    const std::size_t shown = std::min<std::size_t>(summaries.size(), 20);
    auto step_text = [](const std::optional<int>& k) { return k ? std::to_string(*k) : std::string("-"); };
    for (std::size_t e = 0; e < shown; ++e) {
      const env::EpisodeSummary& s = summaries[e];
      fmt::print("\nepisode {} from x0 = {}: {}, reach step {}, collision step {}, failure step {}, return {:.6g}\n",
                 e, vector_text(trajectories[e].states.front()), eval::outcome_name(eval::classify(s)),
                 step_text(s.reach_step), step_text(s.collision_step), step_text(s.failure_step), s.episode_return);
      fmt::print("{}", run::trajectory_text(env.task(), trajectories[e]));
      if (!shielded.empty()) fmt::print("{}", shield::summary_line(shielded[e]));
    }
    if (shown < summaries.size())
      fmt::print("\n... ({} more episodes; --json or --trajectories FILE.csv gives all)\n", summaries.size() - shown);
    fmt::print("\ndeadline-safe rate: {:.4f} ({} of {})\n", rate, safe, o->episodes);
  });
}

void add_props(CLI::App& app) {
  auto* cmd = app.add_subcommand("props", "Check Propositions IV.1 and IV.2 on the chain MDP by enumeration");
  auto length = std::make_shared<int>(3);
  auto deadline = std::make_shared<int>(5);
  auto json = std::make_shared<bool>(false);
  cmd->add_option("--chain", *length, "Chain length N (states 0..N)")->capture_default_str();
  cmd->add_option("--deadline", *deadline, "Deadline T (2^T sequences are enumerated; T <= 24)")->capture_default_str();
  cmd->add_flag("--json", *json, "Print one JSON object");
  cmd->callback([length, deadline, json] {
    const env::PropositionReport r = env::check_propositions(*length, *deadline);
    nlohmann::json returns = nlohmann::json::object();
    auto number = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); };
    for (const auto& [name, value] : r.returns) {
      returns[name] = {{"asap", number(value.asap)}, {"slowest_deadline_safe", number(value.slowest_deadline_safe)}};
    }
    const nlohmann::json out = {{"chain", r.chain_length},
                                {"deadline", r.deadline},
                                {"policies_enumerated", r.policies_enumerated},
                                {"deadline_safe_count", r.deadline_safe_count},
                                {"asap_count", r.asap_count},
                                {"asap_subset_of_deadline_safe", r.asap_subset_of_deadline_safe},
                                {"ds_returns_distinct_over_deadline_safe", r.ds_returns_distinct_over_deadline_safe},
                                {"returns", returns}};
    if (*json) {
      print_json(out);
      return;
    }
    fmt::print("chain of length {}, deadline {}: {} open-loop action sequences\n", r.chain_length, r.deadline,
               r.policies_enumerated);
    fmt::print("deadline-safe: {}   ASAP: {}   ASAP subset of deadline-safe (Prop. IV.2): {}\n",
               r.deadline_safe_count, r.asap_count, r.asap_subset_of_deadline_safe ? "yes" : "no");
    fmt::print("ASAP set {} the deadline-safe set (Prop. IV.1)\n",
               r.asap_count == r.deadline_safe_count ? "equals" : "differs from");
    fmt::print("distinct ds returns over deadline-safe sequences (Lemma V.1): {}\n",
               r.ds_returns_distinct_over_deadline_safe);
    fmt::print("{:<10} {:>10} {:>22}\n", "reward", "ASAP", "slowest deadline-safe");
    for (const auto& [name, value] : r.returns) {
      fmt::print("{:<10} {:>10.6g} {:>22.6g}\n", name, value.asap, value.slowest_deadline_safe);
    }
  });
}

void add_rollout_commands(CLI::App& app) {
  add_rollout(app);
  add_props(app);
}

}  // namespace
}  // namespace dsrl::cli

DSRL_REGISTER_COMMANDS(20, dsrl::cli::add_rollout_commands)
