#pragma once
// Options that eval, rollout and simulate share for the controller they put in the closed loop:
// a run's policy (--run) or an ONNX controller (--controller), and whether actions are clipped.

#include <CLI/CLI.hpp>
#include <memory>
#include <optional>
#include <string>

#include "dsrl/run/controller.h"

namespace dsrl::cli {

struct ControllerOptions {
  std::string run, controller;
  std::optional<std::string> task, observation, reward;
  std::optional<int> deadline;
  std::string clip;

  run::ControllerSpec spec() const {
    run::ControllerSpec s;
    s.run = run;
    s.onnx = controller;
    s.task = task;
    s.observation = observation;
    s.reward = reward;
    s.deadline = deadline;
    s.clip = clip == "on";
    return s;
  }
};

/// --controller FILE.onnx and --clip on|off (default `clip_default`, "on" or "off", with `why`).
inline void add_controller_options(CLI::App* cmd, const std::shared_ptr<ControllerOptions>& o,
                                   const std::string& clip_default, const std::string& why) {
  cmd->add_option("--controller", o->controller,
                  "ONNX controller (feed-forward: Gemm, MatMul, Add, Mul, Relu, Tanh, Sigmoid, "
                  "Identity, Flatten) instead of a run; needs --task. Its input is the observation "
                  "with the state unscaled: the file's dsrl metadata names it, else --obs (plain)");
  o->clip = clip_default;
  cmd->add_option("--clip", o->clip,
                  "on: clip actions to the task's box before the plant; off: apply them as given "
                  "(default " + clip_default + ": " + why + ")")
      ->check(CLI::IsMember({"on", "off"}));
}

}  // namespace dsrl::cli
