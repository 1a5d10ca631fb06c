// dsrl falsify, dsrl certify and dsrl unreachable (docs/VERIFY.md).

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <fstream>
#include <optional>
#include <string>

#include "command.h"
#include "dsrl/core/error.h"
#include "dsrl/task/registry.h"
#include "dsrl/verify/certification/certify.h"
#include "dsrl/verify/falsification/falsify.h"
#include "dsrl/verify/reachability/reach.h"
#include "dsrl/verify/subject.h"

namespace dsrl::cli {
namespace {

// --run DIR | --controller F.onnx --task T [--deadline D]
void add_subject_options(CLI::App* cmd, verify::SubjectSource& source) {
  cmd->add_option_function<std::string>(
      "--run", [&source](const std::string& v) { source.run = v; },
      "Run directory (what dsrl train wrote)");
  cmd->add_option_function<std::string>(
      "--controller", [&source](const std::string& v) { source.controller = v; },
      "ONNX controller (needs --task)");
  cmd->add_option_function<std::string>(
      "--task", [&source](const std::string& v) { source.task = v; },
      "Task of the controller (a built-in name or a .toml file); with --run, replaces the run's");
  cmd->add_option_function<int>(
      "--deadline", [&source](int d) { source.deadline = d; },
      "Deadline T (default: the run's, the controller's or the task's)");
}

void print_notes(const verify::Subject& subject) {
  for (const std::string& note : subject.notes) fmt::print(stderr, "dsrl: note: {}\n", note);
}

struct FalsifyOptions {
  verify::SubjectSource source;
  std::string method = "global";
  int budget = 1000;
  std::uint64_t seed = 0;
  bool first = false;
  std::string out;
  bool json = false;
};

void run_falsify(const FalsifyOptions& o) {
  verify::FalsifyConfig config;
  config.method = verify::parse_falsify_method(o.method);
  config.budget = o.budget;
  config.seed = o.seed;
  config.stop_at_first = o.first;
  const verify::Subject subject = verify::load_subject(o.source);
  print_notes(subject);
  const verify::FalsifyResult r = verify::falsify(subject, config);
  if (!o.out.empty()) verify::write_falsify_directory(o.out, r, subject.env.task().state_dim());
  if (o.json) {
    print_json(verify::to_json(r));
    return;
  }
  fmt::print("{} on {} (T = {}), method {}: {} simulations, {} counterexamples, smallest "
             "robustness {:.6g} ({})\n",
             subject.description, subject.env.task().name(), subject.env.deadline(), r.method,
             r.simulations, r.counterexamples.size(), r.min_robustness,
             eval::outcome_name(r.worst_outcome));
  if (r.first_counterexample) fmt::print("first counterexample at simulation {}\n", *r.first_counterexample);
  fmt::print("worst initial state: [{}]\n", fmt::join(r.worst_x0, ", "));
  if (!o.out.empty()) fmt::print("wrote {}/counterexamples.csv, worst.csv, falsify.json\n", o.out);
}

void add_falsify(CLI::App& app) {
  auto o = std::make_shared<FalsifyOptions>();
  CLI::App* cmd = app.add_subcommand(
      "falsify", "Search the initial box for episodes that are not deadline-safe (smallest STL "
                 "robustness)");
  add_subject_options(cmd, o->source);
  cmd->add_option("--method", o->method,
                  "random (uniform baseline), global (corners first, then BOBYQA and MLSL), crs2, isres, direct-l, mlsl, "
                  "local")
      ->capture_default_str();
  cmd->add_option("--budget", o->budget, "Simulations (episodes) at most")->capture_default_str();
  cmd->add_option("--seed", o->seed, "Seed of the search")->capture_default_str();
  cmd->add_flag("--first", o->first, "Stop at the first counterexample");
  cmd->add_option("--out", o->out,
                  "Directory for counterexamples.csv, worst.csv (the worst trajectory), "
                  "falsify.json");
  cmd->add_flag("--json", o->json, "Print one JSON object");
  cmd->callback([o] { run_falsify(*o); });
}

struct CertifyOptions {
  verify::SubjectSource source;
  verify::CertifyConfig config;
  std::string bounds = "zonotope";
  std::string cells, png, slice = "1,2", at;
  bool json = false;
};

void run_certify(const CertifyOptions& o) {
  const verify::Subject subject = verify::load_subject(o.source);
  print_notes(subject);
  // The plot's slice is checked before the work.
  const int n = subject.env.task().state_dim();
  std::vector<double> slice, at;
  if (!o.png.empty()) {
    slice = parse_number_list(o.slice, "--slice");
    require(slice.size() == 2, "--slice takes two coordinates, e.g. 1,2 (got '{}')", o.slice);
    at = o.at.empty() ? std::vector<double>() : parse_number_list(o.at, "--at");
    require(at.empty() || static_cast<int>(at.size()) == n,
            "--at takes {} values (one per state; those of the slice are ignored)", n);
  }
  verify::CertifyConfig config = o.config;
  config.bounds = verify::parse_bound_method(o.bounds);
  const verify::CertifyResult r = verify::certify(subject, config);
  if (!o.cells.empty()) {
    std::ofstream out(o.cells, std::ios::trunc);
    if (!out) throw Error(fmt::format("--cells {}: cannot write", o.cells));
    verify::write_cells_csv(out, r);
    if (!out) throw Error(fmt::format("--cells {}: writing failed", o.cells));
  }
  if (!o.png.empty()) {
    const Vector point = at.empty() ? subject.env.task().initial().center()
                                    : Eigen::Map<const Vector>(at.data(), n).eval();
    verify::plot_cells_slice(r, static_cast<int>(slice[0]) - 1, static_cast<int>(slice[1]) - 1,
                             point, o.png);
  }
  if (o.json) {
    print_json(verify::to_json(r));
    return;
  }
  fmt::print("{} on {} (T = {}): certified deadline-safe {:.4f}, certified failing {:.4f}, "
             "undecided {:.4f} of the initial box's volume; {} cells, {:.1f} s (stopped by {})\n",
             subject.description, r.task, r.deadline, r.certified_safe_fraction,
             r.certified_fail_fraction, r.undecided_fraction, r.cells, r.seconds, r.stopped_by);
  fmt::print("so the deadline-safe fraction lies in [{:.4f}, {:.4f}]\n", r.certified_safe_fraction,
             1.0 - r.certified_fail_fraction);
}

void add_certify(CLI::App& app) {
  auto o = std::make_shared<CertifyOptions>();
  CLI::App* cmd = app.add_subcommand(
      "certify", "Certify which part of the initial box is deadline-safe (linear plants)");
  add_subject_options(cmd, o->source);
  cmd->add_option("--max-seconds", o->config.max_seconds,
                  "Wall-clock budget (the result depends on the machine when it binds)")
      ->capture_default_str();
  cmd->add_option("--max-cells", o->config.max_cells, "Cells analysed at most")->capture_default_str();
  cmd->add_option("--tolerance", o->config.tolerance,
                  "Stop when at most this fraction of the volume is undecided")
      ->capture_default_str();
  cmd->add_option("--bounds", o->bounds,
                  "Network bounds: interval (IBP), zonotope (DeepZ and IBP), linear (CROWN-style "
                  "back-substitution as well: tighter per cell, much slower)")
      ->capture_default_str();
  cmd->add_option("--refine-depth", o->config.refine_depth,
                  "Parts of an undecided cell decided from its sets before it is analysed again: "
                  "up to 2^this")
      ->capture_default_str();
  cmd->add_option("--threads", o->config.threads, "Worker threads (the result does not depend on them)")
      ->capture_default_str();
  cmd->add_option("--cells", o->cells, "CSV file: the final cells with their status");
  cmd->add_option("--png", o->png, "PNG file: a 2-D slice of the cells (gnuplot)");
  cmd->add_option("--slice", o->slice, "The slice's two coordinates (1-based)")->capture_default_str();
  cmd->add_option("--at", o->at,
                  "Where the slice cuts the other coordinates: one value per state (default: the "
                  "initial box's centre)");
  cmd->add_flag("--json", o->json, "Print one JSON object");
  cmd->callback([o] { run_certify(*o); });
}

struct UnreachableOptions {
  std::string task;
  verify::UnreachableConfig config;
  bool json = false;
};

void run_unreachable(const UnreachableOptions& o) {
  const verify::UnreachableBound b = verify::unreachable_bound(task::load_task(o.task), o.config);
  if (o.json) {
    print_json(verify::to_json(b));
    return;
  }
  fmt::print("{} T={}: {} of {} states certified unreachable ({} shown reachable, {} open), so P* "
             "<= {:.3f} on them (95% for P* itself: <= {:.3f}); {:.1f} s\n",
             b.task, b.deadline, b.certified_unreachable, b.points, b.reached,
             b.points - b.certified_unreachable - b.reached, b.p_star_hi, b.p_star_hi_ci, b.seconds);
  fmt::print("method: {}\n", b.method);
}

void add_unreachable(CLI::App& app) {
  auto o = std::make_shared<UnreachableOptions>();
  CLI::App* cmd = app.add_subcommand(
      "unreachable",
      "Certify initial states from which no action sequence reaches the target by T (a sound "
      "upper bound on P*, on the states of dsrl optimal)");
  cmd->add_option("--task", o->task, "Built-in task name or TOML file")->required();
  cmd->add_option("--deadline", o->config.deadline, "Deadline T (0: the task's)")->capture_default_str();
  cmd->add_option("--points", o->config.points, "Initial states drawn from the initial box")
      ->capture_default_str();
  cmd->add_option("--seed", o->config.seed, "Seed of the states (the same as dsrl optimal's)")
      ->capture_default_str();
  cmd->add_option("--threads", o->config.threads, "Worker threads")->capture_default_str();
  cmd->add_option("--max-pieces", o->config.budget.max_pieces,
                  "Pieces of the reachable tube followed per state")
      ->capture_default_str();
  cmd->add_flag("--json", o->json, "Print one JSON object");
  cmd->callback([o] { run_unreachable(*o); });
}

void add_commands(CLI::App& app) {
  add_falsify(app);
  add_certify(app);
  add_unreachable(app);
}

}  // namespace
}  // namespace dsrl::cli

DSRL_REGISTER_COMMANDS(57, dsrl::cli::add_commands)
