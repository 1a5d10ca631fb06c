#pragma once
// The configuration of a training run: every option of `dsrl train`, typed, with its default, its
// help text and its TOML key (the option's name without dashes: `--buffer-size` is `buffer-size`).
// A RunConfig is read from and written to TOML (a run directory's config.toml is the file a user
// edits and passes back with --config), checked once by validate(), and resolved: the defaults
// that depend on other fields (the deadline, gamma, the evaluation interval, DGPQ's episodes, the
// STL variant and termination rule of the rewards they apply to) are filled in from the task, so
// that a written config.toml says everything the run used.
//
// Every field has a role. `result` fields determine what the run computes (same result fields and
// seed → the same progress file and policy, byte for byte); `budget` fields say how long it trains
// (a resumed run may extend them); `operational` fields change only how it runs (threads,
// checkpoints). identity_hash() covers result and budget fields: two runs with the same hash are
// the same run.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dsrl/agent/dgpq.h"
#include "dsrl/agent/sac.h"
#include "dsrl/env/env.h"
#include "dsrl/task/task.h"

namespace dsrl::run {

enum class FieldRole { result, budget, operational };
/// Which learner a field belongs to (or both); `guided`: SAC runs that are taught (guide other
/// than none) only, so that an unguided run's config.toml holds no guide settings but
/// guide = "none", which a stored config needs since the default is auto.
enum class FieldScope { common, sac, dgpq, guided };

struct FieldInfo {
  std::string_view name;  ///< the TOML key and the command-line option without "--"
  std::string_view help;
  FieldRole role = FieldRole::result;
  FieldScope scope = FieldScope::common;
};

struct RunConfig {
  // What to learn.
  std::string task;  ///< a built-in task name or a .toml task file
  std::optional<int> deadline;
  std::string reward = "ds";
  std::string obs = "rmdp-compact";
  std::string agent{agent::kSacName};  ///< a learner of run/agents.h
  std::uint64_t seed = 0;
  double reach_reward = 10.0;
  double fail_reward = -10.0;
  double unsafe_weight = 1.0;
  double unsafe_margin = 0.1;
  /// stl only (default prefix): which reading of the dense STL reward (reward::StlVariant).
  std::optional<std::string> stl_variant;
  /// distance, stl, native only (default on): the termination rule of rewards with a per-step
  /// cost (reward/reward.h).
  std::optional<bool> termination_penalty;
  std::optional<double> gamma;  ///< default: 1 for ds/ds-pac with time in the observation, else 0.99
  // How long, and how it is watched.
  std::int64_t steps = 150'000;      ///< sac: environment steps
  std::optional<std::int64_t> episodes;  ///< dgpq: episodes (default: steps / deadline)
  std::optional<std::int64_t> eval_every;  ///< in the learner's unit (default: sac 5000, dgpq 2)
  int eval_points = 20;
  std::uint64_t eval_seed = 1'000'003;
  std::int64_t checkpoint_every = 25'000;
  int threads = 1;
  // SAC. Sized for tasks of a few states and a deadline of tens of steps (docs/TRAINING.md): they
  // learn in minutes on one core; `--preset paper` gives SB3's 256-256, batch 256, lr 3e-4.
  std::vector<int> hidden{64, 64};
  int batch = 64;
  std::int64_t buffer_size = 1'000'000;
  std::int64_t learning_starts = 100;
  double lr = 1e-3;
  double tau = 0.005;
  int train_freq = 1;
  int gradient_steps = 1;
  double ent_coef = 1.0;
  bool fixed_ent_coef = false;
  /// default: -dim(A) (default_target_entropy); a guided run's learner derives its own from its
  /// witnesses (agent::guided_target_entropy), so a resolved guided config leaves it unset
  std::optional<double> target_entropy;
  // SAC taught by witnesses (docs/TRAINING.md, "Guided training"; run/guide.h).
  /// auto (the default: witnesses for a learner that can be taught, SAC, and none for the others;
  /// a run that finds no witness trains unguided with a note), none (the paper's method) or
  /// witnesses (no witness found is an error). resolved() turns auto into one of the other two.
  std::string guide = "auto";
  int guide_points = 200;      ///< initial states the witnesses are searched on
  int guide_starts = 12;       ///< search budget per state: optimisation starts
  int guide_iterations = 150;  ///< and gradient iterations per start
  double demo_share = 0.25;
  double bc_weight = 1.0;
  double curriculum_share = 0.5;
  bool corrections = true;
  // DGPQ.
  double epsilon1 = 0.025;
  double lipschitz = 2.0;
  double sigma2_tol = 0.3;
  double bandwidth = 0.03;
  double gp_signal_variance = 1.0;
  double noise = 0.1;
  int gp_budget = 100;
  int envelope_capacity = 20'000;
  bool relative_to_balance = true;
  std::vector<double> feature_weights;
  /// DGPQ: eps1 and sigma2_tol as its theorem sets them for (pac-epsilon, pac-delta).
  bool theorem = false;
  double pac_epsilon = 1.0;
  double pac_delta = 0.05;

  /// Checks every field on its own and against the task it names (loading it).
  /// @throws InvalidArgument naming the first field that is wrong and how.
  void validate() const;
};

/// The kinds of value visit_fields passes: std::optional<T> for a field whose default depends on
/// other fields or the task (unset until resolved), std::vector<T> for a list.
template <class T>
inline constexpr bool is_optional_field = false;
template <class T>
inline constexpr bool is_optional_field<std::optional<T>> = true;
template <class T>
inline constexpr bool is_list_field = false;
template <class T>
inline constexpr bool is_list_field<std::vector<T>> = true;

/// Calls visitor(FieldInfo, member) for every field, in the order config.toml lists them.
template <class Config, class Visitor>
void visit_fields(Config& c, Visitor&& v) {
  using R = FieldRole;
  using S = FieldScope;
  v(FieldInfo{"task", "Built-in task name or .toml task file", R::result, S::common}, c.task);
  v(FieldInfo{"deadline", "Deadline T (default: the task's)", R::result, S::common}, c.deadline);
  v(FieldInfo{"reward", "ds, ds-pac, pbrs, episodic, distance, stl, native", R::result, S::common},
    c.reward);
  v(FieldInfo{"obs", "plain, time, rmdp, rmdp-compact", R::result, S::common}, c.obs);
  v(FieldInfo{"agent", "sac (continuous actions) or dgpq (discrete actions)", R::result,
              S::common},
    c.agent);
  v(FieldInfo{"seed", "Random seed (networks, exploration, batches)", R::result, S::common},
    c.seed);
  v(FieldInfo{"reach-reward", "R_reach", R::result, S::common}, c.reach_reward);
  v(FieldInfo{"fail-reward", "R_fail (ds-pac)", R::result, S::common}, c.fail_reward);
  v(FieldInfo{"unsafe-weight", "w_u (distance)", R::result, S::common}, c.unsafe_weight);
  v(FieldInfo{"unsafe-margin", "m (distance)", R::result, S::common}, c.unsafe_margin);
  v(FieldInfo{"stl-variant",
              "stl: prefix, predicate, prefix-normalized, predicate-normalized (default prefix)",
              R::result, S::common},
    c.stl_variant);
  v(FieldInfo{"termination-penalty",
              "distance, stl, native: an early end pays the reward's floor for every step left "
              "(default on)",
              R::result, S::common},
    c.termination_penalty);
  v(FieldInfo{"gamma", "Discount (default: 1 for ds/ds-pac with time in the observation, else 0.99)",
              R::result, S::common},
    c.gamma);
  v(FieldInfo{"steps", "sac: environment steps in total (a resume continues up to it)", R::budget,
              S::sac},
    c.steps);
  v(FieldInfo{"episodes", "dgpq: training episodes (default: steps / deadline)", R::budget,
              S::dgpq},
    c.episodes);
  v(FieldInfo{"eval-every",
              "Progress rows (evaluations) every this many steps (sac; default 5000) or episodes "
              "(dgpq; default 2)",
              R::result, S::common},
    c.eval_every);
  v(FieldInfo{"eval-points", "Initial states of each evaluation", R::result, S::common},
    c.eval_points);
  v(FieldInfo{"eval-seed", "Seed of the evaluation's initial states", R::result, S::common},
    c.eval_seed);
  v(FieldInfo{"checkpoint-every",
              "Checkpoint at the first evaluation this many steps (episodes) after the last; 0: at "
              "every evaluation; always at the end",
              R::operational, S::common},
    c.checkpoint_every);
  v(FieldInfo{"threads", "Threads per SAC update (1 or 2; results do not depend on it)",
              R::operational, S::sac},
    c.threads);
  v(FieldInfo{"hidden", "Hidden layer sizes of actor and critics, e.g. 64,64", R::result,
              S::sac},
    c.hidden);
  v(FieldInfo{"batch", "Batch size", R::result, S::sac}, c.batch);
  v(FieldInfo{"buffer-size", "Replay buffer capacity", R::result, S::sac}, c.buffer_size);
  v(FieldInfo{"learning-starts", "Uniform random actions for this many steps", R::result, S::sac},
    c.learning_starts);
  v(FieldInfo{"lr", "Adam learning rate (actor, critics, entropy coefficient)", R::result, S::sac},
    c.lr);
  v(FieldInfo{"tau", "Polyak coefficient of the target critics", R::result, S::sac}, c.tau);
  v(FieldInfo{"train-freq", "Environment steps between updates", R::result, S::sac},
    c.train_freq);
  v(FieldInfo{"gradient-steps", "Updates each time", R::result, S::sac}, c.gradient_steps);
  v(FieldInfo{"ent-coef", "Initial entropy coefficient", R::result, S::sac}, c.ent_coef);
  v(FieldInfo{"fixed-ent-coef", "Keep the entropy coefficient at --ent-coef", R::result, S::sac},
    c.fixed_ent_coef);
  v(FieldInfo{"target-entropy",
              "Target entropy (default: -dim(A); guided by witnesses: -dim(A) minus the share of "
              "witnesses that reach in the last fifth of the deadline)",
              R::result, S::sac},
    c.target_entropy);
  v(FieldInfo{"guide",
              "auto (witnesses for SAC, unguided where none is found; none for DGPQ), none (the "
              "paper's method) or witnesses: taught by dsrl optimal's witnesses "
              "(docs/TRAINING.md)",
              R::result, S::sac},
    c.guide);
  v(FieldInfo{"guide-points", "witnesses: initial states the witnesses are searched on",
              R::result, S::guided},
    c.guide_points);
  v(FieldInfo{"guide-starts", "witnesses: optimisation starts per searched state", R::result,
              S::guided},
    c.guide_starts);
  v(FieldInfo{"guide-iterations", "witnesses: gradient iterations per optimisation start",
              R::result, S::guided},
    c.guide_iterations);
  v(FieldInfo{"demo-share", "witnesses: share of every batch from the demonstrations", R::result,
              S::guided},
    c.demo_share);
  v(FieldInfo{"bc-weight",
              "witnesses: weight of the critic-filtered behaviour-cloning term (0: none)",
              R::result, S::guided},
    c.bc_weight);
  v(FieldInfo{"curriculum-share",
              "witnesses: share of episodes started at a step of a witness before its first "
              "reach, until the policy succeeds from them (0: none)",
              R::result, S::guided},
    c.curriculum_share);
  v(FieldInfo{"corrections",
              "witnesses: search a continuation from a state of every failed episode (again "
              "halfway back if none) and learn from it",
              R::result, S::guided},
    c.corrections);
  v(FieldInfo{"epsilon1", "DGPQ eps1: a delayed update needs a drop of more than 2 eps1",
              R::result, S::dgpq},
    c.epsilon1);
  v(FieldInfo{"lipschitz", "DGPQ L_Q of the optimistic envelope", R::result, S::dgpq},
    c.lipschitz);
  v(FieldInfo{"sigma2-tol", "DGPQ sigma^2_tol", R::result, S::dgpq}, c.sigma2_tol);
  v(FieldInfo{"bandwidth", "DGPQ GP length scale", R::result, S::dgpq}, c.bandwidth);
  v(FieldInfo{"gp-signal-variance", "DGPQ GP signal variance", R::result, S::dgpq},
    c.gp_signal_variance);
  v(FieldInfo{"noise", "DGPQ GP noise variance", R::result, S::dgpq}, c.noise);
  v(FieldInfo{"gp-budget", "DGPQ GP basis-vector budget", R::result, S::dgpq}, c.gp_budget);
  v(FieldInfo{"envelope-capacity", "DGPQ points per action's envelope", R::result, S::dgpq},
    c.envelope_capacity);
  v(FieldInfo{"relative-to-balance", "DGPQ learns U = Q + balance (exact for ds and ds-pac)",
              R::result, S::dgpq},
    c.relative_to_balance);
  v(FieldInfo{"feature-weights",
              "DGPQ weights of the observation entries (missing: 1; none given: derived from the "
              "task, docs/DGPQ.md)",
              R::result, S::dgpq},
    c.feature_weights);
  v(FieldInfo{"theorem",
              "DGPQ: set epsilon1 and sigma2-tol as DGPQ's PAC theorem does for pac-epsilon and "
              "pac-delta (docs/DGPQ.md)",
              R::result, S::dgpq},
    c.theorem);
  v(FieldInfo{"pac-epsilon", "DGPQ: epsilon of the PAC statement (theorem, assumption checks)",
              R::result, S::dgpq},
    c.pac_epsilon);
  v(FieldInfo{"pac-delta", "DGPQ: delta of the PAC statement (theorem, assumption checks)",
              R::result, S::dgpq},
    c.pac_delta);
}

/// The names of every field, in order.
std::vector<std::string> field_names();

/// The values RunConfig::guide takes: auto, witnesses, none.
inline constexpr std::string_view kGuideNames[] = {"auto", "witnesses", "none"};

/// Whether a field of this scope belongs to `config` (its agent; guided fields: its guide).
bool field_applies(FieldScope scope, const RunConfig& config);

/// config with every default that depends on other fields made explicit (see the file comment);
/// `task` is the task the config names. @throws InvalidArgument as validate().
RunConfig resolved(const RunConfig& config, const task::Task& task);
/// The first field that resolved() fills and `config` lacks (its TOML name), or "" if none: the
/// deadline, gamma, eval-every and its agent's task_defaults (run/agents.h).
std::string unresolved_field(const RunConfig& config);

/// The TOML text of every field (unset optionals are left out), with a comment line on top.
std::string to_toml(const RunConfig& config, std::string_view comment = "");

/// Reads TOML text. Keys not given keep their value in `base`.
/// @throws ParseError on TOML syntax errors; InvalidArgument naming `source` and the key for an
/// unknown key or a value of the wrong type.
RunConfig from_toml(std::string_view text, std::string_view source, const RunConfig& base = {});
/// Reads a TOML file. @throws Error if it cannot be read; as from_toml otherwise.
RunConfig read_config_file(const std::string& path, const RunConfig& base = {});

/// Sets one field from TOML text of its value ("64", "[64, 64]", "\"ds\"", "true").
/// @throws InvalidArgument naming the field if it is unknown or the value has the wrong type.
void set_field(RunConfig& config, std::string_view name, std::string_view toml_value);

/// A stable hash (16 hex digits) of the result and budget fields' TOML text: the run's identity.
std::string identity_hash(const RunConfig& config);
/// The same of the result fields only: what a policy was trained by, whatever its budget.
std::string result_hash(const RunConfig& config);
/// The result fields whose values differ between a and b (for "this checkpoint belongs to
/// another run" messages), as "name: a vs b".
std::vector<std::string> result_differences(const RunConfig& a, const RunConfig& b);

/// What the run trains on, built from a (resolved) config and its task.
env::EnvConfig env_config(const RunConfig& config);
/// The SAC settings of a config, but for the target entropy's default (which needs the task):
/// sac_config() fills it.
agent::SacConfig sac_settings(const RunConfig& config);
agent::SacConfig sac_config(const RunConfig& config, const task::Task& task);
/// SAC's target entropy where the config gives none: SB3's -dim(A) for an unguided run; none for a
/// run guided by witnesses, whose learner derives it from the witnesses it is given
/// (agent::guided_target_entropy: down to one nat lower where they barely make the deadline).
std::optional<double> default_target_entropy(const RunConfig& config, const task::Task& task);
agent::DgpqConfig dgpq_config(const RunConfig& config);

}  // namespace dsrl::run
