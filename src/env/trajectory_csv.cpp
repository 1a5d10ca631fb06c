#include "dsrl/env/trajectory_csv.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <ostream>
#include <sstream>

#include "dsrl/core/archive.h"
#include "dsrl/core/error.h"
#include "dsrl/core/text.h"
#include "dsrl/task/toml.h"

namespace dsrl::env {

namespace {

std::string header(const task::Task& task, bool shielded) {
  std::string h = "trajectory,step";
  for (int i = 1; i <= task.state_dim(); ++i) h += fmt::format(",x{}", i);
  for (int i = 1; i <= task.plant().action_dim(); ++i) h += fmt::format(",u{}", i);
  return h + ",reward,in_target,in_unsafe,outside_limits" + (shielded ? ",intervened" : "");
}

// Shortest text that reads back as the same double ("nan", "inf", "-inf" included).
std::string number(double x) { return fmt::format("{}", x); }

}  // namespace

void write_trajectories_csv(std::ostream& out, const task::Task& task,
                            std::span<const Trajectory> trajectories, std::span<const int> labels,
                            const std::string& description) {
  require(!trajectories.empty(), "trajectories CSV: no trajectories");
  require(trajectories.size() == labels.size(), "trajectories CSV: {} trajectories but {} labels",
          trajectories.size(), labels.size());
  require(description.find('\n') == std::string::npos,
          "trajectories CSV: the description must be one line");
  const int n = task.state_dim(), m = task.plant().action_dim();
  for (std::size_t i = 0; i < trajectories.size(); ++i) {
    const Trajectory& t = trajectories[i];
    require(!t.states.empty() && t.actions.size() + 1 == t.states.size() &&
                t.marks.size() == t.states.size() && t.rewards.size() <= t.actions.size(),
            "trajectories CSV: trajectory {} has {} states, {} actions, {} rewards and {} marks",
            labels[i], t.states.size(), t.actions.size(), t.rewards.size(), t.marks.size());
    for (const Vector& s : t.states)
      require(s.size() == n, "trajectories CSV: trajectory {} has a state of size {}, not {}",
              labels[i], s.size(), n);
    for (const Vector& a : t.actions)
      require(a.size() == m, "trajectories CSV: trajectory {} has an input of size {}, not {}",
              labels[i], a.size(), m);
    require(t.intervened.empty() || t.intervened.size() == t.actions.size(),
            "trajectories CSV: trajectory {} has {} intervention flags for {} inputs", labels[i],
            t.intervened.size(), t.actions.size());
  }
  const bool shielded = std::any_of(trajectories.begin(), trajectories.end(),
                                    [](const Trajectory& t) { return !t.intervened.empty(); });
  out << "# " << description << '\n' << "# task (TOML):\n";
  std::istringstream toml(task::task_to_toml(task));
  for (std::string line; std::getline(toml, line);) out << "#   " << line << '\n';
  out << header(task, shielded) << '\n';
  std::string row;
  for (std::size_t i = 0; i < trajectories.size(); ++i) {
    const Trajectory& t = trajectories[i];
    for (std::size_t k = 0; k < t.states.size(); ++k) {
      row = fmt::format("{},{}", labels[i], k);
      for (int j = 0; j < n; ++j) row += ',' + number(t.states[k][j]);
      for (int j = 0; j < m; ++j) row += k < t.actions.size() ? ',' + number(t.actions[k][j]) : ",";
      row += k >= 1 && k <= t.rewards.size() ? ',' + number(t.rewards[k - 1]) : ",";
      const StateMarks& mk = t.marks[k];
      row += fmt::format(",{:d},{:d},{:d}", mk.in_target, mk.in_unsafe, mk.outside_limits);
      if (shielded) {
        row += k >= t.actions.size() ? "," : fmt::format(",{:d}", !t.intervened.empty() && t.intervened[k]);
      }
      row += '\n';
      out << row;
    }
  }
}

void write_trajectories_csv_file(const std::string& path, const task::Task& task,
                                 std::span<const Trajectory> trajectories,
                                 std::span<const int> labels, const std::string& description) {
  std::ostringstream text;
  write_trajectories_csv(text, task, trajectories, labels, description);
  try {
    write_file_atomically(path, text.str());
  } catch (const Error&) {
    throw Error(fmt::format("{}: cannot write the file", path));
  }
}

TrajectoryFile read_trajectories_csv(const std::string& path) {
  if (std::string problem = input_file_problem(path, "trajectories file"); !problem.empty())
    throw ParseError(problem);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ParseError(fmt::format("trajectories file '{}' cannot be read", path));
  auto fail = [&](int line, const std::string& what) -> ParseError {
    return ParseError(fmt::format("{}:{}: {}", path, line, what), line);
  };
  std::string line, toml;
  int number_of_line = 0;
  bool in_task = false;
  while (std::getline(in, line)) {
    ++number_of_line;
    if (line.empty() || line[0] != '#') break;
    if (line == "# task (TOML):") {
      in_task = true;
    } else if (in_task) {
      if (!line.starts_with("#   ")) {
        throw fail(number_of_line, "a task line must start with '#   '");
      }
      toml += line.size() > 4 ? line.substr(4) : std::string();
      toml += '\n';
    }
  }
  if (!in_task) {
    throw ParseError(fmt::format("{}: not a dsrl trajectories file (no '# task (TOML):' block; "
                                 "dsrl eval/rollout/simulate --trajectories write one)",
                                 path));
  }
  std::optional<task::Task> task;
  try {
    task = task::task_from_toml(toml, path + " (its task)");
  } catch (const Error& e) {
    throw ParseError(e.what());
  }
  const int n = task->state_dim(), m = task->plant().action_dim();
  const bool shielded = line == header(*task, true);
  if (!shielded && line != header(*task, false)) {
    throw fail(number_of_line, fmt::format("expected the header '{}'", header(*task, false)));
  }
  TrajectoryFile file{std::move(*task), {}, {}};
  const std::size_t columns = static_cast<std::size_t>(2 + n + m + 4 + (shielded ? 1 : 0));
  bool open = false;  // the last trajectory still takes actions
  while (std::getline(in, line)) {
    ++number_of_line;
    if (line.empty()) continue;
    const std::vector<std::string_view> fields = split(line);
    if (fields.size() != columns) {
      throw fail(number_of_line, fmt::format("{} fields, expected {}", fields.size(), columns));
    }
    auto to_double = [&](std::size_t c) {
      const std::string f(fields[c]);
      char* end = nullptr;
      const double x = std::strtod(f.c_str(), &end);
      if (f.empty() || end != f.c_str() + f.size()) {
        throw fail(number_of_line, fmt::format("field {} is not a number: '{}'", c + 1, f));
      }
      return x;
    };
    auto to_int = [&](std::size_t c) {
      const double x = to_double(c);
      if (x != static_cast<double>(static_cast<int>(x))) {
        throw fail(number_of_line, fmt::format("field {} is not an integer: '{}'", c + 1, fields[c]));
      }
      return static_cast<int>(x);
    };
    auto to_flag = [&](std::size_t c) {
      if (fields[c] != "0" && fields[c] != "1") {
        throw fail(number_of_line, fmt::format("field {} must be 0 or 1 (got '{}')", c + 1, fields[c]));
      }
      return fields[c] == "1";
    };
    const int label = to_int(0), step = to_int(1);
    if (step == 0) {
      if (open) throw fail(number_of_line, fmt::format("trajectory {} ends with an input", file.labels.back()));
      file.labels.push_back(label);
      file.trajectories.emplace_back();
    } else if (file.trajectories.empty() || label != file.labels.back() ||
               step != static_cast<int>(file.trajectories.back().states.size()) || !open) {
      throw fail(number_of_line, fmt::format("step {} of trajectory {} is out of order", step, label));
    }
    Trajectory& t = file.trajectories.back();
    Vector state(n);
    for (int j = 0; j < n; ++j) state[j] = to_double(static_cast<std::size_t>(2 + j));
    t.states.push_back(std::move(state));
    const std::size_t u = static_cast<std::size_t>(2 + n);
    open = !fields[u].empty();
    if (open) {
      Vector input(m);
      for (int j = 0; j < m; ++j) input[j] = to_double(u + static_cast<std::size_t>(j));
      t.actions.push_back(std::move(input));
    } else {
      for (int j = 0; j < m; ++j) {
        if (!fields[u + static_cast<std::size_t>(j)].empty()) {
          throw fail(number_of_line, "the inputs must all be given or all be empty");
        }
      }
    }
    const std::size_t r = u + static_cast<std::size_t>(m);
    if (!fields[r].empty()) {
      if (step == 0 || t.rewards.size() + 1 != static_cast<std::size_t>(step)) {
        throw fail(number_of_line, "a reward without the rewards of the steps before it");
      }
      t.rewards.push_back(to_double(r));
    }
    t.marks.push_back(StateMarks{to_flag(r + 1), to_flag(r + 2), to_flag(r + 3)});
    if (shielded) {
      const std::size_t c = r + 4;
      if (open) {
        t.intervened.push_back(to_flag(c));
      } else if (!fields[c].empty()) {
        throw fail(number_of_line, "the last state of a trajectory has no intervention flag");
      }
    }
  }
  if (file.trajectories.empty()) throw ParseError(fmt::format("{}: no trajectories", path));
  if (open) throw fail(number_of_line, fmt::format("trajectory {} ends with an input", file.labels.back()));
  return file;
}

}  // namespace dsrl::env
