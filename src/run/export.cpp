#include "dsrl/run/export.h"

#include <fmt/format.h>

#include <filesystem>

#include "dsrl/agent/sac_learner.h"
#include "dsrl/controller/formats.h"
#include "dsrl/controller/onnx.h"
#include "dsrl/controller/verifier.h"
#include "dsrl/core/error.h"
#include "dsrl/run/loaded_run.h"
#include "dsrl/shield/c_export.h"

namespace dsrl::run {

namespace fs = std::filesystem;

std::string to_string(ExportFormat format) {
  switch (format) {
    case ExportFormat::onnx: return "onnx";
    case ExportFormat::polar: return "polar";
    case ExportFormat::c: return "c";
    case ExportFormat::verisig: return "verisig";
  }
  DSRL_ASSERT(false);
  return "";
}

ExportFormat parse_export_format(std::string_view name) {
  for (ExportFormat f : {ExportFormat::onnx, ExportFormat::polar, ExportFormat::c, ExportFormat::verisig}) {
    if (to_string(f) == name) return f;
  }
  throw InvalidArgument(
      fmt::format("unknown export format '{}' (expected one of: onnx, polar, c, verisig)", name));
}

namespace {

void make_parent(const fs::path& file) {
  if (file.has_parent_path()) {
    std::error_code ignored;
    fs::create_directories(file.parent_path(), ignored);
  }
}

}  // namespace

ExportResult export_run(const std::string& dir, const ExportOptions& options) {
  require(!options.out.empty(), "export: no output file");
  require(options.batch >= 0, "export: batch must be >= 0 (got {})", options.batch);
  require(!options.shield || options.format == ExportFormat::c,
          "export: --shield writes C code; it goes with --format c, not {}", to_string(options.format));
  require(options.shield || options.shield_margin == 0.0, "export: --margin is the C shield's; it goes with --shield");
  LoadedRun run = open_run(dir);
  require(run.policy.sac != nullptr,
          "run '{}' was trained by {}, whose policy is greedy on a value estimate over discrete "
          "actions: there is no network to export (export takes SAC runs)",
          dir, run.policy.algorithm);
  const controller::ExportedPolicy policy = controller::export_sac_policy(run.policy.sac->actor, run.env);
  ExportResult result;
  result.notes = run.notes;
  result.metadata = policy.metadata;
  result.flops = policy.network.flops();

  fs::path out(options.out);
  if (options.format == ExportFormat::c && out.extension() != ".c") out += ".c";
  make_parent(out);
  switch (options.format) {
    case ExportFormat::onnx:
      controller::write_onnx(policy, out.string(), controller::OnnxOptions{options.batch});
      result.files.push_back(out.string());
      break;
    case ExportFormat::polar:
      controller::write_text_file(out.string(), controller::to_polar(policy.network));
      result.files.push_back(out.string());
      break;
    case ExportFormat::verisig:
      controller::write_text_file(out.string(), controller::to_verisig_yaml(policy.network));
      result.files.push_back(out.string());
      break;
    case ExportFormat::c: {
      const std::string stem = out.stem().string();
      const std::string name = options.name.empty() ? stem : options.name;
      require(!options.name.empty() || controller::is_c_identifier(stem),
              "C export: the file name '{}' is not a C identifier; give the C prefix (--name)", stem);
      fs::path header = out;
      header.replace_extension(".h");
      shield::CShieldOptions shield_options;
      shield_options.clip_actions = run.env.config().clip_actions;
      shield_options.margin = options.shield_margin;
      const controller::CExport code = controller::with_header_file(
          options.shield ? shield::to_c_shield(policy, run.env.task(), name, shield_options)
                         : controller::to_c(policy, run.env.task(), name),
          header.filename().string());
      controller::write_text_file(out.string(), code.source);
      controller::write_text_file(header.string(), code.header);
      result.files.push_back(out.string());
      result.files.push_back(header.string());
      break;
    }
  }
  if (!options.verifier_files) return result;

  fs::path stem = out;
  stem.replace_extension();
  const task::Task& task = run.env.task();
  const int deadline = run.env.deadline();
  auto write = [&](const std::string& path, auto make) {
    std::string text;
    try {
      text = make();
    } catch (const InvalidArgument& e) {
      result.notes.push_back(fmt::format("{} not written: {}", path, e.what()));
      return false;
    }
    controller::write_text_file(path, text);
    result.files.push_back(path);
    return true;
  };
  // polar_tool reads the system file, which names POLAR's network: the export itself, or for the
  // other formats the same network in POLAR's format beside it.
  fs::path network = out;
  bool have_network = true;
  if (options.format != ExportFormat::polar) {
    network = stem.string() + ".polar.txt";
    have_network = write(network.string(), [&] { return controller::to_polar(policy.network); });
  }
  const std::string system = stem.string() + ".system.json";
  if (have_network) {
    write(system, [&] { return controller::polar_system_json(task, network.filename().string()); });
  } else {
    result.notes.push_back(fmt::format("{} not written: it would name a POLAR network, and there is none", system));
  }
  if (!policy.metadata.state_feedback()) {
    result.notes.push_back(fmt::format(
        "POLAR feeds its network the state alone; this policy takes {} inputs ('{}' observations): "
        "polar_tool needs a policy trained on plain observations",
        policy.metadata.inputs.size(), policy.metadata.observation));
  }
  const std::string spec = stem.string() + ".spec.json";
  if (write(spec, [&] { return controller::polar_specification_json(task, deadline); })) {
    for (const std::string& set : controller::polar_safe_set(task).left_out) {
      result.notes.push_back(fmt::format(
          "{}: POLAR's safe_set leaves out {} (its outside is no conjunction of constraints); "
          "check it on POLAR's flowpipe", spec, set));
    }
  }
  controller::PolarSettings settings;
  settings.output_filename = stem.filename().string();
  write(stem.string() + ".settings.json", [&] { return controller::polar_settings_json(task, settings); });
  write(stem.string() + ".problem.txt", [&] { return controller::verification_problem_text(task, deadline); });
  return result;
}

}  // namespace dsrl::run
