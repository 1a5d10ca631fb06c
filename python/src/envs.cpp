// dsrl._dsrl.EnvCore: one environment with its own generator, stepped from Python. The Python
// class dsrl.Env (Gymnasium's API) wraps it.
//
// Seeding follows `dsrl rollout --seed S`: reset(seed=S) reseeds the generator with S and draws
// s_0 from the initial box; sample_action() draws from the same generator, exactly as
// env::RandomPolicy does; reset() without a seed continues the stream. So a random-policy episode
// sequence here is the command line's, step for step.

#include <fmt/format.h>

#include <random>

#include "common.h"
#include "dsrl/core/error.h"
#include "dsrl/env/policy.h"
#include "dsrl/env/rollout.h"
#include "dsrl/eval/evaluate.h"
#include "dsrl/eval/record.h"

namespace dsrl::python {
namespace {

/// A discrete action from an int, a numpy integer, or an integer array of one entry.
int to_action_index(py::handle action, int count) {
  py::handle value = action;
  py::object item;
  if (py::isinstance<py::array>(action)) {
    const py::array array = py::reinterpret_borrow<py::array>(action);
    if (array.size() != 1 || array.ndim() > 1)
      throw InvalidArgument(fmt::format(
          "step: a discrete action is one index, got an array of shape {}", shape_text(array)));
    if (array.dtype().kind() != 'i' && array.dtype().kind() != 'u')
      throw InvalidArgument("step: a discrete action must be an integer index");
    item = array.attr("item")();
    value = item;
  }
  if (!PyIndex_Check(value.ptr()) || PyBool_Check(value.ptr()))
    throw InvalidArgument("step: a discrete action must be an integer index");
  const py::int_ index = py::reinterpret_steal<py::int_>(PyNumber_Index(value.ptr()));
  if (!index) throw py::error_already_set();
  if (index < py::int_(0) || index >= py::int_(count))
    throw InvalidArgument(fmt::format("step: action index {} is out of range [0, {})",
                                      py::repr(index).cast<std::string>(), count));
  return index.cast<int>();
}

std::uint64_t entropy_seed() {
  std::random_device device;
  return (static_cast<std::uint64_t>(device()) << 32) ^ device();
}

class EnvCore {
 public:
  EnvCore(task::Task task, env::EnvConfig config)
      : env_(std::move(task), std::move(config)),
        action_(env_.discrete_actions() ? 1 : env_.action_dim(), 1),
        observation_(env_.observation_dim(), 1) {}
  EnvCore(const EnvCore&) = delete;
  EnvCore& operator=(const EnvCore&) = delete;

  const env::Env& env() const { return env_; }

  py::tuple reset(py::handle seed, py::handle state) {
    if (!seed.is_none()) {
      rng_.reseed(to_seed(seed, "reset: seed"));
      seeded_ = true;
    } else if (!seeded_) {
      rng_.reseed(entropy_seed());
      seeded_ = true;
    }
    if (state.is_none()) {
      env_.reset(rng_);
    } else {
      env_.reset(to_vector(state, "reset: options['state']", env_.task().state_dim()));
    }
    return py::make_tuple(to_numpy(env_.observation()), info(false));
  }

  py::tuple step(py::handle action) {
    env::StepResult r;
    if (env_.discrete_actions()) {
      r = env_.step(to_action_index(action, env_.num_actions()));
    } else {
      r = env_.step(to_vector(action, "step: action", env_.action_dim()));
    }
    return py::make_tuple(to_numpy(env_.observation()), r.reward, r.terminated, r.truncated,
                          info(r.done()));
  }

  /// One uniform action from the environment's generator (what env::RandomPolicy draws).
  py::object sample_action() {
    if (!seeded_) {
      rng_.reseed(entropy_seed());
      seeded_ = true;
    }
    env::RandomPolicy policy(env_.task().actions(), rng_);
    policy.act(observation_, action_);
    if (env_.discrete_actions()) return py::int_(static_cast<long long>(action_(0, 0)));
    return to_numpy(action_.col(0));
  }

  py::dict info(bool done) const {
    const env::EpisodeSummary& s = env_.summary();
    py::dict d;
    d["t"] = env_.t();
    d["state"] = to_numpy(env_.state());
    d["reached"] = env_.reached();
    d["collided"] = s.collision_step.has_value();
    d["failed"] = s.failure_step.has_value();
    d["deadline_safe"] = s.deadline_safe;
    d["balance"] = env_.balance();
    if (done) {
      d["outcome"] = eval::outcome_name(eval::classify(s));
      d["is_success"] = s.deadline_safe;
      d["episode_return"] = s.episode_return;
    }
    return d;
  }

  py::dict summary() const {
    const env::EpisodeSummary& s = env_.summary();
    py::dict d = to_python(eval::episode_json(s));
    d["return_to_reach"] = s.return_to_reach;
    d["done"] = env_.episode_done();
    return d;
  }

 private:
  env::Env env_;
  Rng rng_;
  bool seeded_ = false;
  Matrix action_, observation_;  // one column, for sample_action
};

}  // namespace

void bind_envs(py::module_& m) {
  py::class_<EnvCore>(m, "EnvCore", "One environment (use dsrl.make_env).")
      .def(py::init([](py::handle task, const std::string& reward, const std::string& obs,
                       py::handle deadline, py::dict reward_params, py::handle scale) {
             env::EnvConfig config = to_env_config(reward, obs, deadline, reward_params);
             task::Task t = to_task(task);
             config.observation_scale = to_observation_scale(scale, t.state_dim());
             return std::make_unique<EnvCore>(std::move(t), config);
           }),
           py::arg("task"), py::arg("reward"), py::arg("obs"), py::arg("deadline"),
           py::arg("reward_params"), py::arg("observation_scale") = py::none())
      .def("reset", &EnvCore::reset, py::arg("seed"), py::arg("state"))
      .def("step", &EnvCore::step, py::arg("action"))
      .def("sample_action", &EnvCore::sample_action)
      .def("summary", &EnvCore::summary)
      .def_property_readonly("task", [](const EnvCore& e) { return e.env().task(); })
      .def_property_readonly("deadline", [](const EnvCore& e) { return e.env().deadline(); })
      .def_property_readonly("observation_dim",
                             [](const EnvCore& e) { return e.env().observation_dim(); })
      .def_property_readonly("action_dim", [](const EnvCore& e) { return e.env().action_dim(); })
      .def_property_readonly("num_actions", [](const EnvCore& e) { return e.env().num_actions(); })
      .def_property_readonly("discrete_actions",
                             [](const EnvCore& e) { return e.env().discrete_actions(); })
      .def_property_readonly("action_low",
                             [](const EnvCore& e) { return to_numpy(e.env().action_low()); })
      .def_property_readonly("action_high",
                             [](const EnvCore& e) { return to_numpy(e.env().action_high()); })
      .def_property_readonly("reward",
                             [](const EnvCore& e) { return reward::to_string(e.env().config().reward); })
      .def_property_readonly("obs", [](const EnvCore& e) {
        return env::to_string(e.env().config().observation);
      })
      .def_property_readonly("reward_params",
                             [](const EnvCore& e) {
                               const auto& p = e.env().config().reward_parameters;
                               py::dict d;
                               d["reach_reward"] = p.reach_reward;
                               d["fail_reward"] = p.fail_reward;
                               d["unsafe_weight"] = p.unsafe_weight;
                               d["unsafe_margin"] = p.unsafe_margin;
                               return d;
                             })
      .def_property_readonly("gamma", [](const EnvCore& e) { return e.env().default_gamma(); })
      .def_property_readonly("t", [](const EnvCore& e) { return e.env().t(); })
      .def_property_readonly("state", [](const EnvCore& e) { return to_numpy(e.env().state()); })
      .def_property_readonly("observation",
                             [](const EnvCore& e) { return to_numpy(e.env().observation()); })
      .def_property_readonly("episode_done",
                             [](const EnvCore& e) { return e.env().episode_done(); });
}

}  // namespace dsrl::python
