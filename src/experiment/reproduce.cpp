#include "dsrl/experiment/reproduce.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <functional>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "dsrl/agent/sac_train.h"
#include "dsrl/core/error.h"
#include "dsrl/env/env.h"
#include "dsrl/eval/run.h"
#include "dsrl/experiment/plot.h"
#include "dsrl/task/registry.h"

namespace dsrl::experiment {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// The paper's Tables I and II, in percent: [kind][deadline][reward].
std::optional<double> paper_number(int table, const std::string& kind, int deadline,
                                   const std::string& reward) {
  static const std::map<std::string, std::map<int, std::map<std::string, double>>> table1 = {
      {"A",
       {{15, {{"ds", 86.5}, {"stl", 76.1}, {"distance", 5.9}}},
        {20, {{"ds", 96.7}, {"stl", 94.8}, {"distance", 9.4}}},
        {30, {{"ds", 100.0}, {"stl", 99.9}, {"distance", 16.0}}}}}};
  static const std::map<std::string, std::map<int, std::map<std::string, double>>> table2 = {
      {"R",
       {{15, {{"ds", 63.6}, {"stl", 51.5}, {"distance", 8.8}}},
        {20, {{"ds", 81.6}, {"stl", 76.1}, {"distance", 7.8}}},
        {30, {{"ds", 96.9}, {"stl", 95.2}, {"distance", 10.2}}}}},
      {"A",
       {{15, {{"ds", 62.7}, {"stl", 54.0}, {"distance", 7.0}}},
        {20, {{"ds", 81.0}, {"stl", 70.4}, {"distance", 7.9}}},
        {30, {{"ds", 97.2}, {"stl", 93.8}, {"distance", 9.0}}}}}};
  const auto& t = table == 1 ? table1 : table2;
  const auto k = t.find(kind);
  if (k == t.end()) return std::nullopt;
  const auto d = k->second.find(deadline);
  if (d == k->second.end()) return std::nullopt;
  const auto r = d->second.find(reward);
  if (r == d->second.end()) return std::nullopt;
  return r->second;
}

std::string run_name(const Cell& cell, std::uint64_t seed) {
  return fmt::format("{}-T{}-{}-{}-s{}", cell.task, cell.deadline, cell.reward, cell.observation,
                     seed);
}

std::int64_t steps_for(const ReproduceOptions& o, const Cell& cell) {
  if (o.steps) return *o.steps;
  return cell.task.starts_with("attitude") ? o.budget.attitude_steps : o.budget.dcmotor_steps;
}

std::string config_text(const std::string& dir, const Cell& cell, const agent::SacConfig& sac,
                        const agent::TrainOptions& train) {
  std::ostringstream out;
  std::string hidden;
  for (int h : sac.hidden) hidden += (hidden.empty() ? "" : ",") + std::to_string(h);
  out << "# written by dsrl reproduce; rerun with: dsrl train --config " << dir << "/config.toml\n"
      << fmt::format("task = \"{}\"\ndeadline = {}\nreward = \"{}\"\nobs = \"{}\"\n", cell.task,
                     cell.deadline, cell.reward, cell.observation)
      << fmt::format("steps = {}\nseed = {}\nout = \"{}\"\nhidden = \"{}\"\nbatch = {}\n",
                     train.steps, train.seed, dir, hidden, sac.batch_size)
      << fmt::format("buffer-size = {}\nlearning-starts = {}\nlr = {}\ngamma = {}\n",
                     sac.buffer_size, sac.learning_starts, sac.learning_rate, sac.gamma)
      << fmt::format("eval-every = {}\ncheckpoint-every = {}\neval-points = {}\neval-seed = {}\n",
                     train.eval_every, train.checkpoint_every, train.eval_points, train.eval_seed);
  return out.str();
}

// Wall seconds of training, from the last progress.csv row.
double training_seconds(const std::string& dir) {
  std::ifstream in(dir + "/progress.csv");
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  const auto comma = last.find(',');
  if (comma == std::string::npos) return 0.0;
  try {
    return std::stod(last.substr(comma + 1));
  } catch (const std::exception&) {
    return 0.0;
  }
}

// A run counts as finished only if it trained to `steps` with exactly the configuration asked for
// now; a run left by another budget is retrained rather than passed off as this one.
bool finished(const std::string& dir, std::int64_t steps, const std::string& config) {
  if (!std::filesystem::exists(dir + "/policy.dsrl")) return false;
  std::ifstream in(dir + "/config.toml");
  const std::string on_disk((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (on_disk != config) return false;
  try {
    return eval::describe_run(dir).step == steps;
  } catch (const Error&) {
    return false;
  }
}

RunRow train_and_evaluate(const ReproduceOptions& o, const Cell& cell, std::uint64_t seed) {
  RunRow row;
  row.cell = cell;
  row.seed = seed;
  row.dir = o.out + "/runs/" + run_name(cell, seed);
  const std::int64_t steps = steps_for(o, cell);
  env::EnvConfig config;
  config.reward = reward::parse_reward_kind(cell.reward);
  config.observation = env::parse_observation_kind(cell.observation);
  config.deadline = cell.deadline;
  const env::Env env(task::builtin_task(cell.task), config);
  agent::SacConfig sac;
  sac.hidden = o.budget.hidden;
  sac.batch_size = o.budget.batch;
  sac.learning_rate = o.budget.learning_rate;
  sac.buffer_size = std::min<std::int64_t>(steps, 1'000'000);
  sac.learning_starts = o.budget.learning_starts;
  sac.gamma = env.default_gamma();
  sac.threads = 1;
  agent::TrainOptions train;
  train.steps = steps;
  train.eval_every = std::min(o.budget.eval_every, steps);
  train.checkpoint_every = o.budget.checkpoint_every;
  train.eval_points = o.budget.curve_points;
  train.seed = seed;
  // The curve's states differ from the test states, so the table's number is not measured on
  // states the training run was watched on.
  train.eval_seed = o.eval_seed + 1;
  train.out_dir = row.dir;
  train.progress_line = 0;
  const std::string config_toml = config_text(row.dir, cell, sac, train);
  if (finished(row.dir, steps, config_toml)) {
    row.reused = true;
  } else {
    std::filesystem::remove_all(row.dir);
    std::filesystem::create_directories(row.dir);
    std::ofstream(row.dir + "/config.toml", std::ios::trunc) << config_toml;
    agent::train_sac(env, sac, train);
  }
  row.train_seconds = training_seconds(row.dir);
  eval::EvaluationConfig ec;
  ec.points = o.budget.eval_points;
  ec.seed = o.eval_seed;
  const eval::RunEvaluation e = eval::evaluate_run(row.dir, ec);
  {
    std::ofstream out(row.dir + "/eval.json", std::ios::trunc);
    out << eval::to_json(e.result, ec).dump(2) << '\n';
  }
  row.ds_rate = e.result.ds_rate;
  row.ci95 = e.result.ci;
  row.reach_rate = e.result.reach_rate;
  row.collision_rate = e.result.collision_rate;
  row.miss_rate = e.result.miss_rate;
  row.failure_rate = e.result.failure_rate;
  return row;
}

void check_options(const ReproduceOptions& o) {
  require(o.table == 1 || o.table == 2,
          fmt::format("reproduce: table must be 1 or 2 (got {})", o.table));
  require(!o.out.empty(), "reproduce: --out is required");
  require(o.seeds >= 1, fmt::format("reproduce: seeds must be >= 1 (got {})", o.seeds));
  require(o.jobs >= 1, fmt::format("reproduce: jobs must be >= 1 (got {})", o.jobs));
  require(!o.steps || *o.steps >= 1, "reproduce: steps must be >= 1");
  for (int d : o.deadlines)
    require(d == 15 || d == 20 || d == 30,
            fmt::format("reproduce: the tables' deadlines are 15, 20 and 30 (got {})", d));
  require(o.budget.eval_points >= 1 && o.budget.curve_points >= 1,
          "reproduce: the budget's evaluation points must be >= 1");
}

std::string percent(double rate) { return fmt::format("{:.1f}", 100.0 * rate); }

struct CellSummary {
  double mean = 0.0, min = 1.0, max = 0.0, ci_lo = 0.0, ci_hi = 0.0, seconds = 0.0;
  int count = 0;
};

std::map<std::string, CellSummary> summarise(const ReproduceResult& result) {
  std::map<std::string, CellSummary> out;
  for (const RunRow& r : result.rows) {
    CellSummary& s = out[fmt::format("{}|{}|{}", r.cell.kind, r.cell.deadline, r.cell.reward)];
    ++s.count;
    s.mean += r.ds_rate;
    s.min = std::min(s.min, r.ds_rate);
    s.max = std::max(s.max, r.ds_rate);
    s.ci_lo += r.ci95.lo;
    s.ci_hi += r.ci95.hi;
    s.seconds += r.train_seconds;
  }
  for (auto& [key, s] : out) {
    s.mean /= s.count;
    s.ci_lo /= s.count;
    s.ci_hi /= s.count;
    s.seconds /= s.count;
  }
  return out;
}

}  // namespace

Budget budget_by_name(std::string_view name) {
  Budget b;
  b.name = std::string(name);
  if (name == "tiny") {
    b.dcmotor_steps = 300;
    b.attitude_steps = 300;
    b.hidden = {16, 16};
    b.batch = 32;
    b.eval_every = 100;
    b.curve_points = 10;
    b.eval_points = 100;
    b.optimal_points_linear = 50;
    b.optimal_points_nonlinear = 10;
    b.optimal_budget.max_iterations = 30;
    b.optimal_budget.max_starts = 3;
  } else if (name == "quick") {
    // Tuned on the DC motor at T = 15, 20 (docs/RESULTS.md): batch 64 costs a quarter of batch 256
    // per update and, with lr 1e-3, learns as fast per step, so 150k steps fit Table I's 20 minutes
    // and 300k steps (a third of the paper's 1M) Table II's 60.
    b.dcmotor_steps = 150'000;
    b.attitude_steps = 300'000;
    b.hidden = {64, 64};
    b.batch = 64;
    b.learning_rate = 1e-3;
    b.checkpoint_every = 25'000;
    b.eval_every = 1000;
    b.curve_points = 100;
    b.eval_points = 1000;
    b.optimal_points_linear = 1000;
    b.optimal_points_nonlinear = 300;
  } else if (name == "paper") {
    // SB3's SAC defaults; 1M steps on the attitude tasks as in the paper. The paper does not give
    // the DC motor's budget; 200k steps is where its Fig. 4 curves have flattened at our input bound.
    b.dcmotor_steps = 200'000;
    b.attitude_steps = 1'000'000;
    b.hidden = {256, 256};
    b.eval_every = 5000;
    b.checkpoint_every = 50'000;
    b.curve_points = 1000;
    b.eval_points = 1000;
    b.optimal_points_linear = 1000;
    b.optimal_points_nonlinear = 1000;
  } else {
    throw InvalidArgument(fmt::format("unknown budget '{}' (valid: quick, paper, tiny)", name));
  }
  return b;
}

std::vector<Cell> table_cells(int table, const std::optional<std::string>& observation) {
  require(table == 1 || table == 2, fmt::format("table must be 1 or 2 (got {})", table));
  if (observation) env::parse_observation_kind(*observation);
  std::vector<std::pair<std::string, std::string>> tasks;
  if (table == 1) {
    tasks = {{"dcmotor", "A"}};
  } else {
    tasks = {{"attitude-reach", "R"}, {"attitude", "A"}};
  }
  std::vector<Cell> cells;
  for (const auto& [task, kind] : tasks) {
    for (int deadline : {15, 20, 30}) {
      for (const char* reward : {"ds", "stl", "distance"}) {
        Cell c;
        c.task = task;
        c.kind = kind;
        c.deadline = deadline;
        c.reward = reward;
        // As the paper ran them: the deadline-safe reward on the R-MDP, the baselines on the state.
        c.observation = observation.value_or(c.reward == "ds" ? "rmdp" : "plain");
        c.paper_percent = paper_number(table, kind, deadline, c.reward);
        cells.push_back(c);
      }
    }
  }
  return cells;
}

ReproduceResult reproduce_table(const ReproduceOptions& o) {
  check_options(o);
  const auto start = Clock::now();
  std::vector<Cell> cells = table_cells(o.table, o.observation);
  if (!o.deadlines.empty()) {
    std::erase_if(cells, [&](const Cell& c) {
      return std::find(o.deadlines.begin(), o.deadlines.end(), c.deadline) == o.deadlines.end();
    });
  }
  std::filesystem::create_directories(o.out + "/runs");

  ReproduceResult result;
  // P* per (task, deadline), on the test states: optimal_bracket and evaluate draw the states the
  // same way from the same seed.
  for (const Cell& c : cells) {
    const bool known = std::any_of(result.optimal.begin(), result.optimal.end(), [&](const auto& r) {
      return r.task == c.task && r.deadline == c.deadline;
    });
    if (!known) result.optimal.push_back({c.task, c.kind, c.deadline, {}, 0.0});
  }
  result.rows.resize(cells.size() * o.seeds);

  std::vector<std::function<std::string()>> jobs;
  for (OptimalRow& row : result.optimal) {
    jobs.push_back([&o, &row]() {
      const auto t0 = Clock::now();
      const task::Task task = task::builtin_task(row.task);
      eval::OptimalConfig config;
      config.deadline = row.deadline;
      const bool linear = dynamic_cast<const plant::LinearPlant*>(&task.plant()) != nullptr;
      config.points = std::min(o.budget.eval_points, linear ? o.budget.optimal_points_linear
                                                            : o.budget.optimal_points_nonlinear);
      config.seed = o.eval_seed;
      config.budget = o.budget.optimal_budget;
      row.result = eval::optimal_bracket(task, config);
      row.result.per_point.clear();
      row.seconds = seconds_since(t0);
      return fmt::format("P* {} T={}: [{:.3f}, {:.3f}] ({:.0f} s)", row.task, row.deadline,
                         row.result.p_star_lo, row.result.p_star_hi, row.seconds);
    });
  }
  for (std::size_t c = 0; c < cells.size(); ++c) {
    for (int k = 0; k < o.seeds; ++k) {
      RunRow* slot = &result.rows[c * o.seeds + k];
      const Cell* cell = &cells[c];
      jobs.push_back([&o, slot, cell, k]() {
        *slot = train_and_evaluate(o, *cell, o.seed + static_cast<std::uint64_t>(k));
        return fmt::format("{} T={} {} seed {}: ds {:.3f}{} ({:.0f} s)", cell->task,
                           cell->deadline, cell->reward, slot->seed, slot->ds_rate,
                           slot->reused ? " (reused)" : "", slot->train_seconds);
      });
    }
  }

  std::atomic<std::size_t> next{0};
  std::atomic<int> done{0};
  std::exception_ptr failure;
  std::mutex mutex;
  auto worker = [&]() {
    for (std::size_t j = next++; j < jobs.size(); j = next++) {
      try {
        const std::string line = jobs[j]();
        const std::lock_guard<std::mutex> lock(mutex);
        ++done;
        if (o.progress)
          std::fprintf(stderr, "[%d/%zu %.0f s] %s\n", done.load(), jobs.size(),
                       seconds_since(start), line.c_str());
      } catch (...) {
        const std::lock_guard<std::mutex> lock(mutex);
        if (!failure) failure = std::current_exception();
        next = jobs.size();
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::min<int>(o.jobs, static_cast<int>(jobs.size())); ++t)
    pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);

  if (o.plot) {
    PlotOptions plot;
    plot.out_dir = o.out;
    plot.title_prefix = fmt::format("Table {} ({} budget): ", o.table == 1 ? "I" : "II",
                                    o.budget.name);
    result.figures = plot_runs({o.out}, plot);
  }
  result.wall_seconds = seconds_since(start);

  const std::string base = fmt::format("{}/table{}", o.out, o.table);
  {
    std::ofstream md(base + ".md", std::ios::trunc);
    md << table_markdown(o.table, o, result);
  }
  {
    std::ofstream csv(base + ".csv", std::ios::trunc);
    csv << "task,kind,deadline,reward,obs,seed,ds_rate,ci95_lo,ci95_hi,reach_rate,collision_rate,"
           "miss_rate,failure_rate,train_seconds,paper_percent\n";
    for (const RunRow& r : result.rows)
      csv << fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{:.1f},{}\n", r.cell.task,
                         r.cell.kind, r.cell.deadline, r.cell.reward, r.cell.observation, r.seed,
                         r.ds_rate, r.ci95.lo, r.ci95.hi, r.reach_rate, r.collision_rate,
                         r.miss_rate, r.failure_rate, r.train_seconds,
                         r.cell.paper_percent ? fmt::format("{}", *r.cell.paper_percent) : "");
  }
  {
    std::ofstream out(base + ".json", std::ios::trunc);
    out << to_json(result, o).dump(2) << '\n';
  }
  return result;
}

nlohmann::json to_json(const ReproduceResult& result, const ReproduceOptions& o) {
  nlohmann::json j;
  j["rows"] = nlohmann::json::array();
  for (const RunRow& r : result.rows)
    j["rows"].push_back({{"task", r.cell.task},
                         {"kind", r.cell.kind},
                         {"deadline", r.cell.deadline},
                         {"reward", r.cell.reward},
                         {"obs", r.cell.observation},
                         {"seed", r.seed},
                         {"ds_rate", r.ds_rate},
                         {"ci95", {r.ci95.lo, r.ci95.hi}},
                         {"reach_rate", r.reach_rate},
                         {"collision_rate", r.collision_rate},
                         {"miss_rate", r.miss_rate},
                         {"failure_rate", r.failure_rate},
                         {"train_seconds", r.train_seconds},
                         {"paper", r.cell.paper_percent
                                       ? nlohmann::json(*r.cell.paper_percent / 100.0)
                                       : nlohmann::json(nullptr)},
                         {"dir", r.dir}});
  j["optimal"] = nlohmann::json::array();
  for (const OptimalRow& r : result.optimal)
    j["optimal"].push_back({{"task", r.task},
                            {"kind", r.kind},
                            {"deadline", r.deadline},
                            {"p_star_lo", r.result.p_star_lo},
                            {"p_star_hi", r.result.p_star_hi},
                            {"points", r.result.points},
                            {"ci95", {r.result.ci95.lo, r.result.ci95.hi}},
                            {"seconds", r.seconds}});
  j["budget"] = o.budget.name;
  j["seeds"] = o.seeds;
  j["jobs"] = o.jobs;
  j["wall_seconds"] = result.wall_seconds;
  j["figures"] = result.figures;
  return j;
}

std::string table_markdown(int table, const ReproduceOptions& o, const ReproduceResult& result) {
  const auto cells = summarise(result);
  std::ostringstream md;
  const bool t1 = table == 1;
  md << fmt::format("## Table {}: deadline-safe rate (%), {}\n\n", t1 ? "I" : "II",
                    t1 ? "DC motor position, reach-avoid" : "attitude control, reach (R) and reach-avoid (A)");
  md << fmt::format(
      "Budget `{}`: {} steps per run, hidden {}, batch {}, lr {}; {} seed(s) per cell; each run "
      "evaluated on the same {} test states (seed {}); CI95 is Wilson's. P* is bracketed on the "
      "first states of that same set.\n\n",
      o.budget.name,
      o.steps ? std::to_string(*o.steps)
              : std::to_string(t1 ? o.budget.dcmotor_steps : o.budget.attitude_steps),
      fmt::join(o.budget.hidden, "-"), o.budget.batch, o.budget.learning_rate, o.seeds,
      o.budget.eval_points,
      o.eval_seed);
  // The paper's layout: one row per kind, ours and the paper's, T x reward columns.
  md << "| | T=15 DS | STL | DIS | T=20 DS | STL | DIS | T=30 DS | STL | DIS |\n";
  md << "|---|---|---|---|---|---|---|---|---|---|\n";
  const std::vector<std::string> kinds = t1 ? std::vector<std::string>{"A"}
                                            : std::vector<std::string>{"R", "A"};
  for (const std::string& kind : kinds) {
    std::string ours = fmt::format("| {} ours (mean) |", kind);
    std::string paper = fmt::format("| {} paper |", kind);
    std::string star = fmt::format("| {} P* bracket |", kind);
    for (int deadline : {15, 20, 30}) {
      for (const char* reward : {"ds", "stl", "distance"}) {
        const auto it = cells.find(fmt::format("{}|{}|{}", kind, deadline, reward));
        ours += it == cells.end() ? " – |" : fmt::format(" {} |", percent(it->second.mean));
        const auto p = paper_number(table, kind, deadline, reward);
        paper += p ? fmt::format(" {:.1f} |", *p) : " – |";
      }
      for (const OptimalRow& r : result.optimal)
        if (r.kind == kind && r.deadline == deadline)
          star += fmt::format(" [{}, {}] | | |", percent(r.result.p_star_lo),
                              percent(r.result.p_star_hi));
    }
    md << ours << '\n' << paper << '\n' << star << '\n';
  }
  md << "\n| kind | T | reward | obs | mean | min–max over seeds | CI95 (mean of ends) | paper | "
        "P* bracket | train s/run |\n|---|---|---|---|---|---|---|---|---|---|\n";
  for (const std::string& kind : kinds) {
    for (int deadline : {15, 20, 30}) {
      std::string bracket = "–";
      for (const OptimalRow& r : result.optimal)
        if (r.kind == kind && r.deadline == deadline)
          bracket = fmt::format("[{}, {}] (N={})", percent(r.result.p_star_lo),
                                percent(r.result.p_star_hi), r.result.points);
      for (const char* reward : {"ds", "stl", "distance"}) {
        const auto it = cells.find(fmt::format("{}|{}|{}", kind, deadline, reward));
        if (it == cells.end()) continue;
        const CellSummary& s = it->second;
        std::string obs;
        for (const RunRow& r : result.rows)
          if (r.cell.kind == kind && r.cell.deadline == deadline && r.cell.reward == reward)
            obs = r.cell.observation;
        const auto p = paper_number(table, kind, deadline, reward);
        md << fmt::format("| {} | {} | {} | {} | {} | {}–{} | [{}, {}] | {} | {} | {:.0f} |\n",
                          kind, deadline, reward, obs, percent(s.mean), percent(s.min),
                          percent(s.max), percent(s.ci_lo), percent(s.ci_hi),
                          p ? fmt::format("{:.1f}", *p) : "–", bracket, s.seconds);
      }
    }
  }
  md << fmt::format("\nWall time of the whole table: {:.0f} s with {} job(s).\n",
                    result.wall_seconds, o.jobs);
  for (const OptimalRow& r : result.optimal)
    md << fmt::format("P* {} T={}: {:.0f} s. ", r.task, r.deadline, r.seconds);
  md << '\n';
  if (!result.figures.empty()) {
    md << '\n';
    for (const std::string& f : result.figures)
      md << fmt::format("![{}]({})\n", std::filesystem::path(f).filename().string(),
                        std::filesystem::path(f).filename().string());
  }
  return md.str();
}

}  // namespace dsrl::experiment
