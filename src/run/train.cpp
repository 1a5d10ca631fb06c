#include "dsrl/run/train.h"

#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>

#include "dsrl/core/error.h"
#include "dsrl/core/output_directory.h"
#include "dsrl/eval/evaluate.h"
#include "dsrl/run/agents.h"
#include "dsrl/run/guide.h"
#include "dsrl/run/progress.h"
#include "dsrl/task/registry.h"

namespace dsrl::run {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// What the trainer keeps across a resume besides the learner.
struct RunState {
  double wall_s = 0, eval_s = 0, checkpoint_s = 0;
  double last_row_wall = 0;
  std::int64_t last_row_step = 0;
  std::int64_t last_checkpoint = 0;  ///< progress at the last checkpoint
  std::int64_t rows = 0;
  double peak_ds_rate = 0, final_ds_rate = std::numeric_limits<double>::quiet_NaN();
  double final_eval_return = std::numeric_limits<double>::quiet_NaN();
  std::int64_t peak_at = 0;

  void save(ArchiveWriter& out) const {
    for (double v : {wall_s, eval_s, checkpoint_s, last_row_wall, peak_ds_rate, final_ds_rate,
                     final_eval_return})
      out.put(v);
    for (std::int64_t v : {last_row_step, last_checkpoint, rows, peak_at}) out.put(v);
  }
  void load(ArchiveReader& in) {
    for (double* v : {&wall_s, &eval_s, &checkpoint_s, &last_row_wall, &peak_ds_rate,
                      &final_ds_rate, &final_eval_return})
      *v = in.get<double>("run state");
    for (std::int64_t* v : {&last_row_step, &last_checkpoint, &rows, &peak_at})
      *v = in.get<std::int64_t>("run state");
    in.expect_done();
  }
};

std::string value_text(double v) { return std::isnan(v) ? "nan" : fmt::format("{:.3f}", v); }

// The run's own callback: progress rows, evaluations, checkpoints, the progress line.
class RunKeeper final : public agent::Callback {
 public:
  RunKeeper(const RunConfig& config, const RunDirectory& dir, const env::Env& env,
            std::int64_t until, RunState& state, ProgressWriter& log, agent::Callback* user,
            bool show_line)
      : config_(config),
        dir_(dir),
        eval_env_(env.definition()),
        states_(eval::evaluation_states(env.task(), config.eval_points, config.eval_seed)),
        until_(until),
        state_(state),
        log_(log),
        user_(user),
        show_line_(show_line),
        start_(Clock::now()),
        wall_before_(state.wall_s) {}

  double wall_now() const { return wall_before_ + seconds_since(start_); }
  std::int64_t checkpoints() const { return checkpoints_; }
  const std::vector<agent::Metric>& last_metrics() const { return last_metrics_; }
  bool stopped() const { return stopped_; }

  void on_training_start(agent::Learner& learner) override {
    last_progress_ = learner.progress();
    if (user_ != nullptr) user_->on_training_start(learner);
  }

  bool on_step(agent::Learner& learner) override {
    const std::int64_t p = learner.progress();
    if (p != last_progress_ && (p % *config_.eval_every == 0 || p == until_)) row(learner, p);
    last_progress_ = p;
    if (show_line_ && (Clock::now() - last_line_ > std::chrono::milliseconds(250) || p == until_))
      progress_line(learner, p);
    if (user_ != nullptr && !user_->on_step(learner)) {
      stopped_ = true;
      return false;
    }
    return true;
  }

  void on_training_end(agent::Learner& learner) override {
    if (show_line_) std::fputc('\n', stderr);
    state_.wall_s = wall_now();
    if (user_ != nullptr) user_->on_training_end(learner);
  }

 private:
  void row(agent::Learner& learner, std::int64_t p) {
    const auto t_eval = Clock::now();
    eval::EvaluationConfig ec;
    ec.points = config_.eval_points;
    const eval::EvaluationResult e =
        eval::evaluate_states(eval_env_, learner.policy(), states_, ec);
    state_.eval_s += seconds_since(t_eval);
    const double now = wall_now();
    const std::int64_t steps = learner.counters().steps;
    const double rate =
        static_cast<double>(steps - state_.last_row_step) / std::max(now - state_.last_row_wall, 1e-9);
    std::vector<double> values = {static_cast<double>(steps),
                                  now,
                                  rate,
                                  static_cast<double>(learner.counters().episodes),
                                  e.ds_rate,
                                  e.mean_return,
                                  e.mean_return_to_reach};
    last_metrics_ = learner.take_metrics();
    for (const agent::Metric& m : last_metrics_) values.push_back(m.second);
    log_.append(values);
    state_.last_row_wall = now;
    state_.last_row_step = steps;
    if (state_.rows == 0 || e.ds_rate > state_.peak_ds_rate) {
      state_.peak_ds_rate = e.ds_rate;
      state_.peak_at = p;
    }
    ++state_.rows;
    state_.final_ds_rate = e.ds_rate;
    state_.final_eval_return = e.mean_return;
    const bool due = config_.checkpoint_every == 0 || p == until_ ||
                     p - state_.last_checkpoint >= config_.checkpoint_every;
    if (!due) return;
    const auto t_ckpt = Clock::now();
    state_.last_checkpoint = p;
    state_.wall_s = wall_now();
    ArchiveWriter run_state;
    state_.save(run_state);
    dir_.write_checkpoint(config_, run_state, learner);
    dir_.write_policy(config_, learner);
    ++checkpoints_;
    state_.checkpoint_s += seconds_since(t_ckpt);
  }

  void progress_line(const agent::Learner& learner, std::int64_t p) {
    last_line_ = Clock::now();
    const double now = std::max(wall_now(), 1e-9);
    const double rate = static_cast<double>(p) / now;
    std::fprintf(stderr, "\rtrain: %s %lld/%lld  %.0f %ss/s  ETA %.0fs  ds_rate %s   ",
                 agent::to_string(learner.unit()), static_cast<long long>(p),
                 static_cast<long long>(until_), rate, agent::to_string(learner.unit()),
                 static_cast<double>(until_ - p) / std::max(rate, 1e-9),
                 value_text(state_.final_ds_rate).c_str());
  }

  const RunConfig& config_;
  const RunDirectory& dir_;
  env::Env eval_env_;
  std::vector<Vector> states_;
  std::int64_t until_;
  RunState& state_;
  ProgressWriter& log_;
  agent::Callback* user_;
  bool show_line_;
  Clock::time_point start_, last_line_{};
  double wall_before_;
  std::int64_t last_progress_ = -1;
  std::int64_t checkpoints_ = 0;
  bool stopped_ = false;
  std::vector<agent::Metric> last_metrics_;
};

}  // namespace

std::unique_ptr<agent::Learner> make_learner(const RunConfig& config, const env::Env& env,
                                             std::vector<agent::Demonstration> demonstrations) {
  const AgentDescriptor& descriptor = agent_descriptor(config.agent);
  auto actions = [](bool discrete) {
    return discrete ? "a discrete action set" : "continuous actions";
  };
  require(descriptor.discrete_actions == env.discrete_actions(),
          "train: --agent {} needs a task with {}; '{}' has {} (use --agent {})", descriptor.name,
          actions(descriptor.discrete_actions), env.task().name(), actions(env.discrete_actions()),
          agent_for_actions(env.discrete_actions()).name);
  return descriptor.make(config, env, std::move(demonstrations));
}

TrainSummary train(const RunConfig& given, const RunDirectory& dir, const TrainOptions& options) {
  given.validate();
  require(!(options.resume && options.overwrite),
          "train: --resume continues the run in {}, --overwrite replaces it: give one", dir.path());
  const RunTask run_task =
      options.resume ? dir.read_task(given) : RunTask{task::load_task(given.task), {}};
  // A resumed run goes on as it started: guided, or unguided because no witness was found.
  RunConfig chosen = given;
  if (options.resume && given.guide == "auto" && dir.has_config())
    chosen.guide = dir.read_config().guide;
  RunConfig config = resolved(chosen, run_task.task);
  const env::Env env(run_task.task, env_config(config));
  // A fresh guided run searches its witnesses first (in its wall time); a resumed one has them in
  // its checkpoint.
  DemonstrationSearch search;
  std::vector<std::string> notes;
  if (config.guide == "witnesses" && !options.resume) {
    search = search_demonstrations(config, env.task());
    if (search.demonstrations.empty()) {
      const std::string none = no_witness_text(config, env.task(), search.points);
      require(given.guide == "auto",
              "train: --guide witnesses: {}; raise --guide-points, --guide-starts or "
              "--guide-iterations, or train with --guide none",
              none);
      chosen.guide = "none";
      config = resolved(chosen, run_task.task);
      notes.push_back(fmt::format("--guide auto: {}, so this run is not guided (as with --guide "
                                  "none, the paper's method); --guide-points, --guide-starts or "
                                  "--guide-iterations search further",
                                  none));
    }
  }
  const int witnesses = static_cast<int>(search.demonstrations.size());
  std::unique_ptr<agent::Learner> learner =
      make_learner(config, env, std::move(search.demonstrations));
  const AgentDescriptor& descriptor = agent_descriptor(config.agent);
  const std::int64_t until = descriptor.budget(config);
  // Taken once the configuration is known to fit, so that a bad one leaves no directory behind.
  OutputDirectory out = OutputDirectory::open(
      dir.path(),
      options.resume      ? EarlierOutput::keep
      : options.overwrite ? EarlierOutput::replace
                          : EarlierOutput::refuse,
      [](const std::string& path) { return RunDirectory(path).holds_run(); }, "train",
      fmt::format("train: {} holds a run already: --resume continues it, --overwrite replaces it "
                  "(or give another --out)",
                  dir.path()));

  std::vector<std::string> columns = common_progress_columns();
  for (const std::string& name : learner->metric_names()) columns.push_back(name);
  RunState state;
  std::optional<ProgressWriter> log;
  if (options.resume) {
    const std::string bytes = dir.read_checkpoint(config, *learner);
    ArchiveReader state_reader(bytes, dir.checkpoint_path());
    state.load(state_reader);
    require(learner->progress() <= until,
            "train: the run has done {} {}s already, more than the {} asked for",
            learner->progress(), agent::to_string(learner->unit()), until);
    log.emplace(ProgressWriter::resume(dir.progress_path(), columns, learner->counters().steps));
    dir.write_config(config);
  } else {
    const RunDirectory first(out.target());
    first.write_task(run_task.task);
    ProgressWriter::create(first.progress_path(), columns);
    first.write_config(config);
    out.commit();
    log.emplace(ProgressWriter::resume(dir.progress_path(), columns, 0));
    state.wall_s = search.seconds;
  }

  const bool show = options.progress_line == 1 || (options.progress_line == -1 && isatty(2) != 0);
  RunKeeper keeper(config, dir, env, until, state, *log, options.callback, show);
  learner->learn(until, &keeper);

  TrainSummary s;
  s.algorithm = learner->algorithm();
  s.unit = agent::to_string(learner->unit());
  s.steps = learner->counters().steps;
  s.episodes = learner->counters().episodes;
  s.wall_s = state.wall_s;
  s.eval_s = state.eval_s;
  s.checkpoint_s = state.checkpoint_s;
  s.checkpoints = keeper.checkpoints();
  s.steps_per_s = static_cast<double>(s.steps) / std::max(s.wall_s, 1e-9);
  s.train_steps_per_s =
      static_cast<double>(s.steps) / std::max(s.wall_s - s.eval_s - s.checkpoint_s, 1e-9);
  s.final_ds_rate = state.final_ds_rate;
  s.final_eval_return = state.final_eval_return;
  s.peak_ds_rate = state.peak_ds_rate;
  s.peak_at = state.peak_at;
  s.stopped = keeper.stopped();
  s.metrics = keeper.last_metrics();
  s.guide_points = search.points;
  s.guide_s = search.seconds;
  s.guide_witnesses = witnesses;
  AgentReport report = descriptor.report(config, env, s.metrics);
  s.notes = std::move(notes);
  s.notes.insert(s.notes.end(), report.notes.begin(), report.notes.end());
  s.assumptions = std::move(report.assumptions);
  return s;
}

nlohmann::json to_json(const TrainSummary& s) {
  nlohmann::json j = {{"agent", s.algorithm},
                      {"unit", s.unit},
                      {"steps", s.steps},
                      {"episodes", s.episodes},
                      {"wall_s", s.wall_s},
                      {"eval_s", s.eval_s},
                      {"checkpoint_s", s.checkpoint_s},
                      {"checkpoints", s.checkpoints},
                      {"steps_per_s", s.steps_per_s},
                      {"train_steps_per_s", s.train_steps_per_s},
                      {"final_ds_rate", s.final_ds_rate},
                      {"final_eval_return", s.final_eval_return},
                      {"peak_ds_rate", s.peak_ds_rate},
                      {"peak_at", s.peak_at},
                      {"guide_points", s.guide_points},
                      {"guide_s", s.guide_s},
                      {"guide_witnesses", s.guide_witnesses}};
  for (const auto& [name, value] : s.metrics) j[name] = value;
  if (!s.assumptions.empty()) j["assumptions"] = s.assumptions;
  if (!s.notes.empty()) j["notes"] = s.notes;
  return j;
}

}  // namespace dsrl::run
