// dsrl stl eval, dsrl stl check: STL robustness of recorded traces (docs/STL.md).

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "command.h"
#include "dsrl/core/error.h"
#include "dsrl/spec/evaluate.h"
#include "dsrl/spec/monitor.h"
#include "dsrl/spec/parser.h"
#include "dsrl/spec/trace_csv.h"
#include "dsrl/task/registry.h"

namespace dsrl::cli {
namespace {

// JSON has no infinities; an empty F window (-inf) is common on short traces, so say it in words.
nlohmann::json number_json(double x) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  return x;
}

std::string number_text(double x) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  return fmt::format("{}", x);
}

std::string verdict(double rho) {
  if (std::isnan(rho)) return "undefined: a predicate was NaN";
  if (rho > 0) return "satisfied";
  if (rho < 0) return "violated";
  return "on the boundary";
}

// --semantics and --period, shared by eval and check.
struct StlOptions {
  std::string semantics = "paper";
  std::string period;

  void add(CLI::App& cmd) {
    cmd.add_option("--semantics", semantics,
                   "paper: until/since as in the paper's Eq. 5; rtamt: as RTAMT (docs/STL.md)")
        ->capture_default_str();
    cmd.add_option("--period", period,
                   "Sampling period for bounds with a time unit, e.g. 0.1 or 100ms (always[0s:2s])");
  }
  spec::Semantics parsed_semantics() const { return spec::parse_semantics(semantics); }
  spec::ParseOptions parse_options() const {
    spec::ParseOptions options;
    if (!period.empty()) {
      try {
        options.sampling_period = spec::parse_duration(period);
      } catch (const InvalidArgument& e) {
        throw InvalidArgument(fmt::format("--period: {}", e.what()));
      }
    }
    return options;
  }
};

std::vector<std::string> split_names(const std::string& text) {
  std::vector<std::string> names;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    std::string name = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    while (!name.empty() && name.front() == ' ') name.erase(name.begin());
    while (!name.empty() && name.back() == ' ') name.pop_back();
    names.push_back(name);
    if (comma == std::string::npos) return names;
    start = comma + 1;
  }
}

void add_eval(CLI::App& stl) {
  auto* cmd = stl.add_subcommand("eval", "Robustness of a formula on a CSV trace (header = signal names)");
  struct Options : StlOptions {
    std::string formula, trace;
    bool prefix = false, all = false, json = false;
  };
  auto o = std::make_shared<Options>();
  cmd->add_option("--formula", o->formula, "STL formula, e.g. \"F[0,15](x1 > 2)\"")->required();
  cmd->add_option("--trace", o->trace, "CSV file: a header naming the signals, one row per step")->required();
  cmd->add_flag("--prefix", o->prefix, "Also the robustness of every prefix s_0..s_t (the online monitor)");
  cmd->add_flag("--all", o->all,
                "The robustness at every step, rho(phi, t) for t = 0..N-1, as RTAMT's offline "
                "evaluate gives it: CSV step,robustness (with --prefix a prefix column), or with "
                "--json \"signal\": [[t, rho], ...]");
  cmd->add_flag("--json", o->json, "Print one JSON object");
  o->add(*cmd);
  cmd->callback([o] {
    const spec::Semantics semantics = o->parsed_semantics();
    const spec::ParseOptions parse_options = o->parse_options();
    const spec::NamedTrace data = spec::read_trace_csv(o->trace);
    const spec::Formula formula = spec::parse_formula(o->formula, data.names, parse_options);
    const spec::Trace& trace = data.trace;
    const double rho = spec::robustness(formula, trace, 0, semantics);
    const std::vector<double> prefix =
        o->prefix ? spec::prefix_robustness(formula, trace, semantics) : std::vector<double>{};
    const std::vector<double> signal =
        o->all ? spec::robustness_signal(formula, trace, semantics) : std::vector<double>{};
    const bool complete = trace.steps() > formula.horizon();
    if (o->json) {
      nlohmann::json out;
      out["robustness"] = number_json(rho);
      if (o->prefix) {
        nlohmann::json values = nlohmann::json::array();
        for (double v : prefix) values.push_back(number_json(v));
        out["prefix"] = values;
      }
      if (o->all) {
        nlohmann::json pairs = nlohmann::json::array();
        for (std::size_t t = 0; t < signal.size(); ++t) pairs.push_back({t, number_json(signal[t])});
        out["signal"] = pairs;
      }
      out["formula"] = spec::to_string(formula);
      out["horizon"] = formula.horizon();
      out["semantics"] = spec::to_string(semantics);
      out["steps"] = trace.steps();
      out["complete"] = complete;
      print_json(out);
      return;
    }
    const std::string cut = fmt::format(
        "note: the formula looks {} steps ahead but the trace has {} samples; windows past the "
        "end were cut (F over no sample is -inf, G over none +inf)",
        formula.horizon(), trace.steps());
    if (o->all) {
      // CSV alone on stdout, so that it can be read as a file.
      fmt::print("step,robustness{}\n", o->prefix ? ",prefix" : "");
      for (std::size_t t = 0; t < signal.size(); ++t) {
        fmt::print("{},{}{}\n", t, number_text(signal[t]), o->prefix ? "," + number_text(prefix[t]) : "");
      }
      const int first_cut = std::max(0, trace.steps() - formula.horizon());
      if (formula.horizon() > 0)
        fmt::print(stderr, "dsrl: note: the windows of steps {}..{} run past the trace's end and were "
                   "cut, as RTAMT's offline evaluation cuts them (F over no sample is -inf, G over "
                   "none +inf)\n", first_cut, trace.steps() - 1);
      return;
    }
    if (o->prefix) {
      fmt::print("{:>6}  {}\n", "step", "prefix robustness");
      for (std::size_t t = 0; t < prefix.size(); ++t) fmt::print("{:>6}  {}\n", t, number_text(prefix[t]));
    }
    fmt::print("robustness: {} ({})\n", number_text(rho), verdict(rho));
    if (!complete) fmt::print("{}\n", cut);
  });
}

void add_check(CLI::App& stl) {
  auto* cmd = stl.add_subcommand("check", "Parse a formula and print its canonical form and horizon");
  struct Options : StlOptions {
    std::string formula, signals, task;
    std::optional<int> deadline;
    bool json = false;
  };
  auto o = std::make_shared<Options>();
  cmd->add_option("--formula", o->formula, "STL formula (default with --task: the task's own spec)");
  auto* signals = cmd->add_option("--signals", o->signals, "Signal names, comma-separated, e.g. x1,x2,x3");
  auto* task = cmd->add_option("--task", o->task, "Built-in task or .toml file: its signals x1..xn");
  signals->excludes(task);
  cmd->add_option_function<int>(
      "--deadline", [o](int d) { o->deadline = d; },
      "Deadline T for the task's spec (default: the task's)");
  cmd->add_flag("--json", o->json, "Print one JSON object");
  o->add(*cmd);
  auto* semantics_given = cmd->get_option("--semantics");
  cmd->callback([o, semantics_given] {
    const spec::Semantics semantics = o->parsed_semantics();
    const spec::ParseOptions parse_options = o->parse_options();
    require(!o->signals.empty() || !o->task.empty(), "stl check: give --signals or --task");
    std::vector<std::string> names;
    std::string text = o->formula;
    if (!o->task.empty()) {
      const task::Task t = task::load_task(o->task);
      names = t.signal_names();
      if (text.empty()) text = t.spec(o->deadline.value_or(t.deadline()));
    } else {
      names = split_names(o->signals);
      require(!o->deadline, "stl check: --deadline needs --task");
    }
    require(!text.empty(), "stl check: give --formula (or --task to check the task's own spec)");
    const spec::Formula formula = spec::parse_formula(text, names, parse_options);
    if (o->json) {
      print_json({{"formula", spec::to_string(formula)},
                  {"horizon", formula.horizon()},
                  {"semantics", spec::to_string(semantics)},
                  {"signals", names}});
      return;
    }
    fmt::print("formula: {}\nhorizon: {}\n", spec::to_string(formula), formula.horizon());
    // The semantics changes no canonical form or horizon, only what U and S mean: say which.
    if (semantics_given->count() > 0) fmt::print("semantics: {}\n", spec::to_string(semantics));
  });
}

void add_stl(CLI::App& app) {
  auto* stl = app.add_subcommand("stl", "Signal temporal logic: check formulas, robustness of traces");
  stl->require_subcommand(1);
  add_eval(*stl);
  add_check(*stl);
}

}  // namespace
}  // namespace dsrl::cli

DSRL_REGISTER_COMMANDS(40, dsrl::cli::add_stl)
