#include "dsrl/experiment/sweep/sweep.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>
#include <toml++/toml.h>
#include <type_traits>

#include "dsrl/core/archive.h"
#include "dsrl/core/error.h"
#include "dsrl/core/output_directory.h"
#include "dsrl/core/toml.h"
#include "dsrl/run/agents.h"
#include "dsrl/run/directory.h"
#include "dsrl/task/registry.h"
#include "sweep_internal.h"

namespace dsrl::experiment {

namespace fs = std::filesystem;

namespace {

struct FieldKind {
  bool list = false;
  run::FieldRole role = run::FieldRole::result;
};

const std::map<std::string, FieldKind>& field_kinds() {
  static const std::map<std::string, FieldKind> kinds = [] {
    std::map<std::string, FieldKind> out;
    run::RunConfig c;
    run::visit_fields(c, [&](const run::FieldInfo& f, const auto& value) {
      using T = std::decay_t<decltype(value)>;
      out[std::string(f.name)] = FieldKind{run::is_list_field<T>, f.role};
    });
    return out;
  }();
  return kinds;
}

// One TOML line "key = value" for a node of the grid.
std::string toml_line(std::string_view key, const toml::node& value) {
  toml::table t;
  t.insert(key, value);
  std::ostringstream out;
  out << t;
  return out.str() + "\n";
}

std::string json_to_toml(const nlohmann::json& v, std::string_view source, std::string_view key) {
  if (v.is_string() || v.is_boolean() || v.is_number()) return v.dump();
  if (v.is_array()) {
    std::string out = "[";
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (i > 0) out += ", ";
      out += json_to_toml(v[i], source, key);
    }
    return out + "]";
  }
  throw InvalidArgument(fmt::format("{}: '{}' must be a value or a list of values", source, key));
}

SweepEvaluation read_evaluation(const toml::node& node, std::string_view source) {
  const toml::table* t = node.as_table();
  require(t != nullptr, "{}: 'evaluation' must be a table ([evaluation] with points, seed, interval)",
          source);
  SweepEvaluation e;
  for (const auto& [key, value] : *t) {
    const std::string k(key.str());
    if (k == "points") {
      const auto v = value.value<std::int64_t>();
      require(value.is_integer() && v && *v >= 1 && *v <= 100'000'000,
              "{}: 'evaluation.points' must be a whole number >= 1", source);
      e.points = static_cast<int>(*v);
    } else if (k == "seed") {
      const auto v = value.value<std::int64_t>();
      require(value.is_integer() && v && *v >= 0, "{}: 'evaluation.seed' must be a whole number >= 0",
              source);
      e.seed = static_cast<std::uint64_t>(*v);
    } else if (k == "interval") {
      require(value.is_string(), "{}: 'evaluation.interval' must be \"wilson\" or \"clopper-pearson\"",
              source);
      e.interval = eval::parse_interval_method(*value.value<std::string>());
    } else {
      throw InvalidArgument(fmt::format(
          "{}: unknown key 'evaluation.{}' (evaluation takes points, seed, interval)", source, k));
    }
  }
  return e;
}

nlohmann::ordered_json evaluation_json(const SweepEvaluation& e) {
  return {{"points", e.points}, {"seed", e.seed}, {"interval", eval::to_string(e.interval)}};
}

SweepEvaluation evaluation_from_json(const nlohmann::json& j, const std::string& where) {
  SweepEvaluation e;
  try {
    e.points = j.at("points").get<int>();
    e.seed = j.at("seed").get<std::uint64_t>();
    e.interval = eval::parse_interval_method(j.at("interval").get<std::string>());
  } catch (const nlohmann::json::exception&) {
    throw ParseError(fmt::format("{}: 'evaluation' must hold points, seed and interval", where));
  } catch (const InvalidArgument& error) {
    throw ParseError(fmt::format("{}: {}", where, error.what()));
  }
  if (e.points < 1) throw ParseError(fmt::format("{}: evaluation points must be >= 1", where));
  return e;
}

std::string manifest_line(const SweepEntry& e) {
  nlohmann::ordered_json j;
  j["name"] = e.name;
  j["config"] = config_to_json(e.config);
  j["evaluation"] = evaluation_json(e.evaluation);
  return j.dump() + "\n";
}

std::string last_line(const std::string& text) {
  std::size_t end = text.find_last_not_of("\r\n");
  if (end == std::string::npos) return "";
  const std::size_t start = text.rfind('\n', end);
  return text.substr(start == std::string::npos ? 0 : start + 1,
                     end + 1 - (start == std::string::npos ? 0 : start + 1));
}

}  // namespace

// ---- grids ---------------------------------------------------------------------------------------

Grid expand_grid(std::string_view text, std::string_view source) {
  const toml::table table = parse_toml(text, source);
  Grid grid;
  const auto& kinds = field_kinds();
  // field name -> its values as TOML lines (one for a fixed field)
  std::map<std::string, std::vector<std::string>> values;
  for (const auto& [key, node] : table) {
    const std::string name(key.str());
    if (name == "evaluation") {
      grid.evaluation = read_evaluation(node, source);
      continue;
    }
    const auto kind = kinds.find(name);
    if (kind == kinds.end())
      throw InvalidArgument(fmt::format(
          "{}: unknown field '{}' (a grid's keys are the option names of dsrl train, e.g. "
          "buffer-size, and [evaluation])",
          source, name));
    require(!node.is_table(), "{}: '{}' must be a value or a list of values", source, name);
    const toml::array* list = node.as_array();
    bool varies = list != nullptr;
    if (varies && kind->second.list)
      varies = std::any_of(list->begin(), list->end(),
                           [](const toml::node& n) { return n.is_array() || n.is_string(); });
    std::vector<std::string> lines;
    if (varies) {
      require(!list->empty(), "{}: '{}' is an empty list, so the grid has no runs", source, name);
      require(kind->second.role != run::FieldRole::operational || list->size() == 1,
              "{}: '{}' only changes how a run runs, not what it computes: give it one value",
              source, name);
      for (std::size_t i = 0; i < list->size(); ++i) {
        lines.push_back(toml_line(name, *list->get(i)));
        // Type errors now, naming the key and the value's place, not at some entry later.
        run::from_toml(lines.back(),
                       fmt::format("{} (value {} of {})", source, i + 1, list->size()));
      }
      grid.varying.push_back(name);
    } else {
      lines.push_back(toml_line(name, node));
      run::from_toml(lines.back(), source);
    }
    values[name] = std::move(lines);
  }
  require(!values.empty(), "{}: the grid is empty (it gives no fields; at least task = ...)", source);

  // Field order, the last varying field fastest.
  std::vector<std::string> order;
  for (const std::string& name : run::field_names())
    if (values.contains(name)) order.push_back(name);
  std::vector<std::string> varying;
  for (const std::string& name : order)
    if (std::find(grid.varying.begin(), grid.varying.end(), name) != grid.varying.end())
      varying.push_back(name);
  grid.varying = varying;
  std::size_t total = 1;
  for (const std::string& name : varying) {
    total *= values[name].size();
    require(total <= 1'000'000, "{}: the grid has more than 1,000,000 runs", source);
  }
  std::string fixed;
  for (const std::string& name : order)
    if (values[name].size() == 1 &&
        std::find(varying.begin(), varying.end(), name) == varying.end())
      fixed += values[name].front();
  const run::RunConfig base = run::from_toml(fixed, source);
  std::vector<std::size_t> digit(varying.size(), 0);
  for (std::size_t n = 0; n < total; ++n) {
    std::string lines;
    std::string label;
    for (std::size_t v = 0; v < varying.size(); ++v) {
      const std::string& line = values[varying[v]][digit[v]];
      lines += line;
      label += (label.empty() ? "" : ", ") + line.substr(0, line.size() - 1);
    }
    run::RunConfig c = run::from_toml(lines, source, base);
    try {
      c.validate();
    } catch (const InvalidArgument& e) {
      throw InvalidArgument(fmt::format("{}: run {} of {}{}: {}", source, n + 1, total,
                                        label.empty() ? "" : " (" + label + ")", e.what()));
    }
    grid.configs.push_back(std::move(c));
    for (std::size_t v = varying.size(); v-- > 0;) {
      if (++digit[v] < values[varying[v]].size()) break;
      digit[v] = 0;
    }
  }
  return grid;
}

Grid read_grid_file(const std::string& path) {
  return expand_grid(read_text_file(path, "grid file"), path);
}

// ---- configs as JSON -----------------------------------------------------------------------------

nlohmann::ordered_json config_to_json(const run::RunConfig& config) {
  nlohmann::ordered_json j = nlohmann::ordered_json::object();
  run::visit_fields(config, [&](const run::FieldInfo& f, const auto& value) {
    using T = std::decay_t<decltype(value)>;
    if (!run::field_applies(f.scope, config)) return;
    if constexpr (run::is_optional_field<T>) {
      if (value) j[std::string(f.name)] = *value;
    } else {
      j[std::string(f.name)] = value;
    }
  });
  return j;
}

run::RunConfig config_from_json(const nlohmann::json& object, std::string_view source) {
  require(object.is_object(), "{}: 'config' must be an object", source);
  std::string text;
  for (const auto& [key, value] : object.items())
    text += fmt::format("\"{}\" = {}\n", key, json_to_toml(value, source, key));
  try {
    return run::from_toml(text, source);
  } catch (const ParseError&) {
    throw InvalidArgument(fmt::format("{}: 'config' holds a key or value that is not valid", source));
  }
}

// ---- the sweep directory -------------------------------------------------------------------------

Sweep::Sweep(std::string dir, std::vector<SweepEntry> entries)
    : dir_(std::move(dir)), entries_(std::move(entries)) {}

std::string Sweep::manifest_path() const { return (fs::path(dir_) / "manifest.jsonl").string(); }
std::string Sweep::runs_dir() const { return (fs::path(dir_) / "runs").string(); }
std::string Sweep::logs_dir() const { return (fs::path(dir_) / "logs").string(); }
std::string Sweep::run_dir(std::size_t index) const {
  return (fs::path(runs_dir()) / entry(index).name).string();
}
std::string Sweep::lock_path(std::size_t index) const {
  return (fs::path(dir_) / "locks" / (entry(index).name + ".lock")).string();
}
std::string Sweep::error_path(std::size_t index) const {
  return (fs::path(run_dir(index)) / "error.txt").string();
}

const SweepEntry& Sweep::entry(std::size_t index) const {
  require(index < entries_.size(),
          "index {} is past the end of the manifest ({} entries: 0..{})", index, entries_.size(),
          entries_.size() - 1);
  return entries_[index];
}

Sweep Sweep::open(const std::string& dir) {
  const std::string path = (fs::path(dir) / "manifest.jsonl").string();
  if (std::string problem = input_directory_problem(dir, "sweep directory"); !problem.empty())
    throw Error(problem);
  if (!fs::is_regular_file(path))
    throw Error(fmt::format("{}: no manifest.jsonl (plan the sweep with dsrl sweep plan)", dir));
  const std::string text = read_text_file(path);
  std::vector<SweepEntry> entries;
  std::set<std::string> names;
  std::size_t start = 0;
  int line_number = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    const std::string line = text.substr(start, end - start);
    start = end + 1;
    ++line_number;
    const std::string where = fmt::format("{}:{}", path, line_number);
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(line);
    } catch (const nlohmann::json::exception&) {
      throw ParseError(fmt::format("{}: not a JSON object (one entry per line)", where),
                       line_number);
    }
    if (!j.is_object() || !j.contains("name") || !j["name"].is_string() || !j.contains("config"))
      throw ParseError(fmt::format("{}: an entry needs \"name\" and \"config\"", where),
                       line_number);
    SweepEntry e;
    e.name = j["name"].get<std::string>();
    try {
      e.config = config_from_json(j["config"], where);
    } catch (const InvalidArgument& error) {
      throw ParseError(error.what(), line_number);
    }
    e.evaluation = j.contains("evaluation") ? evaluation_from_json(j["evaluation"], where)
                                            : SweepEvaluation{};
    const std::string missing = run::unresolved_field(e.config);
    if (!missing.empty())
      throw Error(fmt::format("{}: the config is not resolved (it lacks '{}'); write manifests with "
                              "dsrl sweep plan",
                              where, missing));
    const std::string hash = run::identity_hash(e.config);
    if (hash != e.name)
      throw Error(fmt::format("{}: entry {}'s name {} is not its config's hash {} (the manifest was "
                              "edited after planning; plan the sweep again)",
                              where, entries.size(), e.name, hash));
    if (!names.insert(e.name).second)
      throw Error(fmt::format("{}: entry {} is the same run as an earlier one ({})", where,
                              entries.size(), e.name));
    entries.push_back(std::move(e));
  }
  if (entries.empty()) throw Error(fmt::format("{}: the manifest has no entries", path));
  return Sweep(dir, std::move(entries));
}

Sweep plan_sweep(const std::string& dir, const std::vector<run::RunConfig>& configs,
                 const SweepEvaluation& evaluation, bool replace) {
  require(!dir.empty(), "sweep plan: --out is required");
  require(!configs.empty(), "sweep plan: no runs to plan");
  require(evaluation.points >= 1, "sweep plan: evaluation points must be >= 1 (got {})",
          evaluation.points);
  std::map<std::string, task::Task> tasks;
  std::map<std::string, std::size_t> seen;
  std::vector<SweepEntry> entries;
  std::string text;
  for (std::size_t i = 0; i < configs.size(); ++i) {
    run::RunConfig c = configs[i];
    try {
      std::error_code ec;
      const bool builtin = [&] {
        try {
          task::builtin_task(c.task);
          return true;
        } catch (const InvalidArgument&) {
          return false;
        }
      }();
      if (!builtin && fs::is_regular_file(c.task, ec)) c.task = fs::absolute(c.task).lexically_normal().string();
      auto t = tasks.find(c.task);
      if (t == tasks.end()) t = tasks.emplace(c.task, task::load_task(c.task)).first;
      c = run::resolved(c, t->second);
    } catch (const Error& e) {
      throw InvalidArgument(fmt::format("sweep plan: run {} of {}: {}", i + 1, configs.size(),
                                        e.what()));
    }
    SweepEntry e{run::identity_hash(c), c, evaluation};
    const auto [at, fresh] = seen.emplace(e.name, i);
    require(fresh,
            "sweep plan: runs {} and {} are the same run ({}): a field that differs between them "
            "does not change what is computed (an operational field, or a field of another agent)",
            at->second + 1, i + 1, e.name);
    text += manifest_line(e);
    entries.push_back(std::move(e));
  }
  const std::string manifest = (fs::path(dir) / "manifest.jsonl").string();
  if (!fs::is_regular_file(manifest) && OutputDirectory::holds_files(dir))
    throw Error(fmt::format("sweep plan: {} holds other files and no sweep (no manifest.jsonl); plan "
                            "into a new or empty directory",
                            dir));
  if (fs::is_regular_file(manifest)) {
    const std::string old = read_text_file(manifest);
    if (old != text && !replace) {
      const auto lines = std::count(old.begin(), old.end(), '\n');
      throw Error(fmt::format("{}: holds another plan ({} entries); plan into a new directory, or "
                              "replace it (runs already finished are kept and found again by "
                              "their hash)",
                              manifest, lines));
    }
  }
  for (const char* sub : {"runs", "locks", "logs"}) {
    std::error_code ec;
    fs::create_directories(fs::path(dir) / sub, ec);
    if (ec) throw Error(fmt::format("{}: cannot create ({})", (fs::path(dir) / sub).string(),
                                    ec.message()));
  }
  if (!fs::is_regular_file(manifest) || read_text_file(manifest) != text)
    write_file_atomically(manifest, text);
  return Sweep(dir, std::move(entries));
}

// ---- states --------------------------------------------------------------------------------------

const char* to_string(EntryState state) {
  switch (state) {
    case EntryState::done: return "done";
    case EntryState::running: return "running";
    case EntryState::failed: return "failed";
    case EntryState::pending: return "pending";
  }
  return "?";
}

DoneCheck check_done(const Sweep& sweep, std::size_t index) {
  const SweepEntry& e = sweep.entry(index);
  const run::RunDirectory dir(sweep.run_dir(index));
  const std::string shown = fmt::format("runs/{}", e.name);
  DoneCheck out;
  if (dir.has_config()) {
    std::string hash;
    try {
      hash = run::identity_hash(dir.read_config());
    } catch (const Error&) {
      hash = "(unreadable)";
    }
    if (hash != e.name) {
      out.mismatch = fmt::format(
          "{}/config.toml is of another configuration ({}) than the manifest's entry {} (edited "
          "by hand or after planning); remove the directory to train the entry again",
          shown, hash, index);
      return out;
    }
  }
  if (!dir.has_eval()) return out;
  nlohmann::json record;
  try {
    record = dir.read_eval();
  } catch (const Error&) {
    return out;  // not a record dsrl wrote whole; evaluating again replaces it
  }
  const std::string hash = record.value("config_hash", std::string());
  if (hash != e.name) {
    out.mismatch = fmt::format(
        "{}/eval.json is of another configuration ({}) than the manifest's entry {}; remove the "
        "directory to train the entry again",
        shown, hash.empty() ? "none" : hash, index);
    return out;
  }
  const run::AgentDescriptor& agent = run::agent_descriptor(e.config.agent);
  const bool at_budget = agent.progress(record.value("step", std::int64_t{-1}),
                                        record.value("episodes", std::int64_t{-1})) ==
                         agent.budget(e.config);
  if (!at_budget) return out;
  const bool same_evaluation =
      record.value("points", -1) == e.evaluation.points &&
      record.value("seed", std::uint64_t{0}) == e.evaluation.seed && record.contains("seed") &&
      record.value("interval", std::string()) == eval::to_string(e.evaluation.interval);
  out.done = same_evaluation;
  out.evaluated_elsewise = !same_evaluation;
  return out;
}

namespace internal {

std::string last_error_line(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return "";
  try {
    return last_line(read_text_file(path));
  } catch (const Error&) {
    return "";
  }
}

}  // namespace internal

EntryStatus entry_status(const Sweep& sweep, std::size_t index) {
  EntryStatus s;
  s.index = index;
  s.name = sweep.entry(index).name;
  const DoneCheck done = check_done(sweep, index);
  const run::RunDirectory dir(sweep.run_dir(index));
  if (done.done) {
    s.state = EntryState::done;
    return s;
  }
  s.resumable = dir.has_checkpoint();
  if (FileLock::is_held(sweep.lock_path(index))) {
    s.state = EntryState::running;
  } else if (!done.mismatch.empty()) {
    s.state = EntryState::failed;
    s.error = done.mismatch;
  } else {
    s.error = internal::last_error_line(sweep.error_path(index));
    s.state = s.error.empty() ? EntryState::pending : EntryState::failed;
  }
  return s;
}

SweepStatus sweep_status(const Sweep& sweep) {
  SweepStatus out;
  std::set<std::string> names;
  for (std::size_t i = 0; i < sweep.size(); ++i) {
    EntryStatus s = entry_status(sweep, i);
    names.insert(s.name);
    switch (s.state) {
      case EntryState::done: ++out.done; break;
      case EntryState::running: ++out.running; break;
      case EntryState::failed: ++out.failed; break;
      case EntryState::pending: ++out.pending; break;
    }
    if (s.resumable && (s.state == EntryState::pending || s.state == EntryState::failed))
      ++out.resumable;
    out.entries.push_back(std::move(s));
  }
  std::error_code ec;
  if (fs::is_directory(sweep.runs_dir(), ec)) {
    for (const auto& d : fs::directory_iterator(sweep.runs_dir(), ec))
      if (d.is_directory() && !names.contains(d.path().filename().string()))
        out.unplanned.push_back(d.path().filename().string());
    std::sort(out.unplanned.begin(), out.unplanned.end());
  }
  return out;
}

nlohmann::json to_json(const SweepStatus& s) {
  nlohmann::json j = {{"entries", s.entries.size()}, {"done", s.done},
                      {"running", s.running},        {"failed", s.failed},
                      {"pending", s.pending},        {"resumable", s.resumable},
                      {"unplanned", s.unplanned}};
  j["failures"] = nlohmann::json::array();
  j["running_entries"] = nlohmann::json::array();
  for (const EntryStatus& e : s.entries) {
    if (e.state == EntryState::failed)
      j["failures"].push_back({{"index", e.index}, {"name", e.name}, {"error", e.error}});
    if (e.state == EntryState::running)
      j["running_entries"].push_back({{"index", e.index}, {"name", e.name}});
  }
  return j;
}

}  // namespace dsrl::experiment
