#include "dsrl/task/registry.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <charconv>
#include <filesystem>
#include <numbers>

#include "dsrl/core/error.h"
#include "dsrl/task/toml.h"

namespace dsrl::task {

namespace {

using std::numbers::pi;

Vector v(std::initializer_list<double> values) { return make_vector(values); }

// DC motor position (J=0.01, b=0.1, K=0.01, R=1, L=0.5), state (theta, omega, current), input voltage.
std::unique_ptr<plant::Plant> dc_motor(double dt) {
  constexpr double J = 0.01, b = 0.1, K = 0.01, R = 1.0, L = 0.5;
  Matrix A(3, 3);
  A << 0, 1, 0, 0, -b / J, K / J, 0, -K / L, -R / L;
  Matrix B(3, 1);
  B << 0, 0, 1 / L;
  return std::make_unique<plant::LinearPlant>(A, B, dt, plant::LinearPlant::Time::continuous);
}

Task dcmotor() {
  TaskDefinition d;
  d.name = "dcmotor";
  d.description = "DC motor position, reach-avoid: turn the shaft to pi/2 within T steps, avoiding pi/4";
  d.plant = dc_motor(0.1);
  d.actions = ActionSpace::box(v({-10}), v({10}));
  d.initial.emplace(v({0, -1, -10}), v({pi, 1, 10}), "initial");
  d.target.emplace(Ball(v({pi / 2, 0, 0}), 0.5, "target"));
  d.unsafe.emplace_back(Ball(v({pi / 4, 0, 0}), 0.2, "unsafe"));
  d.deadline = 15;
  d.deadlines = {15, 20, 30};
  return Task(std::move(d));
}

Task dcmotor_discrete() {
  TaskDefinition d;
  d.name = "dcmotor-discrete";
  d.description = "DC motor position with six voltages, dt 0.05 (the paper's PAC case study)";
  d.plant = dc_motor(0.05);
  d.actions = ActionSpace::discrete({v({-5}), v({-2}), v({-1}), v({1}), v({2}), v({5})});
  d.initial.emplace(v({0, -1, -1}), v({pi, 1, 1}), "initial");
  d.target.emplace(Ball(v({pi / 2, 0, 0}), 0.5, "target"));
  d.unsafe.emplace_back(Ball(v({pi / 4, 0, 0}), 0.2, "unsafe"));
  d.deadline = 100;
  return Task(std::move(d));
}

Task attitude(bool with_unsafe) {
  TaskDefinition d;
  d.name = with_unsafe ? "attitude" : "attitude-reach";
  d.description = with_unsafe
                      ? "ARCH-COMP rigid-body attitude control, reach-avoid (6 states, 3 torques)"
                      : "ARCH-COMP rigid-body attitude control, reach only (6 states, 3 torques)";
  d.plant = std::make_unique<plant::AttitudePlant>(0.1, 4);
  d.actions = ActionSpace::box(Vector::Constant(3, -2), Vector::Constant(3, 2));
  d.initial.emplace(Vector::Constant(6, -1), Vector::Constant(6, 1), "initial");
  d.target.emplace(Ball(Vector::Zero(6), 0.8, "target"));
  if (with_unsafe) d.unsafe.emplace_back(Ball(v({0, 0, 0.2, 0, 0, 0}), 0.3, "unsafe"));
  d.deadline = 15;
  d.deadlines = {15, 20, 30};
  // The dynamics escape to infinity in finite time; leaving this box ends an episode as a failure.
  d.state_limit.emplace(Vector::Constant(6, -10), Vector::Constant(6, 10), "limits");
  return Task(std::move(d));
}

Task chain(int length) {
  TaskDefinition d;
  d.name = length == 3 ? "chain" : fmt::format("chain:{}", length);
  d.description = fmt::format(
      "the paper's chain MDP (Fig. 2/3): states 0..{}, actions stay/next, reach the last state", length);
  d.plant = std::make_unique<plant::ChainPlant>(length);
  d.actions = ActionSpace::discrete({v({0}), v({1})});
  d.initial.emplace(v({0}), v({0}), "initial");
  d.target.emplace(Box(v({static_cast<double>(length)}), v({static_cast<double>(length)}), "target"));
  d.deadline = length + 2;
  return Task(std::move(d));
}

Task pendulum() {
  TaskDefinition d;
  d.name = "pendulum";
  d.description = "Gymnasium Pendulum-v1: swing up and balance (reward 'native'; 200-step episodes)";
  d.plant = std::make_unique<plant::PendulumPlant>();
  d.actions = ActionSpace::box(v({-2}), v({2}));
  d.initial.emplace(v({-pi, -1}), v({pi, 1}), "initial");
  d.target.emplace(Ball(v({0, 0}), 0.3, "target"));
  d.deadline = 200;
  d.features.angles = {0};
  d.features.scale = false;  // Gymnasium's observation: (cos theta, sin theta, theta_dot)
  return Task(std::move(d));
}

}  // namespace

std::vector<std::string> builtin_task_names() {
  return {"dcmotor", "dcmotor-discrete", "attitude", "attitude-reach", "chain", "pendulum"};
}

Task builtin_task(std::string_view name) {
  if (name == "dcmotor") return dcmotor();
  if (name == "dcmotor-discrete") return dcmotor_discrete();
  if (name == "attitude") return attitude(true);
  if (name == "attitude-reach") return attitude(false);
  if (name == "pendulum") return pendulum();
  if (name == "chain") return chain(3);
  if (name.starts_with("chain:")) {
    const std::string_view digits = name.substr(6);
    int length = 0;
    const auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), length);
    require(ec == std::errc() && ptr == digits.data() + digits.size() && length >= 1,
            fmt::format("task '{}': the chain length must be a whole number >= 1", name));
    return chain(length);
  }
  throw InvalidArgument(fmt::format("unknown task '{}' (built-in tasks: {}, chain:N; or a .toml file)",
                                    name, fmt::join(builtin_task_names(), ", ")));
}

Task load_task(std::string_view name_or_path) {
  const std::string text(name_or_path);
  std::error_code ignored;
  if (text.ends_with(".toml") || std::filesystem::is_regular_file(text, ignored)) {
    return task_from_toml_file(text);
  }
  const std::vector<std::string> names = builtin_task_names();
  const bool builtin = text.starts_with("chain:") || std::find(names.begin(), names.end(), text) != names.end();
  // A directory given for a task file says so, rather than "unknown task".
  if (!builtin && std::filesystem::is_directory(text, ignored)) {
    throw InvalidArgument(fmt::format("task file '{}' is a directory: give a .toml task file or a built-in task ({})",
                                      text, fmt::join(names, ", ")));
  }
  return builtin_task(text);
}

}  // namespace dsrl::task
