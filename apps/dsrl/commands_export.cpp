// dsrl export: a trained SAC run's deterministic policy as ONNX, POLAR, C or Verisig/CORA YAML,
// with the files a closed-loop verifier needs beside it.

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <memory>

#include "command.h"
#include "dsrl/run/export.h"

namespace dsrl::cli {
namespace {

struct ExportCliOptions {
  std::string run, format, out, name;
  int batch = 1;
  bool no_verifier = false;
  bool shield = false;
  double margin = 0.0;
  bool json = false;
};

void add_export(CLI::App& app) {
  auto o = std::make_shared<ExportCliOptions>();
  CLI::App* cmd = app.add_subcommand(
      "export",
      "Write a SAC run's deterministic policy (tanh of the actor's mean, mapped to the action box, "
      "taking the observation with the state unscaled) for verifiers and embedded targets. Beside "
      "the network, POLAR's three files: STEM.system.json (ODE, dt, and the network's file: the "
      "export, or STEM.polar.txt written for it), STEM.spec.json (initial set, T, the unsafe sets "
      "and limits as safe_set constraints; target and all sets in dsrl's own keys) and "
      "STEM.settings.json (stated defaults), which `polar_tool STEM.system.json STEM.spec.json "
      "STEM.settings.json` reads in the output's folder; and STEM.problem.txt (the verification "
      "problem as text), STEM being --out without its extension. See docs/EXPORT.md");
  cmd->add_option("--run", o->run, "Run directory (what dsrl train wrote; SAC runs only)")->required();
  cmd->add_option("--format", o->format,
                  "onnx (opset 13), polar (POLAR's text network), c (C99 FILE.c + FILE.h), "
                  "verisig (Verisig/CORA YAML)")
      ->required()
      ->check(CLI::IsMember({"onnx", "polar", "c", "verisig"}));
  cmd->add_option("--out", o->out, "The network's file (for c the .c; the header goes beside it)")->required();
  cmd->add_option("--batch", o->batch,
                  "onnx: rows of the input [N, n] (1; 0 makes the first dimension symbolic)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--name", o->name, "c: the C prefix of NAME_act and the rest (default: the file's stem)");
  cmd->add_flag("--no-verifier-files", o->no_verifier, "Write the network only");
  cmd->add_flag("--shield", o->shield,
                "c: also write the deadline-safe shield (the plant's step, the set tests, the "
                "observation, the rollout-and-fallback check) in FILE.c/FILE.h (docs/SHIELD_C.md)");
  cmd->add_option("--margin", o->margin,
                  "With --shield: the shield judges with the target shrunk, the unsafe sets grown and the "
                  "state limit shrunk by this distance (as simulate --shield --margin)")
      ->capture_default_str();
  cmd->add_flag("--json", o->json, "Print {\"files\", \"notes\", \"inputs\", \"observation\", \"flops\"}");
  cmd->callback([o] {
    run::ExportOptions options;
    options.format = run::parse_export_format(o->format);
    options.out = o->out;
    options.batch = o->batch;
    options.name = o->name;
    options.verifier_files = !o->no_verifier;
    options.shield = o->shield;
    options.shield_margin = o->margin;
    const run::ExportResult r = run::export_run(o->run, options);
    std::vector<std::string> inputs;
    for (const controller::InputSlot& slot : r.metadata.inputs) inputs.push_back(controller::input_name(slot));
    if (o->json) {
      print_json({{"files", r.files},
                  {"notes", r.notes},
                  {"inputs", inputs},
                  {"observation", r.metadata.observation},
                  {"flops", r.flops}});
      return;
    }
    for (const std::string& note : r.notes) fmt::print(stderr, "dsrl: note: {}\n", note);
    fmt::print("{} policy of task '{}' ({} observations{}): inputs {} -> {} actions in [{}, {}], {:.0f} "
               "FLOPs per call\n",
               o->format, r.metadata.task, r.metadata.observation,
               r.metadata.state_feedback() ? ", a state-feedback controller" : "", fmt::join(inputs, ","),
               r.metadata.action_low.size(), fmt::join(r.metadata.action_low, ","),
               fmt::join(r.metadata.action_high, ","), r.flops);
    for (const std::string& file : r.files) fmt::print("wrote {}\n", file);
  });
}

}  // namespace
}  // namespace dsrl::cli

DSRL_REGISTER_COMMANDS(57, dsrl::cli::add_export)
