// Policies, evaluation, the P* bracket and training:
//   dsrl.Policy          a C++ policy: a trained run's (load_policy) or an ONNX network's (load_onnx)
//   dsrl.evaluate        eval::evaluate with a dsrl.Policy or any Python callable on observations
//   dsrl.optimal         eval::optimal_bracket
//   dsrl.train           run::train (the Python layer turns a dict into the config's fields)
//
// A Python callable is called from the evaluation loop, which runs with the GIL released: the
// callback takes the GIL for the call and gives it back (one thread only).

#include <fmt/format.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>

#include "common.h"
#include "dsrl/controller/network_policy.h"
#include "dsrl/controller/onnx.h"
#include "dsrl/controller/sac_export.h"
#include "dsrl/core/error.h"
#include "dsrl/core/toml.h"
#include "dsrl/eval/evaluate.h"
#include "dsrl/eval/record.h"
#include "dsrl/eval/optimal.h"
#include "dsrl/experiment/paper/presets.h"
#include "dsrl/run/controller.h"
#include "dsrl/run/loaded_run.h"
#include "dsrl/run/progress.h"
#include "dsrl/run/train.h"
#include "dsrl/shield/shielded_episodes.h"
#include "dsrl/task/registry.h"

namespace dsrl::python {
namespace {

py::object optional_step(const std::optional<int>& k) {
  return k ? py::object(py::int_(*k)) : py::object(py::none());
}

/// eval::episode_json's record, with the return up to the reach and the outcome's name.
py::dict episode_dict(const env::EpisodeSummary& s) {
  py::dict d = to_python(eval::episode_json(s));
  d["return_to_reach"] = s.return_to_reach;
  d["outcome"] = eval::outcome_name(eval::classify(s));
  return d;
}

/// A Python callable on a (batch, observation_dim) float64 array, returning (batch, action_dim)
/// actions ((batch,) for one input or discrete indices). Holds the callable borrowed: the caller
/// of evaluate keeps it alive, and no reference count changes without the GIL.
class PythonPolicy final : public env::Policy {
 public:
  PythonPolicy(py::handle callable, bool discrete) : callable_(callable), discrete_(discrete) {}

  void act(const Eigen::Ref<const Matrix>& observations, Eigen::Ref<Matrix> actions) override {
    py::gil_scoped_acquire gil;
    const py::ssize_t batch = observations.cols(), d = observations.rows();
    py::array_t<double> in({batch, d});
    for (py::ssize_t j = 0; j < batch; ++j)
      std::copy_n(observations.col(j).data(), d, in.mutable_data(j, 0));
    const py::object out = callable_(in);
    const DoubleArray a =
        to_double_array(out, "evaluate: the policy must return an array of numbers");
    const py::ssize_t m = actions.rows();
    const bool fits = (a.ndim() == 2 && a.shape(0) == batch && a.shape(1) == m) ||
                      (a.ndim() == 1 && a.shape(0) == batch && m == 1);
    if (!fits)
      throw InvalidArgument(fmt::format(
          "evaluate: the policy returned shape {} for {} observations; expected ({}, {}){}",
          shape_text(a), batch, batch, m, m == 1 ? fmt::format(" or ({},)", batch) : ""));
    for (py::ssize_t j = 0; j < batch; ++j)
      for (py::ssize_t i = 0; i < m; ++i) {
        const double v = a.data()[j * m + i];
        if (discrete_)
          require(std::isfinite(v) && v == std::round(v),
                  "evaluate: the policy returned {} for a discrete action; expected an index", v);
        actions(i, j) = v;
      }
  }

 private:
  py::handle callable_;
  bool discrete_;
};

/// dsrl.Policy: a policy that runs in C++, with what it knows about the environment it acts in.
struct PolicyHandle {
  std::string kind;  ///< the learner of a run (run::agent_names()) or "onnx"
  env::PolicyFactory factory;
  int observation_dim = 0;
  int action_rows = 0;  ///< action_dim, or 1 for discrete indices
  bool discrete = false;
  std::optional<task::Task> task;
  std::optional<std::string> reward, observation;
  std::optional<int> deadline;
  std::optional<reward::RewardParameters> reward_parameters;
  /// A run's input map: the box its state inputs are scaled by (env::EnvConfig::observation_scale).
  std::optional<Box> observation_scale;
  std::string source;
  std::shared_ptr<const run::Controller> controller;  ///< a run's, with its parameters
  std::unique_ptr<env::Policy> instance;  ///< for __call__

  py::object call(py::handle observations) {
    const DoubleArray a =
        to_double_array(observations, "policy: observations must be an array of numbers");
    const bool single = a.ndim() == 1;
    if (!((single && a.shape(0) == observation_dim) ||
          (a.ndim() == 2 && a.shape(1) == observation_dim)))
      throw InvalidArgument(fmt::format(
          "policy: observations have shape {}, expected (batch, {}) or ({},)", shape_text(a),
          observation_dim, observation_dim));
    const py::ssize_t batch = single ? 1 : a.shape(0);
    for (py::ssize_t k = 0; k < batch * observation_dim; ++k)
      require(std::isfinite(a.data()[k]), "policy: observations must be finite");
    if (!instance) instance = factory();
    Matrix actions(action_rows, batch);
    if (batch > 0) {
      const Eigen::Map<const Matrix> obs(a.data(), observation_dim, batch);
      py::gil_scoped_release release;
      instance->act(obs, actions);
    }
    if (discrete) {
      py::array_t<std::int64_t> out(batch);
      for (py::ssize_t j = 0; j < batch; ++j)
        out.mutable_at(j) = static_cast<std::int64_t>(std::lround(actions(0, j)));
      if (single) return py::int_(out.at(0));
      return out;
    }
    if (single) return to_numpy(actions.col(0));
    py::array_t<double> out({batch, static_cast<py::ssize_t>(action_rows)});
    std::copy_n(actions.data(), actions.size(), out.mutable_data());
    return out;
  }
};

PolicyHandle load_policy(const std::string& dir, py::handle task, py::handle deadline) {
  std::optional<std::string> override_task;
  if (!task.is_none()) {
    if (!py::isinstance<py::str>(task) && !py::hasattr(task, "__fspath__"))
      throw InvalidArgument("load_policy: task must be a built-in task name or a .toml path");
    override_task = py::str(py::module_::import("os").attr("fspath")(task)).cast<std::string>();
  }
  run::ControllerSpec spec;
  spec.run = dir;
  spec.task = override_task;
  spec.deadline = to_deadline(deadline);
  auto controller = std::make_shared<const run::Controller>(run::open_controller(spec));
  const env::Env& env = controller->env;
  PolicyHandle h;
  h.kind = controller->algorithm;
  h.factory = controller->policy;
  h.observation_dim = env.observation_dim();
  h.discrete = env.discrete_actions();
  h.action_rows = h.discrete ? 1 : env.action_dim();
  h.task = env.task();
  h.reward = reward::to_string(env.config().reward);
  h.observation = env::to_string(env.config().observation);
  h.deadline = env.deadline();
  h.reward_parameters = env.config().reward_parameters;
  h.observation_scale = env.observation_scale();
  h.source = dir;
  h.controller = std::move(controller);
  return h;
}

PolicyHandle load_onnx(const std::string& path, py::handle task_object, py::handle inputs_object,
                       const std::string& precision) {
  controller::ImportedController imported = controller::read_onnx(path);
  const bool exported_by_dsrl = imported.has_dsrl_metadata();
  const std::string inputs = inputs_object.is_none()
                                 ? (exported_by_dsrl ? "exported" : "observation")
                                 : inputs_object.cast<std::string>();
  require(inputs == "exported" || inputs == "observation",
          "load_onnx: inputs must be 'exported' or 'observation' (got '{}')", inputs);
  const controller::Precision arithmetic = controller::parse_precision(precision, "load_onnx");
  PolicyHandle h;
  h.kind = "onnx";
  h.source = path;
  if (!task_object.is_none()) h.task = to_task(task_object);
  if (exported_by_dsrl) {
    const controller::PolicyMetadata meta =
        controller::parse_metadata_properties(imported.metadata);
    h.observation = meta.observation;
    h.reward = meta.reward;
    h.deadline = meta.deadline;
    reward::RewardParameters p;
    p.reach_reward = meta.reach_reward;
    p.fail_reward = meta.fail_reward;
    h.reward_parameters = p;
  }
  const int network_inputs = imported.network.input_size();
  controller::InputMap map;
  map.observation_dim = network_inputs;
  if (inputs == "exported") {
    require(h.task.has_value(),
            "load_onnx: {} takes the state unscaled (docs/EXPORT.md); pass task= so that the "
            "observation's scaling can be undone (or inputs='observation')",
            path);
    const task::Task& t = *h.task;
    require(network_inputs >= t.state_dim(),
            "load_onnx: {} has {} inputs, fewer than task '{}''s {} states", path, network_inputs,
            t.name(), t.state_dim());
    // An angle is one input and two observation entries (its cos and sin).
    map = controller::controller_input_map(
        t, t.observation_box(), network_inputs + static_cast<int>(t.features().angles.size()));
    // As the command line reads a controller without dsrl's metadata.
    if (!h.observation) h.observation = controller::observation_without_metadata(network_inputs, t);
  }
  auto network = std::make_shared<const controller::Network>(std::move(imported.network));
  h.observation_dim = static_cast<int>(map.observation_dim);
  h.action_rows = network->output_size();
  h.factory = controller::network_policy(network, std::move(map), arithmetic);
  return h;
}

eval::IntervalMethod interval_method(const std::string& name) {
  return eval::parse_interval_method(name);
}

/// The shield of evaluate's shield options ({"shield": bool, "budget": str or None, "search": bool,
/// "margin": float}), none when "shield" is false.
std::optional<shield::ShieldConfig> shield_config(const py::dict& o) {
  const bool on = o.contains("shield") && o["shield"].cast<bool>();
  const bool others = (o.contains("budget") && !o["budget"].is_none()) ||
                      (o.contains("margin") && o["margin"].cast<double>() != 0.0) ||
                      (o.contains("search") && !o["search"].cast<bool>());
  require(on || !others, "evaluate: shield_budget, shield_search and margin go with shield=True");
  if (!on) return std::nullopt;
  shield::ShieldConfig c;
  if (o.contains("budget") && !o["budget"].is_none()) c.step_budget = shield::parse_budget(o["budget"].cast<std::string>());
  if (o.contains("search")) c.search = o["search"].cast<bool>();
  if (o.contains("margin")) c.margin = o["margin"].cast<double>();
  return c;
}

/// {"disturbance": "W" or "W,P" or None}, drawn from the evaluation's seed.
std::optional<shield::Disturbance> shield_disturbance(const py::dict& o, std::uint64_t seed) {
  if (!o.contains("disturbance") || o["disturbance"].is_none()) return std::nullopt;
  return shield::parse_disturbance(py::str(o["disturbance"]).cast<std::string>(), seed);
}

py::dict evaluate(py::handle policy, py::handle task_object, int points, py::handle seed_object,
                  py::handle obs_object, py::handle reward_object, py::handle deadline_object,
                  int threads, double confidence, const std::string& interval, bool episodes,
                  py::dict reward_params, py::dict shield_options) {
  PolicyHandle* handle =
      py::isinstance<PolicyHandle>(policy) ? &policy.cast<PolicyHandle&>() : nullptr;
  if (handle == nullptr && !PyCallable_Check(policy.ptr()))
    throw InvalidArgument("evaluate: policy must be a dsrl.Policy or a callable on observations");
  std::optional<task::Task> task;
  if (!task_object.is_none()) {
    task = to_task(task_object);
  } else if (handle != nullptr && handle->task) {
    task = *handle->task;
  }
  require(task.has_value(), "evaluate: no task given");
  auto pick = [&](py::handle given, const std::optional<std::string>& from_policy,
                  const char* fallback) {
    if (!given.is_none()) return given.cast<std::string>();
    if (handle != nullptr && from_policy) return *from_policy;
    return std::string(fallback);
  };
  // Defaults as dsrl train's (a run's policy brings its own).
  const run::RunConfig defaults;
  const std::string obs = pick(obs_object, handle ? handle->observation : std::nullopt,
                               defaults.obs.c_str());
  const std::string reward = pick(reward_object, handle ? handle->reward : std::nullopt,
                                  defaults.reward.c_str());
  env::EnvConfig config = to_env_config(reward, obs, deadline_object, reward_params);
  if (deadline_object.is_none() && handle != nullptr && handle->deadline)
    config.deadline = handle->deadline;
  if (reward_params.empty() && handle != nullptr && handle->reward_parameters)
    config.reward_parameters = *handle->reward_parameters;
  // A run's policy scales its inputs as it was trained to, whatever task it is evaluated on.
  if (handle != nullptr && handle->observation_scale)
    config.observation_scale = *handle->observation_scale;
  const env::Env prototype(*task, config);

  eval::EvaluationConfig ec;
  ec.points = points;
  ec.seed = seed_object.is_none() ? 0 : to_seed(seed_object, "evaluate: seed");
  ec.threads = threads;
  ec.confidence = confidence;
  ec.interval = interval_method(interval);
  ec.keep_episodes = episodes;
  require(points >= 1, "evaluate: points must be >= 1 (got {})", points);

  env::PolicyFactory factory;
  if (handle != nullptr) {
    const int rows = prototype.discrete_actions() ? 1 : prototype.action_dim();
    require(handle->observation_dim == prototype.observation_dim() && handle->action_rows == rows &&
                handle->discrete == prototype.discrete_actions(),
            "evaluate: the policy ({}) takes {} inputs and gives {} {}; the environment ({}, obs "
            "'{}') gives {} and takes {}",
            handle->source, handle->observation_dim, handle->action_rows,
            handle->discrete ? "indices" : "actions", prototype.task().name(), obs,
            prototype.observation_dim(), rows);
    factory = handle->factory;
  } else {
    require(threads == 1, "evaluate: a Python policy runs on one thread (threads must be 1, got {})",
            threads);
    const py::handle callable = policy;
    const bool discrete = prototype.discrete_actions();
    factory = [callable, discrete]() { return std::make_unique<PythonPolicy>(callable, discrete); };
  }
  eval::EvaluationResult result;
  nlohmann::json shielded;
  {
    const std::optional<shield::ShieldConfig> sc = shield_config(shield_options);
    const std::optional<shield::Disturbance> disturbance = shield_disturbance(shield_options, ec.seed);
    py::gil_scoped_release release;
    result = eval::evaluate(prototype, factory, ec);
    if (sc || disturbance) {
      eval::EvaluationConfig plain = ec;
      plain.keep_episodes = false;
      shielded = shield::shield_record(prototype, factory, eval::evaluation_states(prototype.task(), ec.points, ec.seed),
                                       sc ? &*sc : nullptr, plain, disturbance ? &*disturbance : nullptr);
    }
  }
  py::dict out = to_python(run::to_json(result, ec));
  if (!shielded.is_null())
    for (const auto& [k, v] : shielded.items()) out[py::str(k)] = to_python(v);
  out["task"] = prototype.task().name();
  out["obs"] = obs;
  out["reward"] = reward;
  out["deadline_safe"] = result.deadline_safe;
  out["reached"] = result.reached;
  out["collided"] = result.collided;
  out["failed"] = result.failed;
  out["missed"] = result.missed;
  out["mean_return_to_reach"] = result.mean_return_to_reach;
  if (episodes) {
    py::list list;
    for (const env::EpisodeSummary& e : result.episodes) list.append(episode_dict(e));
    out["episodes"] = list;
  }
  return out;
}

py::dict optimal(py::handle task_object, py::handle deadline, int points, py::handle seed,
                 int threads, std::optional<int> max_iterations, std::optional<int> max_starts,
                 py::handle max_seconds, bool per_point) {
  const task::Task task = to_task(task_object);
  eval::OptimalConfig config;
  config.deadline = to_deadline(deadline);
  config.points = points;
  config.seed = seed.is_none() ? 0 : to_seed(seed, "optimal: seed");
  config.threads = threads;
  // None: eval::SearchBudget's defaults, as dsrl optimal's.
  if (max_iterations) config.budget.max_iterations = *max_iterations;
  if (max_starts) config.budget.max_starts = *max_starts;
  if (!max_seconds.is_none()) {
    const double s = max_seconds.cast<double>();
    require(s > 0.0, "optimal: max_seconds must be > 0 (got {})", s);
    config.budget.max_seconds = s;
  }
  eval::OptimalResult r;
  {
    py::gil_scoped_release release;
    r = eval::optimal_bracket(task, config);
  }
  py::dict out = to_python(eval::to_json(r));
  out["seed"] = config.seed;
  if (per_point) {
    py::list list;
    for (const eval::PointResult& p : r.per_point) {
      py::dict d;
      d["initial_state"] = to_numpy(p.initial_state);
      d["status"] = eval::to_string(p.status);
      d["reach_step"] = optional_step(p.reach_step);
      py::array_t<double> actions(
          {static_cast<py::ssize_t>(p.actions.size()),
           static_cast<py::ssize_t>(p.actions.empty() ? task.plant().action_dim()
                                                      : p.actions.front().size())});
      for (std::size_t k = 0; k < p.actions.size(); ++k)
        std::copy_n(p.actions[k].data(), p.actions[k].size(),
                    actions.mutable_data(static_cast<py::ssize_t>(k), 0));
      d["actions"] = actions;
      list.append(d);
    }
    out["per_point"] = list;
  }
  return out;
}

/// Stops training (at a step, so the run can be resumed) when Python has a pending signal
/// (Ctrl-C), checked every 256 steps.
class InterruptCheck final : public agent::Callback {
 public:
  bool on_step(agent::Learner& /*learner*/) override {
    if (++steps_ % 256 != 0) return true;
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) {
      interrupted_ = true;
      return false;
    }
    return true;
  }
  bool interrupted() const { return interrupted_; }

 private:
  std::int64_t steps_ = 0;
  bool interrupted_ = false;
};

using Fields = std::vector<std::pair<std::string, std::string>>;

/// A Python value as the TOML text run::set_field reads, strings written by core::toml_string.
std::string toml_value(const std::string& key, py::handle value) {
  const py::module_ numpy = py::module_::import("numpy");
  if (py::isinstance<py::bool_>(value) || py::isinstance(value, numpy.attr("bool_")))
    return value.cast<bool>() ? "true" : "false";
  if (py::isinstance<py::int_>(value) || py::isinstance(value, numpy.attr("integer")))
    return std::to_string(value.cast<std::int64_t>());
  if (py::isinstance<py::float_>(value) || py::isinstance(value, numpy.attr("floating"))) {
    const double x = value.cast<double>();
    if (std::isnan(x)) return "nan";
    if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
    // Shortest text that reads back to x, with a point or an exponent so TOML reads a float.
    std::string text = fmt::format("{}", x);
    if (text.find_first_of(".e") == std::string::npos) text += ".0";
    return text;
  }
  if (py::isinstance<task::Task>(value)) {
    const task::Task& t = value.cast<const task::Task&>();
    const std::vector<std::string> names = task::builtin_task_names();
    if (std::find(names.begin(), names.end(), t.name()) != names.end()) return toml_string(t.name());
    throw InvalidArgument(fmt::format(
        "train: '{}' is a task built from text; give its .toml path (or a built-in name)", key));
  }
  if (py::hasattr(value, "__fspath__") || py::isinstance<py::str>(value))
    return toml_string(py::str(py::module_::import("os").attr("fspath")(value)).cast<std::string>());
  if (py::isinstance<py::list>(value) || py::isinstance<py::tuple>(value) ||
      py::isinstance(value, numpy.attr("ndarray"))) {
    std::string text = "[";
    for (const py::handle item : value) {
      if (text.size() > 1) text += ", ";
      text += toml_value(key, item);
    }
    return text + "]";
  }
  throw InvalidArgument(fmt::format(
      "train: the value of '{}' ({}) is not a number, string, bool or list", key,
      py::str(py::type::of(value).attr("__name__")).cast<std::string>()));
}

Fields toml_fields(const std::vector<std::pair<std::string, py::object>>& values) {
  Fields fields;
  for (const auto& [name, value] : values) fields.emplace_back(name, toml_value(name, value));
  return fields;
}

/// As `dsrl train` builds it: the config file, then the preset for the task the fields name,
/// then the fields.
run::RunConfig make_config(py::handle path, const Fields& fields, const std::string& preset) {
  run::RunConfig config;
  if (!path.is_none())
    config = run::read_config_file(py::str(py::module_::import("os").attr("fspath")(path)));
  if (!preset.empty()) {
    run::RunConfig with_fields = config;
    for (const auto& [name, value] : fields) run::set_field(with_fields, name, value);
    config.task = with_fields.task;
    experiment::apply_preset(preset, config);
  }
  for (const auto& [name, value] : fields) run::set_field(config, name, value);
  return config;
}

py::dict train(py::handle path, const std::vector<std::pair<std::string, py::object>>& values,
               const std::string& preset, const std::string& out, bool resume, bool overwrite,
               py::handle progress) {
  const run::RunConfig config = make_config(path, toml_fields(values), preset);
  require(!config.task.empty(), "train: the configuration names no task (give 'task')");
  run::TrainOptions options;
  options.resume = resume;
  options.overwrite = overwrite;
  options.progress_line = progress.is_none() ? -1 : (progress.cast<bool>() ? 1 : 0);
  InterruptCheck check;
  options.callback = &check;
  run::TrainSummary s;
  {
    py::gil_scoped_release release;
    s = run::train(config, run::RunDirectory(out), options);
  }
  if (check.interrupted()) throw py::error_already_set();
  // dsrl train --json's summary, with whether the callback stopped it and the metrics by name.
  py::dict d = to_python(run::to_json(s));
  d["stopped"] = s.stopped;
  py::dict metrics;
  for (const auto& [name, value] : s.metrics) metrics[py::str(name)] = value;
  d["metrics"] = metrics;
  return d;
}

py::dict evaluate_run(const std::string& dir, int points, py::handle seed, bool write,
                      double confidence, const std::string& interval) {
  eval::EvaluationConfig ec;
  ec.points = points;
  ec.seed = seed.is_none() ? 0 : to_seed(seed, "evaluate: seed");
  ec.confidence = confidence;
  ec.interval = interval_method(interval);
  nlohmann::json record;
  {
    py::gil_scoped_release release;
    record = run::evaluate_run(dir, ec, write).record;
  }
  return to_python(record);
}

py::tuple read_progress(const std::string& dir) {
  const run::ProgressTable table = run::read_progress(run::RunDirectory(dir).progress_path());
  const py::ssize_t rows = static_cast<py::ssize_t>(table.rows.size());
  py::dict columns;
  for (std::size_t c = 0; c < table.columns.size(); ++c) {
    py::array_t<double> column(rows);
    for (py::ssize_t r = 0; r < rows; ++r) column.mutable_at(r) = table.rows[r][c];
    columns[py::str(table.columns[c])] = column;
  }
  return py::make_tuple(table.columns, columns);
}

}  // namespace

void bind_policies(py::module_& m) {
  py::class_<PolicyHandle>(m, "Policy",
                           "A policy that runs in C++ (dsrl.load_policy, dsrl.load_onnx): call it "
                           "on a (batch, observation_dim) array, or pass it to dsrl.evaluate.")
      .def("__call__", &PolicyHandle::call, py::arg("observations"))
      .def_readonly("kind", &PolicyHandle::kind, "'sac', 'dgpq' or 'onnx'.")
      .def_readonly("observation_dim", &PolicyHandle::observation_dim)
      .def_property_readonly("action_dim",
                             [](const PolicyHandle& h) { return h.discrete ? 0 : h.action_rows; })
      .def_readonly("discrete_actions", &PolicyHandle::discrete)
      .def_readonly("task", &PolicyHandle::task, "The task it was trained on (None if unknown).")
      .def_readonly("reward", &PolicyHandle::reward)
      .def_readonly("obs", &PolicyHandle::observation)
      .def_readonly("deadline", &PolicyHandle::deadline)
      .def_readonly("source", &PolicyHandle::source, "The run directory or ONNX file.")
      .def_property_readonly(
          "observation_scale",
          [](const PolicyHandle& h) -> py::object {
            if (!h.observation_scale) return py::none();
            return py::make_tuple(to_numpy(h.observation_scale->low()),
                                  to_numpy(h.observation_scale->high()));
          },
          "A run's input map: (low, high) of the box its state inputs are scaled by (None for an "
          "ONNX network); dsrl.Env(..., observation_scale=policy) observes with it.")
      .def("__repr__", [](const PolicyHandle& h) {
        return fmt::format("Policy({} from '{}', {} inputs)", h.kind, h.source, h.observation_dim);
      });

  m.def("load_policy", &load_policy, py::arg("run_dir"), py::arg("task") = py::none(),
        py::arg("deadline") = py::none());
  m.def("load_onnx", &load_onnx, py::arg("path"), py::arg("task") = py::none(),
        py::arg("inputs") = py::none(), py::arg("precision") = "float32");
  m.def("evaluate", &evaluate, py::arg("policy"), py::arg("task"), py::arg("points"),
        py::arg("seed"), py::arg("obs"), py::arg("reward"), py::arg("deadline"),
        py::arg("threads"), py::arg("confidence"), py::arg("interval"), py::arg("episodes"),
        py::arg("reward_params"), py::arg("shield_options") = py::dict());
  m.def("optimal", &optimal, py::arg("task"), py::arg("deadline"), py::arg("points"),
        py::arg("seed"), py::arg("threads"), py::arg("max_iterations"), py::arg("max_starts"),
        py::arg("max_seconds"), py::arg("per_point"));
  m.def("train", &train, py::arg("config_path"), py::arg("fields"), py::arg("preset"), py::arg("out"),
        py::arg("resume"), py::arg("overwrite"), py::arg("progress"));
  m.def("config_toml",
        [](py::handle path, const std::vector<std::pair<std::string, py::object>>& values,
           const std::string& preset) {
          return run::to_toml(make_config(path, toml_fields(values), preset));
        },
        py::arg("config_path"), py::arg("fields"), py::arg("preset"));
  m.def("field_names", &run::field_names);
  m.def("run_config_toml",
        [](const std::string& dir) { return run::to_toml(run::RunDirectory(dir).read_config()); },
        py::arg("run_dir"));
  m.def("evaluate_run", &evaluate_run, py::arg("run_dir"), py::arg("points"), py::arg("seed"),
        py::arg("write"), py::arg("confidence"), py::arg("interval"));
  m.def("read_progress", &read_progress, py::arg("run_dir"));
}

}  // namespace dsrl::python
