// dsrl train: a learner (SAC or DGPQ) on a task, in a run directory. Every option is a field of the
// run configuration and a key of the TOML file given with --config; the command line wins over the
// file. `dsrl train --out DIR --resume [--steps N]` continues a run from its own config.toml;
// `--overwrite` replaces the run in DIR, which is refused otherwise.

#include <fmt/format.h>

#include <memory>

#include "command.h"
#include "dsrl/core/error.h"
#include "dsrl/experiment/paper/presets.h"
#include "dsrl/run/train.h"
#include "run_options.h"

namespace dsrl::cli {
namespace {

struct TrainFlags {
  std::string out, config, preset;
  bool resume = false, overwrite = false, json = false;
};

nlohmann::json summary_json(const run::TrainSummary& s, const std::string& out) {
  nlohmann::json j = run::to_json(s);
  j["out"] = out;
  return j;
}

void run_train(const TrainFlags& flags, const RunConfigOptions& options) {
  require(!flags.out.empty(), "train: --out is required");
  const run::RunDirectory dir(flags.out);
  run::RunConfig base;
  if (!flags.config.empty()) {
    base = run::read_config_file(flags.config);
  } else if (flags.resume && dir.has_config()) {
    base = dir.read_config();
  }
  if (!flags.preset.empty()) {
    // The preset's settings depend on the task, which may come from the command line.
    base.task = options.apply(base).task;
    experiment::apply_preset(flags.preset, base);
  }
  const run::RunConfig config = options.apply(base);
  run::TrainOptions train;
  train.resume = flags.resume;
  train.overwrite = flags.overwrite;
  train.progress_line = flags.json ? 0 : -1;
  const run::TrainSummary s = run::train(config, dir, train);
  for (const std::string& note : s.notes) fmt::print(stderr, "dsrl: note: {}\n", note);
  if (flags.json) {
    print_json(summary_json(s, flags.out));
    return;
  }
  fmt::print("trained {} steps ({} episodes) in {:.2f} s ({:.0f} steps/s; {:.0f} without evaluation "
             "and checkpoints): ds_rate {:.3f} (peak {:.3f} at {} {}), eval return {:.3f}; run in "
             "{}\n",
             s.steps, s.episodes, s.wall_s, s.steps_per_s, s.train_steps_per_s, s.final_ds_rate,
             s.peak_ds_rate, s.peak_at, s.unit, s.final_eval_return, flags.out);
  if (s.guide_points > 0)
    fmt::print("of the wall time, {:.2f} s searched the witnesses on {} states\n", s.guide_s,
               s.guide_points);
  if (!s.assumptions.empty()) fmt::print("DGPQ's guarantee, assumption by assumption:\n");
  for (const std::string& line : s.assumptions) fmt::print("  {}\n", line);
}

void add_train(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "train", "Train a controller (SAC or DGPQ) in a run directory (docs/TRAINING.md)");
  auto flags = std::make_shared<TrainFlags>();
  auto options = std::make_shared<RunConfigOptions>(cmd);
  cmd->add_option("--out", flags->out, "Run directory (config.toml, progress.csv, policy.dsrl, ...)");
  cmd->add_option("--config", flags->config, "TOML file whose keys are these option names");
  cmd->add_option("--preset", flags->preset,
                  "Training budget: quick (64-64, batch 64, lr 1e-3; 150k steps, 300k on attitude) "
                  "or paper (SB3's defaults; 200k steps on dcmotor, 1M on attitude); options given "
                  "beside it win");
  cmd->add_flag("--resume", flags->resume, "Continue the run in --out from its checkpoint");
  cmd->add_flag("--overwrite", flags->overwrite,
                "Replace the run in --out (swapped in as a whole at the first step)");
  cmd->add_flag("--json", flags->json, "Print one JSON object at the end (and no progress line)");
  cmd->callback([flags, options] { run_train(*flags, *options); });
}

}  // namespace
}  // namespace dsrl::cli

DSRL_REGISTER_COMMANDS(50, dsrl::cli::add_train)
