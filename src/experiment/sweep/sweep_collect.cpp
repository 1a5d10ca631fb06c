#include "dsrl/experiment/sweep/sweep_collect.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <sstream>

#include "dsrl/core/archive.h"
#include "dsrl/core/error.h"
#include "dsrl/experiment/plot/plot.h"
#include "dsrl/run/directory.h"
#include "dsrl/run/progress.h"

namespace dsrl::experiment {

namespace fs = std::filesystem;

namespace {

std::string value_text(const nlohmann::ordered_json& v) {
  return v.is_string() ? v.get<std::string>() : v.dump();
}

std::string csv_cell(const std::string& text) {
  if (text.find_first_of(",\"\n") == std::string::npos) return text;
  std::string out = "\"";
  for (char c : text) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

std::string percent(double rate) { return fmt::format("{:.1f}", 100.0 * rate); }

double number(const nlohmann::json& record, const char* key, const std::string& source) {
  const auto it = record.find(key);
  if (it == record.end() || !it->is_number())
    throw ParseError(fmt::format("{}: '{}' is missing or not a number", source, key));
  return it->get<double>();
}

}  // namespace

CollectedRun collect_run(const Sweep& sweep, std::size_t index) {
  const SweepEntry& e = sweep.entry(index);
  const run::RunDirectory dir(sweep.run_dir(index));
  const nlohmann::json record = dir.read_eval();
  const std::string source = dir.eval_path();
  CollectedRun r;
  r.index = index;
  r.name = e.name;
  r.dir = "runs/" + e.name;
  r.config = e.config;
  r.rates = eval::read_rates(record, source);
  r.mean_return = number(record, "mean_return", source);
  r.points = static_cast<int>(number(record, "points", source));
  r.steps = static_cast<std::int64_t>(number(record, "step", source));
  r.episodes = static_cast<std::int64_t>(number(record, "episodes", source));
  const run::ProgressTable progress = run::read_progress(dir.progress_path());
  r.train_seconds =
      progress.rows.empty() ? 0.0 : progress.rows.back()[progress.column_index("wall_s")];
  return r;
}

Collection collect_sweep(const Sweep& sweep) {
  Collection c;
  c.entries = sweep.size();
  std::vector<nlohmann::ordered_json> configs;
  for (const SweepEntry& e : sweep.entries()) configs.push_back(config_to_json(e.config));
  // A field varies if two entries that have it differ: one that only some rewards or learners
  // have (stl-variant, the DGPQ settings) is not a column of the grid by its absence elsewhere.
  for (const std::string& name : run::field_names()) {
    const nlohmann::ordered_json* first = nullptr;
    for (const auto& config : configs) {
      if (!config.contains(name)) continue;
      if (first == nullptr) {
        first = &config[name];
      } else if (config[name] != *first) {
        c.varying.push_back(name);
        break;
      }
    }
  }
  for (std::size_t i = 0; i < sweep.size(); ++i) {
    EntryStatus status = entry_status(sweep, i);
    if (status.state != EntryState::done) {
      c.missing.push_back(std::move(status));
      continue;
    }
    c.runs.push_back(collect_run(sweep, i));
  }
  return c;
}

nlohmann::ordered_json to_json(const Collection& c) {
  nlohmann::ordered_json j;
  j["entries"] = c.entries;
  j["varying"] = c.varying;
  j["runs"] = nlohmann::ordered_json::array();
  for (const CollectedRun& r : c.runs) {
    nlohmann::ordered_json run = {{"index", r.index},
                                  {"name", r.name},
                                  {"dir", r.dir},
                                  {"config", config_to_json(r.config)}};
    eval::add_rates(r.rates, run);
    run["mean_return"] = r.mean_return;
    run["points"] = r.points;
    run["steps"] = r.steps;
    run["episodes"] = r.episodes;
    run["train_seconds"] = r.train_seconds;
    j["runs"].push_back(std::move(run));
  }
  j["missing"] = nlohmann::ordered_json::array();
  for (const EntryStatus& m : c.missing) {
    nlohmann::ordered_json item = {{"index", m.index},
                                   {"name", m.name},
                                   {"state", to_string(m.state)},
                                   {"resumable", m.resumable}};
    if (!m.error.empty()) item["error"] = m.error;
    j["missing"].push_back(std::move(item));
  }
  return j;
}

std::string collection_csv(const Collection& c) {
  std::string csv = "index,name";
  for (const std::string& f : c.varying) {
    csv.push_back(',');
    csv += csv_cell(f);
  }
  csv +=
      ",ds_rate,ci95_lo,ci95_hi,reach_rate,collision_rate,miss_rate,failure_rate,mean_return,"
      "points,steps,episodes,train_seconds\n";
  for (const CollectedRun& r : c.runs) {
    const nlohmann::ordered_json config = config_to_json(r.config);
    csv += fmt::format("{},{}", r.index, r.name);
    for (const std::string& f : c.varying) {
      csv.push_back(',');
      csv += csv_cell(config.contains(f) ? value_text(config[f]) : "");
    }
    csv += fmt::format(",{},{},{},{},{},{},{},{},{},{},{},{:.3f}\n", r.rates.ds_rate, r.rates.ci95.lo,
                       r.rates.ci95.hi, r.rates.reach_rate, r.rates.collision_rate, r.rates.miss_rate,
                       r.rates.failure_rate,
                       r.mean_return, r.points, r.steps, r.episodes, r.train_seconds);
  }
  return csv;
}

std::string collection_markdown(const Collection& c) {
  std::vector<std::string> keys;
  for (const std::string& f : c.varying)
    if (f != "seed") keys.push_back(f);
  struct Group {
    std::vector<std::string> values;
    std::vector<const CollectedRun*> runs;
  };
  std::vector<Group> groups;
  std::map<std::vector<std::string>, std::size_t> where;
  for (const CollectedRun& r : c.runs) {
    const nlohmann::ordered_json config = config_to_json(r.config);
    std::vector<std::string> values;
    for (const std::string& k : keys)
      values.push_back(config.contains(k) ? value_text(config[k]) : "–");
    const auto [it, fresh] = where.emplace(values, groups.size());
    if (fresh) groups.push_back({values, {}});
    groups[it->second].runs.push_back(&r);
  }
  std::ostringstream md;
  md << fmt::format("## Sweep: {} of {} runs finished\n\n", c.runs.size(), c.entries);
  md << "Deadline-safe rate (%) of each run's final policy on its sweep's evaluation states; a row "
        "per combination of the fields that vary (seeds pooled), CI95 the mean of the runs' "
        "interval ends.\n\n|";
  for (const std::string& k : keys) md << ' ' << k << " |";
  md << " runs | mean | min–max | CI95 | train s/run |\n|";
  for (std::size_t i = 0; i < keys.size() + 5; ++i) md << "---|";
  md << '\n';
  for (const Group& g : groups) {
    eval::RateSpread spread;
    double seconds = 0;
    for (const CollectedRun* r : g.runs) {
      spread.add(r->rates);
      seconds += r->train_seconds;
    }
    const double n = static_cast<double>(g.runs.size());
    md << '|';
    for (const std::string& v : g.values) md << ' ' << v << " |";
    md << fmt::format(" {} | {} | {}–{} | [{}, {}] | {:.0f} |\n", g.runs.size(), percent(spread.mean()),
                      percent(spread.min), percent(spread.max), percent(spread.ci_lo()),
                      percent(spread.ci_hi()), seconds / n);
  }
  if (!c.missing.empty()) {
    md << fmt::format("\nMissing ({}):\n\n", c.missing.size());
    for (const EntryStatus& m : c.missing)
      md << fmt::format("- entry {} `{}`: {}{}{}\n", m.index, m.name, to_string(m.state),
                        m.resumable ? " (has a checkpoint)" : "",
                        m.error.empty() ? "" : ": " + m.error);
  }
  return md.str();
}

CollectFiles write_collection(const Sweep& sweep, const Collection& c, bool plots) {
  CollectFiles out;
  const fs::path dir(sweep.dir());
  const std::string md = (dir / "results.md").string();
  const std::string csv = (dir / "results.csv").string();
  const std::string json = (dir / "results.json").string();
  write_file_atomically(md, collection_markdown(c));
  write_file_atomically(csv, collection_csv(c));
  write_file_atomically(json, to_json(c).dump(2) + "\n");
  out.files = {md, csv, json};
  if (plots && !c.runs.empty()) {
    std::vector<std::string> dirs;
    for (const CollectedRun& r : c.runs) dirs.push_back((dir / r.dir).string());
    PlotOptions p;
    p.out_dir = sweep.dir();
    p.title_prefix = "sweep: ";
    out.figures = plot_runs(dirs, p);
  }
  return out;
}

}  // namespace dsrl::experiment
