#include "dsrl/experiment/paper/pac.h"

#include <fmt/format.h>

#include <chrono>
#include <filesystem>

#include "dsrl/core/archive.h"
#include "dsrl/core/error.h"
#include "dsrl/core/output_directory.h"
#include "dsrl/eval/evaluate.h"
#include "dsrl/experiment/plot/plot.h"
#include "dsrl/run/directory.h"
#include "dsrl/run/progress.h"
#include "dsrl/task/registry.h"

namespace dsrl::experiment {

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

nlohmann::json witnesses_json(const eval::DiscreteWitnessResult& w) {
  nlohmann::json points = nlohmann::json::array();
  for (const auto& p : w.results) {
    nlohmann::json j = {{"initial_state", std::vector<double>(p.initial_state.data(),
                                                              p.initial_state.data() +
                                                                  p.initial_state.size())},
                        {"status", eval::to_string(p.status)},
                        {"expansions", p.expansions}};
    if (p.reach_step) j["reach_step"] = *p.reach_step;
    if (!p.actions.empty()) j["actions"] = p.actions;
    points.push_back(std::move(j));
  }
  return {{"task", w.task},
          {"deadline", w.deadline},
          {"witnesses", w.witnesses},
          {"certified_unreachable", w.certified_unreachable},
          {"p_star_lo", w.p_star_lo},
          {"p_star_hi", w.p_star_hi},
          {"points", points}};
}

}  // namespace

PacResult reproduce_pac(const PacOptions& o) {
  require(!o.out.empty(), "reproduce pac: --out is required");
  require(o.run.reward == "ds-pac",
          "reproduce pac: the reward must be ds-pac (Lemma V.2 needs every deadline-safe episode "
          "to return R_reach and every other one R_fail); got '{}'",
          o.run.reward);
  require(o.seeds >= 1, "reproduce pac: seeds must be >= 1 (got {})", o.seeds);
  const auto start = std::chrono::steady_clock::now();
  OutputDirectory out = OutputDirectory::open(
      o.out, o.overwrite ? EarlierOutput::replace : EarlierOutput::refuse,
      &OutputDirectory::holds_files, "reproduce pac",
      fmt::format("reproduce pac: {} holds an earlier reproduction; --overwrite replaces it (or "
                  "give another --out)",
                  o.out));
  out.commit();
  const task::Task task = task::load_task(o.run.task);
  run::RunConfig first = run::resolved(o.run, task);
  // The PAC statement's epsilon and delta are also what the theorem's settings and checks use.
  first.pac_epsilon = o.epsilon;
  first.pac_delta = o.delta;

  PacResult r;
  // The witnesses first: the criterion every seed is checked against.
  const std::vector<Vector> states =
      eval::evaluation_states(task, first.eval_points, first.eval_seed);
  eval::DiscreteWitnessConfig search = o.search;
  search.deadline = *first.deadline;
  const auto search_start = std::chrono::steady_clock::now();
  r.witnesses = eval::find_discrete_witnesses(task, states, search);
  r.witness_s = seconds_since(search_start);
  write_file_atomically(o.out + "/witnesses.json", witnesses_json(r.witnesses).dump(1) + "\n");

  reward::RewardParameters rewards;
  rewards.reach_reward = first.reach_reward;
  rewards.fail_reward = first.fail_reward;
  r.bound = agent::pac_bound(task, *first.deadline, rewards, o.epsilon, o.delta);
  const double threshold = r.witnesses.p_star_lo - r.bound.epsilon_ds;

  std::vector<std::string> run_dirs;
  for (int k = 0; k < o.seeds; ++k) {
    PacSeedResult s;
    s.seed = o.run.seed + static_cast<std::uint64_t>(k);
    s.run_dir = fmt::format("{}/seed-{}", o.out, s.seed);
    run::RunConfig config = first;
    config.seed = s.seed;
    run::TrainOptions train;
    train.progress_line = o.progress ? -1 : 0;
    s.train = run::train(config, run::RunDirectory(s.run_dir), train);
    s.bound_holds = s.train.peak_ds_rate >= threshold;
    const run::ProgressTable table =
        run::read_progress(run::RunDirectory(s.run_dir).progress_path());
    const auto episodes = table.column("episodes"), ds = table.column("ds_rate");
    for (std::size_t i = 0; i < ds.size(); ++i) {
      if (ds[i] >= threshold) {
        s.episodes_to_criterion = static_cast<std::int64_t>(episodes[i]);
        break;
      }
    }
    if (k == 0) r.assumptions = s.train.assumptions;
    if (o.progress)
      fmt::print(stderr, "seed {}: peak {:.2f} after {} episodes: {}\n", s.seed,
                 s.train.peak_ds_rate, s.train.peak_at,
                 s.bound_holds ? "meets the criterion" : "does not");
    r.holding += s.bound_holds ? 1 : 0;
    run_dirs.push_back(s.run_dir);
    r.runs.push_back(std::move(s));
  }
  if (o.plots)
    r.figures = plot_pac(o.out, run_dirs, r.witnesses.p_star_lo, r.bound.epsilon_ds, *first.episodes);
  r.wall_s = seconds_since(start);
  write_file_atomically(o.out + "/result.json", pac_details(r, o).dump(1) + "\n");
  return r;
}

namespace {

nlohmann::json runs_json(const PacResult& r, bool details) {
  nlohmann::json runs = nlohmann::json::array();
  for (const PacSeedResult& s : r.runs) {
    nlohmann::json j = {{"seed", s.seed},
                        {"peak_ds_rate", s.train.peak_ds_rate},
                        {"episodes_to_peak", s.train.peak_at},
                        {"episodes_to_criterion", nullptr},
                        {"bound_holds", s.bound_holds}};
    if (s.episodes_to_criterion) j["episodes_to_criterion"] = *s.episodes_to_criterion;
    if (details) {
      j["final_ds_rate"] = s.train.final_ds_rate;
      j["steps"] = s.train.steps;
      j["run"] = s.run_dir;
      j["train_s"] = s.train.wall_s;
      for (const auto& [name, value] : s.train.metrics) j[name] = value;
    }
    runs.push_back(std::move(j));
  }
  return runs;
}

}  // namespace

nlohmann::json pac_summary(const PacResult& r) {
  return {{"episodes", r.runs.empty() ? 0 : r.runs.front().train.episodes},
          {"seeds", r.runs.size()},
          {"holding", r.holding},
          {"p_star_lo", r.witnesses.p_star_lo},
          {"epsilon_ds", r.bound.epsilon_ds},
          {"delta", r.bound.delta},
          {"threshold", r.witnesses.p_star_lo - r.bound.epsilon_ds},
          {"runs", runs_json(r, false)}};
}

nlohmann::json pac_details(const PacResult& r, const PacOptions& o) {
  nlohmann::json j = pac_summary(r);
  j["runs"] = runs_json(r, true);
  j["epsilon"] = r.bound.epsilon;
  j["points"] = o.run.eval_points;
  j["witnesses"] = r.witnesses.witnesses;
  j["certified_unreachable"] = r.witnesses.certified_unreachable;
  j["p_star_hi"] = r.witnesses.p_star_hi;
  j["first_seed"] = o.run.seed;
  j["eval_seed"] = o.run.eval_seed;
  j["observation"] = o.run.obs;
  j["witness_s"] = r.witness_s;
  j["wall_s"] = r.wall_s;
  j["figures"] = r.figures;
  j["assumptions"] = r.assumptions;
  j["theorem"] = o.run.theorem;
  return j;
}

}  // namespace dsrl::experiment
