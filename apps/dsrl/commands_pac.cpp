// dsrl pac-bound: the numbers of Lemma V.3 / Theorem V.4 for a task; dsrl reproduce pac: the
// paper's PAC case study (Section VI.D, Figs. 7-8) with DGPQ on dcmotor-discrete.

#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "command.h"
#include "reproduce_command.h"
#include "dsrl/agent/dgpq_theorem.h"
#include "dsrl/agent/pac.h"
#include "dsrl/experiment/paper/presets.h"
#include "dsrl/run/config.h"
#include "dsrl/core/error.h"
#include "dsrl/experiment/paper/pac.h"
#include "dsrl/reward/reward.h"
#include "dsrl/task/registry.h"

namespace dsrl::cli {
namespace {

// ---------------------------------------------------------------------------------------------
// pac-bound

struct PacBoundOptions {
  double epsilon = 1.0;
  double delta = 0.05;
  std::string reward = "ds-pac";
  std::string task = "dcmotor-discrete";
  std::optional<int> deadline;
  double reach_reward = 10.0;
  double fail_reward = -10.0;
  double lipschitz = experiment::pac_run_config().lipschitz;
  bool json = false;
};

std::string statement(const agent::PacBound& b) {
  return fmt::format(
      "If a PAC-MDP learner (such as DGPQ) trained with the ds-pac reward and gamma = 1 returns a "
      "policy whose value at an initial state s0 is within epsilon = {} of the optimal value with "
      "probability at least 1 - delta = {}, then with probability at least {} its deadline-safe "
      "probability from s0 is at most epsilon_ds = {} below that of the best policy: "
      "P[P*(s0) - P_pi(s0) <= {}] >= {}.",
      b.epsilon, 1.0 - b.delta, 1.0 - b.delta, b.epsilon_ds, b.epsilon_ds, 1.0 - b.delta);
}

void run_pac_bound(const PacBoundOptions& o) {
  const reward::RewardKind kind = reward::parse_reward_kind(o.reward);
  require(kind == reward::RewardKind::ds_pac,
          fmt::format("pac-bound: --reward must be ds-pac (Lemma V.2 needs every deadline-safe "
                      "episode to return r_fr and every other one r_nr); got '{}'",
                      o.reward));
  const task::Task task = task::load_task(o.task);
  const int deadline = o.deadline.value_or(task.deadline());
  require(deadline >= 1, "--deadline must be >= 1 (got {})", deadline);
  reward::RewardParameters rewards;
  rewards.reach_reward = o.reach_reward;
  rewards.fail_reward = o.fail_reward;
  const agent::PacBound b = agent::pac_bound(task, deadline, rewards, o.epsilon, o.delta);
  const std::string words = statement(b);
  // DGPQ's own sample count for the same epsilon and delta, with reproduce pac's settings.
  run::RunConfig rc = experiment::pac_run_config();
  if (task.name() != rc.task) rc.feature_weights.clear();  // the preset's are dcmotor-discrete's
  rc.task = o.task;
  rc.deadline = deadline;
  rc.reach_reward = o.reach_reward;
  rc.fail_reward = o.fail_reward;
  rc.lipschitz = o.lipschitz;
  rc = run::resolved(rc, task);
  std::optional<agent::DgpqTheorem> t;
  if (task.actions().is_discrete() && o.epsilon > 0 && o.delta > 0 && o.delta < 1) {
    const env::Env env(task, run::env_config(rc));
    t = agent::dgpq_theorem(
        agent::dgpq_theorem_input(env, run::dgpq_config(rc), o.epsilon, o.delta));
  }
  const std::string note = fmt::format(
      "Every ds-pac episode returns exactly r_fr or r_nr, so the value of an initial state lies in "
      "[{}, {}]; the range [{}, {:.6g}] is that of the values-to-go of R-MDP states (which carry "
      "the balance), and it is what enters the learner's sample complexity.",
      b.r_nr, b.r_fr, b.v_min, b.v_max);
  if (o.json) {
    print_json({{"task", task.name()},
                {"deadline", deadline},
                {"reward", "ds-pac"},
                {"epsilon", b.epsilon},
                {"delta", b.delta},
                {"r_fr", b.r_fr},
                {"r_nr", b.r_nr},
                {"epsilon_ds", b.epsilon_ds},
                {"confidence", 1.0 - b.delta},
                {"d_max", b.d_max},
                {"mu", b.mu},
                {"value_range", {b.v_min, b.v_max}},
                {"statement", words},
                {"note", note},
                {"dgpq_theorem",
                 t ? nlohmann::json{{"lipschitz", o.lipschitz},
                                    {"epsilon1", t->epsilon1},
                                    {"sigma2_tol", t->sigma2_tol},
                                    {"radius", t->radius},
                                    {"log10_covering", t->log10_covering},
                                    {"samples_per_update", t->samples_per_update},
                                    {"log10_steps", t->log10_steps},
                                    {"log10_episodes", t->log10_episodes}}
                   : nlohmann::json(nullptr)}});
    return;
  }
  fmt::print("task {}, deadline T = {}, reward ds-pac (r_fr = {}, r_nr = {})\n", task.name(),
             deadline, b.r_fr, b.r_nr);
  fmt::print("epsilon_ds = epsilon / (r_fr - r_nr) = {} / {} = {:.6g}\n", b.epsilon,
             b.r_fr - b.r_nr, b.epsilon_ds);
  fmt::print("value range (Theorem V.4): [r_nr, r_fr + (d_max - mu)(T - 1)] = [{}, {:.6g}]  "
             "(d_max = {:.6g}, the initial box's farthest corner from the target centre; mu = {})\n",
             b.v_min, b.v_max, b.d_max, b.mu);
  fmt::print("{}\n{}\n", words, note);
  if (!t) return;
  fmt::print(
      "DGPQ's theorem for the same epsilon and delta (docs/DGPQ.md; L_Q = {}, reproduce pac's "
      "kernel and features): eps1 = {:.6g}, sigma2_tol = {:.4g}, m = {:.4g} samples per update, "
      "N_U = 10^{:.1f} at radius {:.3g}; at most 10^{:.1f} non-eps-optimal steps = 10^{:.1f} "
      "episodes of T = {}\n",
      o.lipschitz, t->epsilon1, t->sigma2_tol, t->samples_per_update, t->log10_covering, t->radius,
      t->log10_steps, t->log10_episodes, deadline);
}

void add_pac_bound(CLI::App& app) {
  auto o = std::make_shared<PacBoundOptions>();
  CLI::App* cmd = app.add_subcommand(
      "pac-bound", "The PAC bound on the deadline-safe probability (Lemma V.3, Theorem V.4)");
  cmd->add_option("--epsilon", o->epsilon, "Value error epsilon of the PAC-MDP learner")
      ->required()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--delta", o->delta, "Failure probability delta")
      ->required()
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--reward", o->reward, "Reward (only ds-pac carries the bound)")->capture_default_str();
  cmd->add_option("--task", o->task, "Built-in task name or TOML file")->capture_default_str();
  cmd->add_option_function<int>(
      "--deadline", [o](int d) { o->deadline = d; }, "Deadline T (default: the task's)");
  cmd->add_option("--reach-reward", o->reach_reward, "r_fr")->capture_default_str();
  cmd->add_option("--fail-reward", o->fail_reward, "r_nr")->capture_default_str();
  cmd->add_option("--lipschitz", o->lipschitz, "DGPQ L_Q for the theorem's sample count")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--json", o->json, "Print one JSON object");
  cmd->callback([o] { run_pac_bound(*o); });
}

// ---------------------------------------------------------------------------------------------
// reproduce pac

struct ReproducePacFlags {
  experiment::PacOptions options;
  // The first of the seeds; none is chosen for its result (docs/RESULTS.md, PAC section).
  std::uint64_t seed = 1;
  std::string feature_weights;
  bool json = false;
  bool task_given = false;
};

void run_reproduce_pac(ReproducePacFlags f) {
  experiment::PacOptions& o = f.options;
  o.run.seed = f.seed;
  // The preset's weights are dcmotor-discrete's; another task gets the rule (docs/DGPQ.md).
  if (f.task_given) o.run.feature_weights.clear();
  if (!f.feature_weights.empty())
    o.run.feature_weights = parse_number_list(f.feature_weights, "--feature-weights");
  o.progress = !f.json;
  const experiment::PacResult r = experiment::reproduce_pac(o);
  if (o.plots && r.figures.empty())
    fmt::print(stderr, "dsrl: warning: gnuplot failed (see {}/gnuplot.log); no figures written\n",
               o.out);
  if (f.json) {
    print_json(experiment::pac_summary(r));
    return;
  }
  fmt::print("witness search: {} of {} points have a deadline-safe action sequence (P*_lo = {:.2f}, "
             "{} certified unreachable; {:.1f} s)\n",
             r.witnesses.witnesses, r.witnesses.points, r.witnesses.p_star_lo,
             r.witnesses.certified_unreachable, r.witness_s);
  const double threshold = r.witnesses.p_star_lo - r.bound.epsilon_ds;
  fmt::print("epsilon = {}, delta = {}: epsilon_ds = {:.3f}; criterion: peak ds rate >= P*_lo - "
             "epsilon_ds = {:.2f}\n",
             r.bound.epsilon, r.bound.delta, r.bound.epsilon_ds, threshold);
  fmt::print("DGPQ on {} with ds-pac, {} seeds from {}, {} episodes each, {} test points:\n",
             o.run.task, r.runs.size(), o.run.seed, r.runs.front().train.episodes,
             o.run.eval_points);
  for (const experiment::PacSeedResult& s : r.runs) {
    double lipschitz = 0.0;
    for (const auto& [name, value] : s.train.metrics)
      if (name == "lipschitz_lower_bound") lipschitz = value;
    fmt::print("  seed {:>3}: peak {:.2f} after {:>3} episodes (final {:.2f}); criterion {}; "
               "Lipschitz lower bound {:.3g}\n",
               s.seed, s.train.peak_ds_rate, s.train.peak_at, s.train.final_ds_rate,
               s.episodes_to_criterion ? fmt::format("met after {} episodes", *s.episodes_to_criterion)
                                       : std::string("not met"),
               lipschitz);
  }
  fmt::print("DGPQ's guarantee, assumption by assumption (L_Q = {}):\n", o.run.lipschitz);
  for (const std::string& line : r.assumptions)
    if (line.find("this run's terminal samples") == std::string::npos)
      fmt::print("  {}\n", line);
  fmt::print("{} of {} seeds meet the criterion ({:.1f} s)\n", r.holding, r.runs.size(), r.wall_s);
  fmt::print("wrote {0}/seed-S (the DGPQ runs), {0}/witnesses.json, {0}/result.json{1}\n", o.out,
             r.figures.empty() ? "" : ", pac.gp, fig7_cumulative_reward.png, fig8_ds_rate.png");
}

void add_reproduce_pac(CLI::App& app) {
  auto f = std::make_shared<ReproducePacFlags>();
  experiment::PacOptions& o = f->options;
  run::RunConfig& c = o.run;
  CLI::App* cmd = reproduce_command(app)->add_subcommand(
      "pac", "The PAC case study: DGPQ on dcmotor-discrete with ds-pac (paper Figs. 7-8)");
  cmd->add_option("--out", o.out, "Output directory")->required();
  cmd->add_flag("--json", f->json, "Print one JSON object");
  cmd->add_option_function<std::int64_t>(
         "--episodes", [&c](std::int64_t n) { c.episodes = n; }, "Training episodes (default 50)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--points", c.eval_points, "Test initial states")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option_function<std::int64_t>(
         "--eval-every", [&c](std::int64_t n) { c.eval_every = n; },
         "Evaluate every this many episodes (default 2)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--seed", f->seed, "First training seed")->capture_default_str();
  cmd->add_option("--seeds", o.seeds, "Training seeds (seed, seed + 1, ...)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--eval-seed", c.eval_seed, "Seed of the test states")->capture_default_str();
  cmd->add_option("--epsilon", o.epsilon, "Value error epsilon of the PAC statement")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--delta", o.delta, "Failure probability delta")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--observation", c.obs, "Observation the agent learns on")->capture_default_str();
  cmd->add_option("--beam-width", o.search.beam_width, "Witness search: beam width")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--lookahead", o.search.lookahead, "Witness search: look-ahead steps")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--threads", o.search.threads, "Witness search: threads")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_flag("!--no-plots", o.plots, "Do not run gnuplot");
  cmd->add_flag("--overwrite", o.overwrite, "Replace --out (an earlier reproduction) as a whole");
  cmd->add_option("--epsilon1", c.epsilon1, "DGPQ eps1")->capture_default_str();
  cmd->add_option("--lipschitz", c.lipschitz, "DGPQ L_Q")->capture_default_str();
  cmd->add_option("--sigma2-tol", c.sigma2_tol, "DGPQ sigma^2_tol")->capture_default_str();
  cmd->add_option_function<double>(
      "--gamma", [&c](double g) { c.gamma = g; }, "Discount (default 1)");
  cmd->add_option("--bandwidth", c.bandwidth, "GP length scale")->capture_default_str();
  cmd->add_option("--noise", c.noise, "GP noise variance")->capture_default_str();
  cmd->add_option("--budget", c.gp_budget, "GP basis-vector budget")->capture_default_str();
  cmd->add_flag("--relative-to-balance,!--absolute", c.relative_to_balance,
                "Learn U = Q + balance (exact for ds-pac)");
  cmd->add_option("--feature-weights", f->feature_weights,
                  "Comma-separated weights of the observation entries (default: dcmotor-discrete's "
                  "tuned weights; with --task, derived from the task)");
  cmd->add_option_function<std::string>(
      "--task",
      [f](const std::string& t) {
        f->options.run.task = t;
        f->task_given = true;
      },
      "Task with discrete actions (default dcmotor-discrete)");
  cmd->add_option_function<int>(
         "--deadline", [&c](int d) { c.deadline = d; }, "Deadline T (default: the task's)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--theorem", c.theorem,
                "Set eps1 and sigma^2_tol as DGPQ's PAC theorem does for --epsilon and --delta");
  cmd->callback([f] { run_reproduce_pac(*f); });
}

void add_pac_commands(CLI::App& app) {
  add_pac_bound(app);
  add_reproduce_pac(app);
}

}  // namespace
}  // namespace dsrl::cli

DSRL_REGISTER_COMMANDS(70, dsrl::cli::add_pac_commands)
