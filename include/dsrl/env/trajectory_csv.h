#pragma once
// Closed-loop trajectories as a CSV file that carries its task, so that a plot (dsrl plot
// --trajectories) can draw the task's sets without being told which task it was.
//
// The file starts with lines beginning with '#' (gnuplot skips them; pandas reads the rest with
// comment='#', numpy.genfromtxt by default): a description, then the task as TOML, one line each
// after "# ". Then the header
//
//   trajectory,step,x1..xn,u1..um,reward,in_target,in_unsafe,outside_limits
//
// and one row per state s_k of each trajectory: its label (the evaluation state's index, the
// episode's number), k, the state, the plant input a_k applied at s_k (empty on the last state),
// the reward r_k paid on reaching s_k (empty at k = 0 and where no episode paid one), and the marks
// of s_k as 0 or 1. When a shield acted on some trajectory (Trajectory::intervened), a last column
// `intervened` says per row whether a_k was the shield's fallback (0 or 1; empty on the last state).
// Numbers are written so that they read back as the same double ("nan", "inf"
// for states that are not finite).

#include <iosfwd>
#include <span>
#include <string>
#include <vector>

#include "dsrl/env/rollout.h"
#include "dsrl/task/task.h"

namespace dsrl::env {

/// Writes the trajectories (labels[i] labels trajectories[i]) of `task`; `description` goes on the
/// first comment line.
/// @throws InvalidArgument if there is no trajectory, labels and trajectories differ in number, or
/// a trajectory does not fit the task (state or input sizes, more rewards than steps, marks).
void write_trajectories_csv(std::ostream& out, const task::Task& task,
                            std::span<const Trajectory> trajectories, std::span<const int> labels,
                            const std::string& description = "dsrl trajectories");

/// Writes the file at path. @throws Error if it cannot be written; as write_trajectories_csv.
void write_trajectories_csv_file(const std::string& path, const task::Task& task,
                                 std::span<const Trajectory> trajectories,
                                 std::span<const int> labels,
                                 const std::string& description = "dsrl trajectories");

/// What a trajectories file holds.
struct TrajectoryFile {
  task::Task task;
  std::vector<int> labels;
  std::vector<Trajectory> trajectories;  ///< in file order, one per label
};

/// Reads what write_trajectories_csv wrote.
/// @throws ParseError naming the file and the line if it is not such a file (no task, a header
/// that does not fit the task, a malformed number, steps out of order); with input_file_problem's
/// line if it cannot be opened.
TrajectoryFile read_trajectories_csv(const std::string& path);

}  // namespace dsrl::env
