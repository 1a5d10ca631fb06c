#pragma once
// Shared pieces of the Python bindings: argument conversion (tasks, seeds, arrays, environment
// options) and the registration functions of each part of the module. Every conversion checks
// its input and throws dsrl::InvalidArgument (a Python dsrl.InvalidArgument, a ValueError) with
// one line naming the argument, so nothing a caller passes reaches a DSRL_ASSERT.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "dsrl/core/sets.h"
#include "dsrl/env/env.h"
#include "dsrl/task/task.h"

namespace dsrl::python {

namespace py = pybind11;

/// A dsrl.Task, a built-in task name, or a path (str or os.PathLike) to a TOML task file.
task::Task to_task(py::handle object);

/// A seed: a Python integer in [0, 2^64). `what` names the argument in the message.
std::uint64_t to_seed(py::handle object, const char* what);

using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// `object` as a contiguous float64 array (converted where numpy can).
/// @throws InvalidArgument(error) if numpy cannot read it as numbers.
DoubleArray to_double_array(py::handle object, const std::string& error);

/// A finite-or-not double vector of `size` entries from anything numpy reads as one (a 0-d value
/// counts as one entry). @throws InvalidArgument naming `what` and the shape.
Vector to_vector(py::handle object, const char* what, Eigen::Index size);

/// A contiguous float64 copy of a vector as a numpy array.
py::array_t<double> to_numpy(const Vector& v);

/// The environment options every function that builds an Env takes (make_env, VecEnv, evaluate).
/// `reward_params` holds reach_reward, fail_reward, unsafe_weight, unsafe_margin; any other key
/// is an error naming it.
env::EnvConfig to_env_config(const std::string& reward, const std::string& observation,
                             py::handle deadline, py::dict reward_params);

/// `scale` (None or a (low, high) pair, what dsrl.Env takes as observation_scale) as the box the
/// state is scaled by (env::EnvConfig::observation_scale) on a task of `state_dim` states.
/// @throws InvalidArgument if it is neither, or the bounds do not make a box of that dimension.
std::optional<Box> to_observation_scale(py::handle scale, Eigen::Index state_dim);

/// An optional int >= 1 from None or an int.
std::optional<int> to_deadline(py::handle object);

/// "(2, 3)" for an array's shape, for messages.
std::string shape_text(const py::array& array);

void bind_errors(py::module_& m);
void bind_tasks(py::module_& m);
void bind_envs(py::module_& m);
void bind_vec_env(py::module_& m);
void bind_policies(py::module_& m);
void bind_stl(py::module_& m);

/// A JSON value as the Python value it reads as (null as None, objects as dicts).
py::object to_python(const nlohmann::json& j);

}  // namespace dsrl::python
