// dsrl tasks, dsrl task show, dsrl simulate (open loop, or closed loop with a run or a controller).

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <iostream>
#include <memory>
#include <optional>
#include <span>

#include "command.h"
#include "controller_options.h"
#include "shield_options.h"
#include "dsrl/core/error.h"
#include "dsrl/core/text.h"
#include "dsrl/env/rollout.h"
#include "dsrl/eval/record.h"
#include "dsrl/env/trajectory_csv.h"
#include "dsrl/run/controller.h"
#include "dsrl/shield/shielded_episodes.h"
#include "dsrl/task/registry.h"
#include "dsrl/task/toml.h"

namespace dsrl::cli {
namespace {

void add_tasks(CLI::App& app) {
  auto* cmd = app.add_subcommand("tasks", "List the built-in tasks");
  auto json = std::make_shared<bool>(false);
  cmd->add_flag("--json", *json, "Print one JSON object");
  cmd->callback([json] {
    nlohmann::json tasks = nlohmann::json::array();
    for (const std::string& name : task::builtin_task_names()) {
      const task::Task t = task::builtin_task(name);
      nlohmann::json entry;
      entry["name"] = t.name();
      entry["kind"] = t.kind();
      entry["state_dim"] = t.state_dim();
      if (t.actions().is_discrete()) {
        entry["action_dim"] = nullptr;
        nlohmann::json actions = nlohmann::json::array();
        for (const Vector& a : t.actions().actions()) actions.push_back(run::vector_json(a));
        entry["actions"] = actions;
      } else {
        entry["action_dim"] = t.actions().dim();
        entry["actions"] = nullptr;
      }
      entry["dt"] = t.dt();
      entry["deadlines"] = t.deadlines();
      entry["description"] = t.description();
      tasks.push_back(entry);
    }
    if (*json) {
      print_json({{"tasks", tasks}});
      return;
    }
    fmt::print("{:<18} {:<12} {:>5} {:>8} {:>6}  {:<10} {}\n", "name", "kind", "state", "actions", "dt",
               "deadlines", "description");
    for (const auto& t : tasks) {
      const std::string actions = t["actions"].is_null() ? fmt::format("box {}", t["action_dim"].get<int>())
                                                         : fmt::format("{} set", t["actions"].size());
      fmt::print("{:<18} {:<12} {:>5} {:>8} {:>6}  {:<10} {}\n", t["name"].get<std::string>(),
                 t["kind"].get<std::string>(), t["state_dim"].get<int>(), actions, t["dt"].get<double>(),
                 fmt::format("{}", fmt::join(t["deadlines"].get<std::vector<int>>(), ",")),
                 t["description"].get<std::string>());
    }
  });
}

void add_task_show(CLI::App& app) {
  auto* task_cmd = app.add_subcommand("task", "Inspect a task");
  task_cmd->require_subcommand(1);
  auto* show = task_cmd->add_subcommand("show", "Print a task (built-in name or .toml file) as TOML");
  auto name = std::make_shared<std::string>();
  show->add_option("task", *name, "Built-in task name or path to a .toml task file")->required();
  show->callback([name] { std::cout << task::task_to_toml(task::load_task(*name)); });
}


// Plant inputs held over each period, ';' between steps and ',' between components (--actions).
std::vector<Vector> parse_inputs(std::string_view rest, int action_dim, const std::string& option) {
  std::vector<Vector> inputs;
  while (true) {
    const std::size_t semicolon = rest.find(';');
    const std::string_view item = rest.substr(0, semicolon);
    const std::vector<double> u = parse_number_list(item, fmt::format("{} step {}", option, inputs.size() + 1));
    require(static_cast<int>(u.size()) == action_dim,
            fmt::format("{} step {} has {} components but the plant takes {}", option, inputs.size() + 1, u.size(),
                        action_dim));
    inputs.emplace_back(Eigen::Map<const Vector>(u.data(), static_cast<Eigen::Index>(u.size())));
    if (semicolon == std::string_view::npos) break;
    rest.remove_prefix(semicolon + 1);
  }
  return inputs;
}

void add_simulate(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "simulate",
      "Step a task's plant from x0 through a list of actions (open loop), or in closed loop with a "
      "run's policy or an ONNX controller: the states s_0..s_N, the actions, and per step the marks "
      "(target, unsafe, outside the limits). Nothing ends the loop but a state that is not finite");
  struct Options {
    std::shared_ptr<ControllerOptions> controller = std::make_shared<ControllerOptions>();
    std::shared_ptr<ShieldOptions> shield = std::make_shared<ShieldOptions>();
    std::string x0, actions, trajectories_csv, shield_plan;
    std::optional<int> steps;
    std::uint64_t seed = 0;
    bool json = false;
  };
  auto o = std::make_shared<Options>();
  auto& c = o->controller;
  cmd->add_option_function<std::string>(
      "--task", [c](const std::string& t) { c->task = t; },
      "Built-in task name or .toml file (with --run: instead of the run's own task)");
  cmd->add_option("--x0", o->x0, "Initial state, comma-separated")->required();
  cmd->add_option("--actions", o->actions,
                  "Open loop: plant inputs held over each period, ';' between steps, ',' between components");
  cmd->add_option("--run", c->run, "Closed loop with this run's deterministic policy (SAC or DGPQ)");
  add_controller_options(cmd, c, "off", "as ARCH-COMP's benchmarks define their closed loops");
  cmd->add_option_function<int>(
      "--steps", [o](int n) { o->steps = n; },
      "Closed loop: control periods N (default: T; observations with time or memory stop at the "
      "episode's end)");
  cmd->add_option_function<std::string>(
      "--obs", [c](const std::string& t) { c->observation = t; },
      "With --controller and no dsrl metadata: the observation it takes (plain, time, rmdp, rmdp-compact)");
  cmd->add_option_function<int>(
      "--deadline", [c](int d) { c->deadline = d; },
      "Closed loop: the deadline T of the episode judged along the loop (default: the run's, the file's or "
      "the task's)");
  cmd->add_option("--trajectories", o->trajectories_csv,
                  "CSV file: the states, inputs, rewards and marks, with the task (dsrl plot --trajectories "
                  "draws it)");
  add_shield_options(cmd, o->shield);
  cmd->add_option("--seed", o->seed, "With --shield: the seed of its witness searches")->capture_default_str();
  cmd->add_option("--shield-plan", o->shield_plan,
                  "With --shield: the first plan (T plant inputs as --actions writes them, e.g. the initial_plan "
                  "of an earlier --json), checked, instead of the shield's own");
  cmd->add_flag("--json", o->json,
                "Print one JSON object: {\"states\": [[...]], \"actions\": [[...]], \"rewards\", "
                "\"in_target\", \"in_unsafe\", \"outside_limits\"} (closed loop: also \"end\", \"episode\"; "
                "with --shield \"shield\": the first plan, each step's check and the interventions)");
  cmd->callback([o] {
    const ControllerOptions& c = *o->controller;
    const bool closed = !c.run.empty() || !c.controller.empty();
    require(!closed || o->actions.empty(),
            "give --actions (open loop) or --run/--controller (closed loop), not both");
    require(closed || !o->actions.empty(), "give --actions (open loop) or --run DIR / --controller FILE (closed loop)");
    require(!c.run.empty() || c.task, "--task is required (or --run DIR for a trained run)");
    require(closed || (!o->steps && !c.observation && !c.deadline && c.clip == "off" && !o->shield->on),
            "--steps, --obs, --deadline, --clip and --shield are for a closed loop (--run or --controller)");
    require(!o->shield->on || !o->steps, "--shield plays one episode (T steps): --steps does not apply");
    require(o->shield->on || o->shield_plan.empty(), "--shield-plan goes with --shield");
    const std::vector<double> x0_values = parse_number_list(o->x0, "--x0");
    const Vector x0 = Eigen::Map<const Vector>(x0_values.data(), static_cast<Eigen::Index>(x0_values.size()));
    std::optional<task::Task> task;
    env::Trajectory path;
    nlohmann::json extra = nlohmann::json::object();
    std::string shield_line;
    std::string header, footer;
    if (closed) {
      run::Controller controller = run::open_controller(c.spec());
      for (const std::string& note : controller.notes) fmt::print(stderr, "dsrl: note: {}\n", note);
      const env::Env& env = controller.env;
      require(x0.size() == env.task().state_dim(), "--x0 has {} entries but task '{}' has {} states", x0.size(),
              env.task().name(), env.task().state_dim());
      const int steps = o->steps.value_or(env.deadline());
      require(steps >= 0, "--steps must be >= 0 (got {})", steps);
      const std::unique_ptr<env::Policy> policy = controller.policy();
      env::ClosedLoop loop;
      if (o->shield->on) {
        Rng rng(o->seed);
        std::optional<std::vector<Vector>> plan;
        if (!o->shield_plan.empty()) plan = parse_inputs(o->shield_plan, env.action_dim(), "--shield-plan");
        shield::ShieldedEpisode shielded =
            plan ? shield::run_shielded(env, *policy, x0, o->shield->config(), rng, *plan)
                 : shield::run_shielded(env, *policy, x0, o->shield->config(), rng);
        extra["shield"] = shield::to_json(shielded, env.task().dt());
        loop.trajectory = std::move(shielded.trajectory);
        loop.episode = shielded.episode;
        shield_line = shield::summary_line(shielded);
      } else {
        loop = env::closed_loop(env, *policy, x0, steps);
      }
      path = std::move(loop.trajectory);
      task = env.task();
      const env::EpisodeSummary& e = loop.episode;
      extra["end"] = env::to_string(loop.end);
      extra["episode"] = eval::episode_json(e);
      header = fmt::format("task {} (dt = {} s, T = {}), {}, actions {}clipped, {} steps from x0 = {}\n",
                           env.task().name(), env.task().dt(), env.deadline(), controller.description,
                           env.config().clip_actions ? "" : "not ", steps, vector_text(x0));
      const bool finished = e.steps == env.deadline() || e.collision_step || e.failure_step;
      footer = fmt::format("episode over steps 1..{}{}: {}, reach step {}, return {:.6g}\n", e.steps,
                           finished ? "" : " (not finished)", eval::outcome_text(e, env.deadline()),
                           e.reach_step ? std::to_string(*e.reach_step) : "-", e.episode_return);
      if (loop.end == env::ClosedLoopEnd::episode_end) {
        footer += fmt::format("stopped at step {}: the {} observation exists only while the episode lasts\n",
                              path.actions.size(), env::to_string(env.config().observation));
      }
    } else {
      task = task::load_task(*c.task);
      const task::Task& t = *task;
      require(static_cast<int>(x0.size()) == t.state_dim(),
              fmt::format("--x0 has {} entries but task '{}' has {} states", x0.size(), t.name(), t.state_dim()));
      const std::vector<Vector> inputs = parse_inputs(o->actions, t.plant().action_dim(), "--actions");
      path = env::simulate(t, x0, inputs);
      header = fmt::format("task {} (dt = {} s), open loop, {} inputs from x0 = {}\n", t.name(), t.dt(),
                           inputs.size(), vector_text(x0));
    }
    if (!o->trajectories_csv.empty()) {
      const std::vector<int> label = {0};
      env::write_trajectories_csv_file(o->trajectories_csv, *task, std::span<const env::Trajectory>(&path, 1),
                                       label, "dsrl simulate: " + header.substr(0, header.size() - 1));
    }
    const bool diverged = !path.states.back().allFinite();
    if (o->json) {
      nlohmann::json out = run::trajectory_json(path);
      out.update(extra);
      print_json(out);
      return;
    }
    fmt::print("{}{}", header, run::trajectory_text(*task, path));
    if (diverged) fmt::print("diverged at step {} (the state is no longer finite)\n", path.states.size() - 1);
    fmt::print("{}{}", footer, shield_line);
  });
}

void add_task_commands(CLI::App& app) {
  add_tasks(app);
  add_task_show(app);
  add_simulate(app);
}

}  // namespace
}  // namespace dsrl::cli

DSRL_REGISTER_COMMANDS(10, dsrl::cli::add_task_commands)
