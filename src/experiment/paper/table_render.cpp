#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <sstream>

#include "dsrl/core/archive.h"
#include "dsrl/experiment/paper/reproduce.h"

// Tables I and II as Markdown, CSV and JSON.

namespace dsrl::experiment {

namespace {

std::string percent(double rate) { return fmt::format("{:.1f}", 100.0 * rate); }

struct CellSummary {
  eval::RateSpread rates;
  double seconds = 0.0;
};

std::map<std::string, CellSummary> summarise(const ReproduceResult& result) {
  std::map<std::string, CellSummary> out;
  for (const RunRow& r : result.rows) {
    CellSummary& s = out[fmt::format("{}|{}|{}", r.cell.kind, r.cell.deadline, r.cell.reward)];
    s.rates.add(r.rates);
    s.seconds += r.train_seconds;
  }
  for (auto& [key, s] : out) s.seconds /= s.rates.count;
  return out;
}

}  // namespace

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
                         {"train_seconds", r.train_seconds},
                         {"paper", r.cell.paper_percent
                                       ? nlohmann::json(*r.cell.paper_percent / 100.0)
                                       : nlohmann::json(nullptr)},
                         {"dir", r.dir}});
  for (std::size_t k = 0; k < result.rows.size(); ++k)
    eval::add_rates(result.rows[k].rates, j["rows"][k]);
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

namespace {

// The distinct values of a field over the rows, in the order they first appear.
template <class F>
auto distinct(const std::vector<RunRow>& rows, F field) {
  std::vector<std::decay_t<decltype(field(rows.front()))>> out;
  for (const RunRow& r : rows)
    if (std::find(out.begin(), out.end(), field(r)) == out.end()) out.push_back(field(r));
  return out;
}

std::string short_reward(const std::string& reward) {
  if (reward == "ds") return "DS";
  if (reward == "stl") return "STL";
  if (reward == "distance") return "DIS";
  return reward;
}

}  // namespace

std::string table_markdown(int table, const ReproduceOptions& o, const ReproduceResult& result) {
  const auto cells = summarise(result);
  std::ostringstream md;
  const std::string first_task = result.rows.empty() ? std::string() : result.rows.front().cell.task;
  if (table == 0) {
    md << fmt::format("## Comparison on {}: deadline-safe rate (%)\n\n", first_task);
  } else {
    md << fmt::format("## Table {}: deadline-safe rate (%), {}\n\n", table == 1 ? "I" : "II",
                      table == 1 ? "DC motor position, reach-avoid"
                                 : "attitude control, reach (R) and reach-avoid (A)");
  }
  const std::int64_t steps =
      o.steps ? *o.steps
              : (first_task.starts_with("attitude") ? o.budget.attitude_steps : o.budget.dcmotor_steps);
  md << fmt::format(
      "Budget `{}`: {} steps per run, hidden {}, batch {}, lr {}; {} seed(s) per cell; each run "
      "evaluated on the same {} test states (seed {}); CI95 is Wilson's. P* is bracketed on the "
      "first states of that same set.\n\n",
      o.budget.name, steps, fmt::join(o.budget.hidden, "-"), o.budget.batch,
      o.budget.learning_rate, o.seeds, o.budget.eval_points, o.eval_seed);
  if (result.rows.empty()) return md.str();
  const auto kinds = distinct(result.rows, [](const RunRow& r) { return r.cell.kind; });
  const auto deadlines = distinct(result.rows, [](const RunRow& r) { return r.cell.deadline; });
  const auto rewards = distinct(result.rows, [](const RunRow& r) { return r.cell.reward; });
  const auto paper = [&](const std::string& kind, int deadline, const std::string& reward) {
    return table == 0 ? std::nullopt : paper_number(table, kind, deadline, reward);
  };
  // The paper's layout: one row per kind, ours and the paper's, T x reward columns.
  std::string header = "| |", rule = "|---|";
  for (int deadline : deadlines)
    for (std::size_t k = 0; k < rewards.size(); ++k) {
      header += k == 0 ? fmt::format(" T={} {} |", deadline, short_reward(rewards[k]))
                       : fmt::format(" {} |", short_reward(rewards[k]));
      rule += "---|";
    }
  md << header << '\n' << rule << '\n';
  for (const std::string& kind : kinds) {
    std::string ours = fmt::format("| {} ours (mean) |", kind);
    std::string theirs = fmt::format("| {} paper |", kind);
    std::string star = fmt::format("| {} P* bracket |", kind);
    for (int deadline : deadlines) {
      for (const std::string& reward : rewards) {
        const auto it = cells.find(fmt::format("{}|{}|{}", kind, deadline, reward));
        ours += it == cells.end() ? " – |"
                                  : fmt::format(" {} |", percent(it->second.rates.mean()));
        const auto p = paper(kind, deadline, reward);
        theirs += p ? fmt::format(" {:.1f} |", *p) : " – |";
      }
      for (const OptimalRow& r : result.optimal)
        if (r.kind == kind && r.deadline == deadline) {
          star += fmt::format(" [{}, {}] |", percent(r.result.p_star_lo), percent(r.result.p_star_hi));
          for (std::size_t k = 1; k < rewards.size(); ++k) star += " |";
        }
    }
    md << ours << '\n';
    if (table != 0) md << theirs << '\n';
    md << star << '\n';
  }
  md << "\n| kind | T | reward | obs | mean | min–max over seeds | CI95 (mean of ends) | "
     << (table == 0 ? "" : "paper | ") << "P* bracket | train s/run |\n|---|---|---|---|---|---|---|"
     << (table == 0 ? "" : "---|") << "---|---|\n";
  for (const std::string& kind : kinds) {
    for (int deadline : deadlines) {
      std::string bracket = "–";
      for (const OptimalRow& r : result.optimal)
        if (r.kind == kind && r.deadline == deadline)
          bracket = fmt::format("[{}, {}] (N={})", percent(r.result.p_star_lo),
                                percent(r.result.p_star_hi), r.result.points);
      for (const std::string& reward : rewards) {
        const auto it = cells.find(fmt::format("{}|{}|{}", kind, deadline, reward));
        if (it == cells.end()) continue;
        const CellSummary& s = it->second;
        std::string obs;
        for (const RunRow& r : result.rows)
          if (r.cell.kind == kind && r.cell.deadline == deadline && r.cell.reward == reward)
            obs = r.cell.observation;
        const auto p = paper(kind, deadline, reward);
        const std::string paper_cell =
            table == 0 ? "" : (p ? fmt::format(" {:.1f} |", *p) : " – |");
        md << fmt::format("| {} | {} | {} | {} | {} | {}–{} | [{}, {}] |{} {} | {:.0f} |\n", kind,
                          deadline, reward, obs, percent(s.rates.mean()), percent(s.rates.min),
                          percent(s.rates.max), percent(s.rates.ci_lo()), percent(s.rates.ci_hi()),
                          paper_cell, bracket, s.seconds);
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

void write_table_files(const ReproduceOptions& o, const ReproduceResult& result) {
  const TableFiles files = table_files(o);
  write_file_atomically(files.markdown, table_markdown(o.table, o, result));
  std::string csv =
      "task,kind,deadline,reward,obs,seed,ds_rate,ci95_lo,ci95_hi,reach_rate,collision_rate,"
      "miss_rate,failure_rate,train_seconds,paper_percent\n";
  for (const RunRow& r : result.rows)
    csv += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{:.1f},{}\n", r.cell.task,
                       r.cell.kind, r.cell.deadline, r.cell.reward, r.cell.observation, r.seed,
                       r.rates.ds_rate, r.rates.ci95.lo, r.rates.ci95.hi, r.rates.reach_rate,
                       r.rates.collision_rate, r.rates.miss_rate, r.rates.failure_rate, r.train_seconds,
                       r.cell.paper_percent ? fmt::format("{}", *r.cell.paper_percent) : "");
  write_file_atomically(files.csv, csv);
  write_file_atomically(files.json, to_json(result, o).dump(2) + "\n");
}

}  // namespace dsrl::experiment
