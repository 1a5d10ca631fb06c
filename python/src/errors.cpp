// dsrl's errors as Python exceptions, and the argument conversions every binding shares.
//
//   dsrl.Error            (Exception)              dsrl::Error
//   dsrl.InvalidArgument  (dsrl.Error, ValueError) dsrl::InvalidArgument
//   dsrl.ParseError       (dsrl.Error, ValueError) dsrl::ParseError, with .line and .column
//
// The message is the C++ one, the same line the command line prints.

#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "common.h"
#include "dsrl/core/error.h"
#include "dsrl/task/registry.h"

namespace dsrl::python {
namespace {

PyObject* error_type = nullptr;
PyObject* invalid_argument_type = nullptr;
PyObject* parse_error_type = nullptr;

PyObject* new_exception(const char* name, PyObject* bases, const char* doc) {
  PyObject* type = PyErr_NewExceptionWithDoc(name, doc, bases, nullptr);
  if (type == nullptr) throw py::error_already_set();
  return type;
}

void raise_parse_error(const ParseError& e) {
  py::object exception = py::reinterpret_steal<py::object>(
      PyObject_CallFunction(parse_error_type, "s", e.what()));
  if (!exception) throw py::error_already_set();
  exception.attr("line") = e.line();
  exception.attr("column") = e.column();
  PyErr_SetObject(parse_error_type, exception.ptr());
}

}  // namespace

void bind_errors(py::module_& m) {
  error_type = new_exception("dsrl.Error", PyExc_Exception,
                             "Base of every error dsrl raises on purpose; the message is one line.");
  py::object bases = py::make_tuple(py::handle(error_type), py::handle(PyExc_ValueError));
  invalid_argument_type = new_exception(
      "dsrl.InvalidArgument", bases.ptr(),
      "An argument violates a documented precondition (a ValueError).");
  parse_error_type = new_exception(
      "dsrl.ParseError", bases.ptr(),
      "Text (a task file, a formula, a run's files) could not be read; .line and .column are "
      "1-based, 0 if unknown.");
  m.attr("Error") = py::handle(error_type);
  m.attr("InvalidArgument") = py::handle(invalid_argument_type);
  m.attr("ParseError") = py::handle(parse_error_type);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const ParseError& e) {
      raise_parse_error(e);
    } catch (const InvalidArgument& e) {
      PyErr_SetString(invalid_argument_type, e.what());
    } catch (const Error& e) {
      PyErr_SetString(error_type, e.what());
    }
  });
}

task::Task to_task(py::handle object) {
  if (py::isinstance<task::Task>(object)) return object.cast<const task::Task&>();
  if (py::isinstance<py::str>(object)) return task::load_task(object.cast<std::string>());
  if (py::hasattr(object, "__fspath__")) {
    const py::object path = py::module_::import("os").attr("fspath")(object);
    return task::load_task(path.cast<std::string>());
  }
  throw InvalidArgument(fmt::format(
      "task must be a dsrl.Task, a built-in task name or a path to a .toml file (got {})",
      py::str(py::type::of(object).attr("__name__")).cast<std::string>()));
}

std::uint64_t to_seed(py::handle object, const char* what) {
  if (!PyIndex_Check(object.ptr()) || PyBool_Check(object.ptr()))
    throw InvalidArgument(fmt::format("{} must be an integer in [0, 2^64)", what));
  const py::int_ value = py::reinterpret_steal<py::int_>(PyNumber_Index(object.ptr()));
  if (!value) throw py::error_already_set();
  const bool in_range = value >= py::int_(0) &&
                        value <= py::int_(std::numeric_limits<std::uint64_t>::max());
  if (!in_range) throw InvalidArgument(fmt::format("{} must be an integer in [0, 2^64)", what));
  return value.cast<std::uint64_t>();
}

std::string shape_text(const py::array& array) {
  std::string text = "(";
  for (py::ssize_t i = 0; i < array.ndim(); ++i)
    text += fmt::format("{}{}", i ? ", " : "", array.shape(i));
  return text + (array.ndim() == 1 ? ",)" : ")");
}

DoubleArray to_double_array(py::handle object, const std::string& error) {
  DoubleArray array;
  try {
    array = DoubleArray::ensure(object);
  } catch (const py::error_already_set&) {
  }
  if (!array) {
    PyErr_Clear();
    throw InvalidArgument(error);
  }
  return array;
}

Vector to_vector(py::handle object, const char* what, Eigen::Index size) {
  const DoubleArray array =
      to_double_array(object, fmt::format("{} must be an array of {} numbers", what, size));
  const bool fits = (array.ndim() == 1 && array.shape(0) == size) ||
                    (array.ndim() == 0 && size == 1);
  if (!fits)
    throw InvalidArgument(fmt::format("{} has shape {}, expected ({},)", what, shape_text(array),
                                      size));
  return Eigen::Map<const Vector>(array.data(), size);
}

py::array_t<double> to_numpy(const Vector& v) {
  py::array_t<double> out(v.size());
  std::copy(v.data(), v.data() + v.size(), out.mutable_data());
  return out;
}

std::optional<int> to_deadline(py::handle object) {
  if (object.is_none()) return std::nullopt;
  if (!PyIndex_Check(object.ptr()) || PyBool_Check(object.ptr()))
    throw InvalidArgument("deadline must be None or an integer >= 1");
  const py::int_ value = py::reinterpret_steal<py::int_>(PyNumber_Index(object.ptr()));
  if (!value) throw py::error_already_set();
  if (value < py::int_(1) || value > py::int_(std::numeric_limits<int>::max()))
    throw InvalidArgument(fmt::format("deadline must be >= 1 (got {})",
                                      py::repr(value).cast<std::string>()));
  return value.cast<int>();
}

env::EnvConfig to_env_config(const std::string& reward, const std::string& observation,
                             py::handle deadline, py::dict reward_params) {
  env::EnvConfig config;
  config.reward = reward::parse_reward_kind(reward);
  config.observation = env::parse_observation_kind(observation);
  config.deadline = to_deadline(deadline);
  for (const auto& [key, value] : reward_params) {
    const std::string name = py::str(key).cast<std::string>();
    double* field = name == "reach_reward"    ? &config.reward_parameters.reach_reward
                    : name == "fail_reward"   ? &config.reward_parameters.fail_reward
                    : name == "unsafe_weight" ? &config.reward_parameters.unsafe_weight
                    : name == "unsafe_margin" ? &config.reward_parameters.unsafe_margin
                                              : nullptr;
    if (field == nullptr)
      throw InvalidArgument(fmt::format(
          "unknown option '{}' (reward parameters: reach_reward, fail_reward, unsafe_weight, "
          "unsafe_margin)",
          name));
    if (!PyFloat_Check(value.ptr()) && !PyLong_Check(value.ptr()) &&
        !py::isinstance(value, py::module_::import("numpy").attr("number")))
      throw InvalidArgument(fmt::format("{} must be a number", name));
    *field = value.cast<double>();
    if (!std::isfinite(*field)) throw InvalidArgument(fmt::format("{} must be finite", name));
  }
  return config;
}

std::optional<Box> to_observation_scale(py::handle scale, Eigen::Index state_dim) {
  if (scale.is_none()) return std::nullopt;
  require(py::isinstance<py::tuple>(scale) && py::len(scale) == 2,
          "observation_scale must be a dsrl.Policy or a (low, high) pair");
  const py::tuple bounds = scale.cast<py::tuple>();
  return Box(to_vector(bounds[0], "observation_scale: low", state_dim),
             to_vector(bounds[1], "observation_scale: high", state_dim), "observation_scale");
}

py::object to_python(const nlohmann::json& j) {
  switch (j.type()) {
    case nlohmann::json::value_t::null: return py::none();
    case nlohmann::json::value_t::boolean: return py::bool_(j.get<bool>());
    case nlohmann::json::value_t::number_integer: return py::int_(j.get<std::int64_t>());
    case nlohmann::json::value_t::number_unsigned: return py::int_(j.get<std::uint64_t>());
    case nlohmann::json::value_t::number_float: return py::float_(j.get<double>());
    case nlohmann::json::value_t::string: return py::str(j.get<std::string>());
    case nlohmann::json::value_t::array: {
      py::list out;
      for (const auto& v : j) out.append(to_python(v));
      return out;
    }
    case nlohmann::json::value_t::object: {
      py::dict out;
      for (const auto& [k, v] : j.items()) out[py::str(k)] = to_python(v);
      return out;
    }
    default: return py::none();
  }
}

}  // namespace dsrl::python
