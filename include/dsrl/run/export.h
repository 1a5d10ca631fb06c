#pragma once
// What `dsrl export` writes from a run directory: the run's deterministic SAC policy as one network
// (controller::export_sac_policy: tanh of the actor's mean mapped to the action box, the
// observation's scaling folded into the first layer) in one of the formats of controller/onnx.h and
// controller/formats.h, and beside it what a closed-loop verifier needs besides the network:
//
//   STEM.system.json    POLAR's system file, naming the network (controller::polar_system_json)
//   STEM.spec.json      POLAR's specification file (controller::polar_specification_json)
//   STEM.settings.json  POLAR's settings file, the defaults of controller::PolarSettings
//   STEM.polar.txt      the network in POLAR's format, for formats other than polar (the system
//                       file names it; a polar export names itself)
//   STEM.problem.txt    the whole verification problem as text (controller::verification_problem_text)
//
// where STEM is the output file without its extension, so that `polar_tool STEM.system.json
// STEM.spec.json STEM.settings.json`, run in the output's folder, reads them as written. A file the
// task cannot give (no ODE form for POLAR's system file, no POLAR network for a policy with angle
// inputs) is left out with a note, as are the unsafe sets POLAR's safe set cannot hold.

#include <string>
#include <string_view>
#include <vector>

#include "dsrl/controller/sac_export.h"

namespace dsrl::run {

enum class ExportFormat { onnx, polar, c, verisig };
/// "onnx", "polar", "c", "verisig".
std::string to_string(ExportFormat format);
/// @throws InvalidArgument listing the valid names.
ExportFormat parse_export_format(std::string_view name);

struct ExportOptions {
  ExportFormat format = ExportFormat::onnx;
  /// The network's file. For c the source FILE.c; the header goes beside it as FILE.h (a name not
  /// ending in .c gets .c and .h appended).
  std::string out;
  /// onnx: the rows of the input and output, as controller::OnnxOptions::batch (0: symbolic).
  int batch = 1;
  /// c: the C prefix of NAME_act and the rest (default: the file's stem, if it is a C identifier).
  std::string name;
  /// Also write the verifier's files beside the network.
  bool verifier_files = true;
  /// c: write the deadline-safe shield with the network (shield::to_c_shield): the plant's step,
  /// the set tests, the observation and the shield's step rule, in the same NAME.c and NAME.h.
  bool shield = false;
  /// With shield: the shield judges with the sets moved by this margin (shield::CShieldOptions).
  double shield_margin = 0.0;
};

struct ExportResult {
  std::vector<std::string> files;  ///< the files written, the network's first
  std::vector<std::string> notes;  ///< one line each: the run's task notes, files left out and why
  controller::PolicyMetadata metadata;
  double flops = 0.0;  ///< of one evaluation of the network (controller::Network::flops)
};

/// Exports the policy of the run in `dir` (its own task copy and deadline).
/// @throws InvalidArgument for a run whose learner has no network (DGPQ), a task that cannot be
/// exported (discrete actions, angle features), an empty out, batch < 0, or a C prefix that is not
/// a C identifier, a shield asked for with another format than c, a task the C shield cannot take
/// (shield::to_c_shield); Error if a file cannot be written; what run::open_run throws.
ExportResult export_run(const std::string& dir, const ExportOptions& options);

}  // namespace dsrl::run
