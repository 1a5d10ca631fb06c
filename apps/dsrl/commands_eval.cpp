// dsrl optimal: the bracket on the best deadline-safe rate; dsrl eval: a trained run's rate.

#include <fmt/format.h>

#include <chrono>
#include <memory>
#include <optional>
#include <cstdint>
#include <fstream>
#include <string>

#include "command.h"
#include "controller_options.h"
#include "shield_options.h"
#include "dsrl/core/error.h"
#include "dsrl/env/trajectory_csv.h"
#include "dsrl/eval/optimal.h"
#include "dsrl/eval/witness.h"
#include "dsrl/verify/reachability/reach.h"
#include "dsrl/run/loaded_run.h"
#include "dsrl/shield/shielded_episodes.h"
#include "dsrl/task/registry.h"

namespace dsrl::cli {
namespace {

struct OptimalOptions {
  std::string task;
  std::optional<int> deadline;
  int points = 1000;
  std::uint64_t seed = 0;
  int threads = 1;
  int max_iterations = eval::SearchBudget{}.max_iterations;
  int max_starts = eval::SearchBudget{}.max_starts;
  double max_seconds = 0.0;
  bool certify_unreachable = false;
  int max_pieces = verify::ReachBudget{}.max_pieces;
  bool json = false;
  std::string witnesses;
};

void run_optimal(const OptimalOptions& o) {
  const task::Task task = task::load_task(o.task);
  eval::OptimalConfig config;
  if (o.deadline) {
    require(*o.deadline >= 1, "--deadline must be >= 1 (got {})", *o.deadline);
    config.deadline = *o.deadline;
  }
  config.points = o.points;
  config.seed = o.seed;
  config.threads = o.threads;
  config.budget.max_iterations = o.max_iterations;
  config.budget.max_starts = o.max_starts;
  if (o.max_seconds > 0.0) config.budget.max_seconds = o.max_seconds;
  const auto start = std::chrono::steady_clock::now();
  eval::OptimalResult r = eval::optimal_bracket(task, config);
  std::optional<int> by_tube;
  if (o.certify_unreachable) {
    verify::ReachBudget reach;
    reach.max_pieces = o.max_pieces;
    by_tube = verify::tighten_upper_bound(task, r, reach, o.threads, config.confidence);
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!o.witnesses.empty()) eval::write_witnesses_csv(o.witnesses, task, r);
  if (o.json) {
    nlohmann::json j = eval::to_json(r);
    j["certified_by_tube"] = by_tube ? nlohmann::json(*by_tube) : nlohmann::json(nullptr);
    j["seed"] = o.seed;
    j["seconds"] = seconds;
    print_json(j);
    return;
  }
  fmt::print("{} T={}: P* in [{:.3f}, {:.3f}] on {} points ({} witnesses, {} certified "
             "unreachable, {} undecided); 95% for P* itself: [{:.3f}, {:.3f}]; {:.1f} s\n",
             r.task, r.deadline, r.p_star_lo, r.p_star_hi, r.points, r.witnesses,
             r.certified_unreachable, r.points - r.witnesses - r.certified_unreachable, r.ci95.lo,
             r.ci95.hi, seconds);
  if (by_tube) fmt::print("of the certified unreachable, {} by the reachable tube\n", *by_tube);
  fmt::print("method: {}\n", r.method);
}

void add_optimal(CLI::App& app) {
  auto options = std::make_shared<OptimalOptions>();
  CLI::App* cmd = app.add_subcommand(
      "optimal", "Bracket the best deadline-safe rate any controller can reach (P*)");
  cmd->add_option("--task", options->task, "Built-in task name or TOML file")->required();
  cmd->add_option_function<int>(
      "--deadline", [options](int d) { options->deadline = d; }, "Deadline T (default: the task's)");
  cmd->add_option("--points", options->points, "Initial states drawn from the initial box")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--seed", options->seed, "Seed of the states and the searches")
      ->capture_default_str();
  cmd->add_option("--threads", options->threads, "Worker threads")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--max-iterations", options->max_iterations,
                  "Gradient iterations per optimisation start")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--max-starts", options->max_starts, "Optimisation starts per state")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--max-seconds", options->max_seconds,
                  "Wall-clock limit per state (0: none; a limit makes results machine-dependent)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--certify-unreachable", options->certify_unreachable,
                "Also run dsrl unreachable's tube on the undecided states: a lower upper bound "
                "where it certifies (continuous actions; linear or expression ODE plants)");
  cmd->add_option("--max-pieces", options->max_pieces,
                  "With --certify-unreachable: tube pieces followed per state")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--witnesses", options->witnesses,
                  "Write every witness as a trajectory CSV (dsrl plot --trajectories draws it)");
  cmd->add_flag("--json", options->json, "Print one JSON object");
  cmd->callback([options]() { run_optimal(*options); });
}

struct EvalOptions {
  std::shared_ptr<ControllerOptions> controller = std::make_shared<ControllerOptions>();
  int points = 1000;
  std::uint64_t seed = 0;
  int threads = 1;
  std::string interval = "wilson";
  std::string episodes_csv;
  std::string trajectories_csv;
  std::string states = "all";
  std::shared_ptr<ShieldOptions> shield = std::make_shared<ShieldOptions>();
  std::string disturbance;
  bool json = false;
};

/// --shield and --disturbance: the shielded evaluation and the disturbed one, on the same states.
nlohmann::json shield_part(const EvalOptions& o, const env::Env& env, const env::PolicyFactory& policy,
                           const std::vector<Vector>& states, const eval::EvaluationConfig& config) {
  if (!o.shield->on && o.disturbance.empty()) return nullptr;
  const shield::ShieldConfig shield = o.shield->config();
  std::optional<shield::Disturbance> disturbance;
  if (!o.disturbance.empty()) disturbance = shield::parse_disturbance(o.disturbance, o.seed);
  eval::EvaluationConfig plain = config;
  plain.keep_episodes = false;
  return shield::shield_record(env, policy, states, o.shield->on ? &shield : nullptr, plain,
                               disturbance ? &*disturbance : nullptr);
}

void write_episodes(const std::string& path, const std::vector<Vector>& states,
                    const std::vector<env::EpisodeSummary>& episodes) {
  std::ofstream out(path, std::ios::trunc);
  if (!out) throw Error(fmt::format("--episodes {}: cannot write", path));
  eval::write_episodes_csv(out, states, episodes);
  if (!out) throw Error(fmt::format("--episodes {}: writing failed", path));
}

/// The trajectories of the evaluation states `which` picks, as CSV.
void write_trajectories(const EvalOptions& o, const env::Env& env, const env::PolicyFactory& policy,
                        const std::vector<Vector>& states,
                        const std::vector<env::EpisodeSummary>& episodes, const std::string& source) {
  const std::vector<int> chosen = run::select_states(o.states, episodes);
  if (chosen.empty()) {
    fmt::print(stderr, "dsrl: note: --states {} picks none of the {} states; {} not written\n", o.states,
               states.size(), o.trajectories_csv);
    return;
  }
  const std::vector<env::Trajectory> trajectories = run::trajectories_of(env, policy, states, chosen);
  env::write_trajectories_csv_file(
      o.trajectories_csv, env.task(), trajectories, chosen,
      fmt::format("dsrl eval: {}, states '{}' of {} (seed {}), T = {}, clip {}", source, o.states,
                  states.size(), o.seed, env.deadline(), env.config().clip_actions ? "on" : "off"));
}

void run_eval(const EvalOptions& o) {
  const ControllerOptions& c = *o.controller;
  require(!o.trajectories_csv.empty() || o.states == "all",
          "--states picks the states of --trajectories; give --trajectories FILE.csv");
  eval::EvaluationConfig config;
  config.points = o.points;
  config.seed = o.seed;
  config.threads = o.threads;
  config.interval = eval::parse_interval_method(o.interval);
  // The shield's evaluations run on the same states.
  config.keep_episodes = !o.episodes_csv.empty() || !o.trajectories_csv.empty() || o.shield->on ||
                         !o.disturbance.empty();
  const auto start = std::chrono::steady_clock::now();
  require(o.shield->on || (o.shield->budget.empty() && o.shield->margin == 0.0 && o.shield->search == "on"),
          "--shield-budget, --shield-search and --margin go with --shield");
  require(!o.shield->on || o.trajectories_csv.empty(),
          "--trajectories shows the controller alone; dsrl rollout --shield or simulate --shield write shielded "
          "trajectories");
  nlohmann::json j, shielded;
  eval::EvaluationResult r;
  std::string what;
  if (!c.controller.empty()) {
    const run::Controller controller = run::open_controller(c.spec());
    for (const std::string& note : controller.notes) fmt::print(stderr, "dsrl: note: {}\n", note);
    run::ControllerEvaluation e = run::evaluate_controller(controller, config);
    if (!o.episodes_csv.empty()) write_episodes(o.episodes_csv, e.states, e.result.episodes);
    if (!o.trajectories_csv.empty())
      write_trajectories(o, controller.env, controller.policy, e.states, e.result.episodes, controller.source);
    j = std::move(e.record);
    r = std::move(e.result);
    shielded = shield_part(o, controller.env, controller.policy, e.states, config);
    what = fmt::format("{} on {} ({} observations, clip {}, T={})", c.controller, controller.env.task().name(),
                       env::to_string(controller.env.config().observation), c.clip, r.deadline);
  } else {
    require(!c.run.empty(), "give --run DIR (a trained run) or --controller FILE.onnx");
    require(!c.observation, "--obs is for --controller (a run acts on the observation it was trained on)");
    const run::RunEvaluation e = run::evaluate_run(c.run, config, true, c.task, c.deadline, c.clip == "on");
    for (const std::string& note : e.run.notes) fmt::print(stderr, "dsrl: note: {}\n", note);
    if (!o.episodes_csv.empty()) write_episodes(o.episodes_csv, e.states, e.result.episodes);
    if (!o.trajectories_csv.empty())
      write_trajectories(o, e.run.env, e.run.policy.factory, e.states, e.result.episodes, "run " + c.run);
    j = e.record;
    r = e.result;
    shielded = shield_part(o, e.run.env, e.run.policy.factory, e.states, config);
    what = fmt::format("{} ({} {} on {}, T={}, {} steps{})", c.run, e.run.config.agent, e.run.config.reward,
                       e.run.config.task, r.deadline, e.run.header.steps, c.clip == "on" ? "" : ", clip off");
  }
  if (!shielded.is_null()) j.update(shielded);
  j["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (o.json) {
    print_json(j);
    return;
  }
  fmt::print("{}: deadline-safe {:.3f} [{:.3f}, {:.3f}] on {} points; reached {:.3f}, collided {:.3f}, "
             "missed {:.3f}, failed {:.3f}",
             what, r.ds_rate, r.ci.lo, r.ci.hi, r.points, r.reach_rate, r.collision_rate, r.miss_rate,
             r.failure_rate);
  if (r.mean_reach_step) fmt::print("; mean reach step {:.2f}", *r.mean_reach_step);
  fmt::print("\n");
  if (!shielded.is_null()) fmt::print("{}", shield::shield_record_text(shielded));
}

void add_eval(CLI::App& app) {
  auto options = std::make_shared<EvalOptions>();
  auto& c = options->controller;
  CLI::App* cmd = app.add_subcommand(
      "eval", "Deadline-safe rate of a trained run's deterministic policy, or of an ONNX controller, "
              "with its interval");
  cmd->add_option("--run", c->run, "Run directory (what dsrl train wrote)");
  add_controller_options(cmd, c, "on", "as in training");
  cmd->add_option("--points", options->points, "Initial states drawn from the initial box")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--seed", options->seed, "Seed of the initial states")->capture_default_str();
  cmd->add_option("--threads", options->threads, "Worker threads")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--interval", options->interval, "wilson or clopper-pearson (95 %)")
      ->capture_default_str();
  cmd->add_option("--episodes", options->episodes_csv,
                  "CSV file: one row per initial state with its outcome and steps");
  cmd->add_option("--trajectories", options->trajectories_csv,
                  "CSV file: the closed-loop trajectories (states, inputs, rewards, marks) of the "
                  "states --states picks, with the task (dsrl plot --trajectories draws it)");
  cmd->add_option("--states", options->states,
                  "all, failing (not deadline-safe), or 0-based indices i,j,... (the index column of "
                  "--episodes)")
      ->capture_default_str();
  cmd->add_option_function<std::string>(
      "--task", [c](const std::string& t) { c->task = t; },
      "With --run: evaluate on this task instead of the run's own copy; with --controller: the task "
      "it acts on (a built-in name or a file)");
  cmd->add_option_function<std::string>(
      "--obs", [c](const std::string& t) { c->observation = t; },
      "With --controller and no dsrl metadata: the observation it takes (plain, time, rmdp, rmdp-compact)");
  cmd->add_option_function<int>(
      "--deadline", [c](int d) { c->deadline = d; },
      "Evaluate at this deadline (not for rmdp observations; default: the run's or the file's)");
  add_shield_options(cmd, options->shield);
  cmd->add_option("--disturbance", options->disturbance,
                  "W or W,P: also evaluate on a plant the controller and the shield do not know: every step adds "
                  "a uniform disturbance in [-W, W] to each state entry, and a linear plant's A and B entries are "
                  "scaled by 1 + [-P, P] per episode (drawn from --seed)");
  cmd->add_flag("--json", options->json,
                "Print one JSON object (with --shield: \"shield\" holds the shielded rate, the intervention rate "
                "and the shield's time per step; with --disturbance: \"disturbed\")");
  cmd->callback([options]() { run_eval(*options); });
}

void add_commands(CLI::App& app) {
  add_optimal(app);
  add_eval(app);
}

}  // namespace
}  // namespace dsrl::cli

DSRL_REGISTER_COMMANDS(55, dsrl::cli::add_commands)
