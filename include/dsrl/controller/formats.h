#pragma once
// Text network formats of the closed-loop verifiers, and a dependency-free C99 controller.
//
// POLAR (POLAR_Tool, JuliaReach's ClosedLoopReachability): one value per line — inputs, outputs,
// hidden layer count, each hidden width, one activation per layer (ReLU, tanh, sigmoid, Affine),
// then per layer and per neuron its incoming weights followed by its bias, then an offset and a
// scale: the controller output is scale * (y - offset). An output map that is the same affine map
// on every output goes into offset and scale; any other is written as one more Affine layer (with
// offset 0 and scale 1).
//
// Verisig / CORA YAML: `activations: {1: ReLU, 2: Tanh, 3: Linear}`, then `offsets:` (one list per
// layer) and `weights:` (per layer the rows, out x in). An output map becomes a last Linear layer.
//
// C: NAME.h / NAME.c with `void NAME_act(const float obs[NAME_OBS_DIM], float act[NAME_ACT_DIM])`,
// the weights as static const float arrays, fixed loop bounds, no allocation, no global written,
// only tanhf and expf from libm. For a policy on time, rmdp or rmdp-compact observations also an
// episode struct and NAME_reset / NAME_control / NAME_advance, which keep the time left, the
// balance or reward history and the reached flag, so that an embedded loop needs only the state.

#include <string>
#include <string_view>

#include "dsrl/controller/network.h"
#include "dsrl/controller/sac_export.h"
#include "dsrl/task/task.h"

namespace dsrl::controller {

/// The network in POLAR's format.
std::string to_polar(const Network& network);
/// The network in Verisig's YAML (what CORA's readYMLNetwork reads).
std::string to_verisig_yaml(const Network& network);

struct CExport {
  std::string name;    ///< the C prefix; the files are NAME.h and NAME.c
  std::string header;  ///< NAME.h
  std::string source;  ///< NAME.c
  double flops = 0.0;  ///< of one NAME_act call (Network::flops)
  bool has_episode = false;  ///< NAME_reset / NAME_control / NAME_advance were generated
};

/// True for letters, digits and '_', not starting with a digit.
bool is_c_identifier(std::string_view name);

/// NAME_act for the network. @throws InvalidArgument if name is not a C identifier.
CExport to_c(const Network& network, std::string_view name);
/// NAME_act for the policy and, unless its observation is plain, the episode functions. The
/// balance and reward history follow the reward rule: ds and ds-pac are computed; rewards without
/// a balance give 0 on rmdp-compact; on rmdp the history of pbrs and episodic is computed. d(s)
/// and the reached flag take the target in every form (ball, box with infinite bounds,
/// half-space, union) as core/sets.h defines them.
/// @throws InvalidArgument if name is not a C identifier, task is not the policy's (state size,
/// name), or the observation is rmdp with a reward whose history the C code cannot compute
/// (distance, stl, native): the message says what the embedded loop would have to supply.
CExport to_c(const ExportedPolicy& policy, const task::Task& task, std::string_view name);

/// The C statements of dsrl's reward r_t for the transition to a state at step t where the
/// policy's observation reads it: the balance of ds and ds-pac (rmdp, rmdp-compact) and the history
/// of pbrs and episodic (rmdp); empty otherwise. They use `EPISODE->balance` and
/// `EPISODE->previous_distance` of the episode struct `episode` points to, and the locals t, T, d
/// (d(s) of the new state), in_target, first_reach, reached_before and r, which they set.
/// reach_threshold is the target's (ds-pac's mu). @throws InvalidArgument for an unknown
/// observation or reward name in the metadata.
std::string c_reward_rule(const PolicyMetadata& metadata, double reach_threshold, std::string_view episode);

/// The same code with the source's #include naming `header_file` instead of NAME.h, for files
/// named apart from their C prefix. @throws InvalidArgument if header_file is empty or holds '"'.
CExport with_header_file(CExport code, std::string_view header_file);

/// Writes text to path. @throws Error if it cannot be written.
void write_text_file(const std::string& path, std::string_view text);
/// Writes DIR/NAME.h and DIR/NAME.c. @throws Error if a file cannot be written.
void write_c(const CExport& code, const std::string& directory);

}  // namespace dsrl::controller
