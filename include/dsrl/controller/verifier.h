#pragma once
// What a closed-loop verifier needs beyond the network: the plant, the initial set, the target,
// the unsafe sets, the control period and the deadline — as the three JSON files POLAR's polar_tool
// reads (system, specification, settings; the system file names the network file) and as a
// plain-text description.

#include <string>
#include <string_view>
#include <vector>

#include "dsrl/task/task.h"

namespace dsrl::controller {

/// POLAR's system file, as POLAR_Tool's System reader takes it (polar_tool's first argument):
/// {"dynamics": {"state_name_list": [x1..xn], "control_name_list": [u1..um], "ode_list": [one
/// right-hand side per state, in x1..xn, u1..um], "control_stepsize": dt}, "neural_network":
/// network_file}. POLAR opens network_file as written, relative to the folder it runs in.
/// @throws InvalidArgument for a plant with no ODE form (pendulum, chain, a discrete-time linear
/// plant), naming the plant, or an empty network_file.
std::string polar_system_json(const task::Task& task, std::string_view network_file);

/// The task's safety as POLAR's safe set: constraints "g" each meaning g(x) <= 0, all of which a
/// safe state satisfies. The complement of an unsafe ball ||x - c|| <= r is one constraint
/// (r^2 - ||x - c||^2 <= 0), of a half-space a.x <= b one (b - a.x <= 0), of a box with a single
/// finite face one; a union's members each give theirs; the state limit gives one constraint per
/// finite bound. The outside of a box with two or more finite faces is a union of half-spaces,
/// which no conjunction of constraints expresses: such a set is listed in `left_out` instead.
/// Each boundary is closed on both sides (dsrl's unsafe sets are closed, POLAR's constraints too).
struct PolarSafeSet {
  std::vector<std::string> constraints;
  /// One line per unsafe set that the constraints do not hold ("unsafe set 2: box [...]").
  std::vector<std::string> left_out;
};
PolarSafeSet polar_safe_set(const task::Task& task);

/// POLAR's specification file, as POLAR_Tool's Specification reader takes it (polar_tool's second
/// argument): {"init": ["lo:hi", ...], "time_steps": deadline, "safe_set": [constraints]} with the
/// constraints of polar_safe_set; plus dsrl's keys, which POLAR does not read: "safe_set_leaves_out"
/// (polar_safe_set's left_out), "target" and "unsafe_sets", each set as {"box": ["lo:hi", ...]}
/// (infinite bounds written "-inf" / "inf"), {"ball": {"center", "radius"}}, {"half_space": {"a",
/// "b"}} (a.x <= b) or {"union": [sets]}; "state_limit", "spec" (STL) and "dt".
/// @throws InvalidArgument if deadline < 1.
std::string polar_specification_json(const task::Task& task, int deadline);

/// The settings of POLAR's reachability analysis (polar_tool's third argument). The defaults are
/// the values of POLAR_Tool's own examples (attitude control, ACC): a place to start, not tuned
/// for any task.
struct PolarSettings {
  int taylor_order = 4;
  int bernstein_order = 4;
  int partition_num = 100;
  std::string neuron_approx_type = "Mix";  ///< Berns, Taylor or Mix
  std::string remainder_type = "Symbolic";  ///< Concrete or Symbolic
  double cutoff_threshold = 1e-7;
  /// Flow*'s time step inside one control period; 0: dt / 10.
  double flowpipe_stepsize = 0.0;
  int symbolic_queue_size = 100;
  /// The two variables of POLAR's flowpipe plot; empty: x1 and x2 (x1 and u1 for one state).
  std::vector<std::string> output_dimension;
  /// The plot's file name (POLAR writes it to ../outputs/ from where it runs); empty: the task's name.
  std::string output_filename;
};

/// {"POLAR_setting": {"taylor_order", "bernstein_order", "partition_num", "neuron_approx_type",
/// "remainder_type"}, "flowstar_setting": {"cutoff_threshold", "flowpipe_stepsize",
/// "symbolic_queue_size"}, "output_setting": {"output_dimension", "output_filename"}}, as
/// POLAR_Tool's PolarSetting reader takes it.
/// @throws InvalidArgument if an order, the partition count or the queue size is < 1, a type is
/// not one POLAR knows, the step size or threshold is negative or not finite, or an output
/// dimension names no state or control variable.
std::string polar_settings_json(const task::Task& task, const PolarSettings& settings = {});

/// The whole verification problem as text a person reads: dynamics (ODE right-hand sides, or the
/// matrices A, B and their zero-order-hold discretisation Ad, Bd), action box, initial set, target,
/// unsafe sets (each form described: ball, box with its infinite bounds, half-space, union), state
/// limit, dt, T and the STL spec.
/// @throws InvalidArgument if deadline < 1.
std::string verification_problem_text(const task::Task& task, int deadline);

}  // namespace dsrl::controller
