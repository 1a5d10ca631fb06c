// dsrl._dsrl.VecEnvCore: n environments stepped together in C++ with automatic resets, in the
// conventions of Stable-Baselines3's VecEnv (dsrl.VecEnv wraps it).
//
// Outputs are written into preallocated buffers that numpy arrays view without copying. There
// are two sets of buffers, used in turn, so the arrays a step returns stay valid through the next
// step (what SB3's algorithms need: they keep the previous observations and dones while they
// take the next step) and are overwritten by the step after that. The per-step infos are copied
// into a small VecInfos object that builds each environment's dict when it is first read.
//
// Environment i has its own generator. reset(seeds) reseeds it with seeds[i]; automatic resets
// and sample_actions() continue its stream, so environment i of a VecEnv seeded with S + i plays
// exactly the episodes of a single dsrl.Env reset with seed S + i (and of `dsrl rollout --seed
// S + i` under random actions).

#include <fmt/format.h>

#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "common.h"
#include "dsrl/core/error.h"
#include "dsrl/env/policy.h"

namespace dsrl::python {
namespace {

/// What a step's infos say about one environment (after the step, before an automatic reset).
struct EnvInfo {
  double balance = 0.0;
  double episode_return = 0.0;
  int t = 0;
  int terminal_row = -1;  ///< row of its final observation in VecInfos::terminal, -1 if not done
  bool reached = false, collided = false, failed = false, deadline_safe = false;
  bool time_limit_truncated = false;
};

/// Interned dictionary keys, made once.
struct InfoKeys {
  py::str t{"t"}, reached{"reached"}, collided{"collided"}, failed{"failed"},
      deadline_safe{"deadline_safe"}, balance{"balance"}, truncated{"TimeLimit.truncated"},
      terminal{"terminal_observation"}, outcome{"outcome"}, success{"is_success"},
      episode{"episode"}, r{"r"}, l{"l"};
  py::str deadline_safe_name{"deadline-safe"}, collision{"collision"}, failure{"failure"},
      miss{"miss"};
};
InfoKeys& keys() {
  static InfoKeys* k = new InfoKeys();  // never destroyed: outlives the interpreter's teardown
  return *k;
}

/// The infos of one step: a sequence of n dicts, each built on first access and then kept (so
/// changes to it persist, as SB3's wrappers expect of a list).
class VecInfos {
 public:
  VecInfos(int n, int observation_dim)
      : observation_dim_(observation_dim), info_(static_cast<std::size_t>(n)) {}

  std::vector<EnvInfo>& info() { return info_; }
  std::vector<double>& terminal() { return terminal_; }

  int size() const { return static_cast<int>(info_.size()); }

  py::object get(py::ssize_t index) {
    const py::ssize_t n = size();
    if (index < 0) index += n;
    if (index < 0 || index >= n) throw py::index_error("VecInfos index out of range");
    if (cache_.empty()) cache_.resize(info_.size());
    py::object& slot = cache_[static_cast<std::size_t>(index)];
    if (!slot) slot = build(info_[static_cast<std::size_t>(index)]);
    return slot;
  }

  void set(py::ssize_t index, py::object value) {
    const py::ssize_t n = size();
    if (index < 0) index += n;
    if (index < 0 || index >= n) throw py::index_error("VecInfos index out of range");
    if (cache_.empty()) cache_.resize(info_.size());
    cache_[static_cast<std::size_t>(index)] = std::move(value);
  }

  py::list slice(const py::slice& s) {
    py::ssize_t start, stop, step, count;
    if (!s.compute(size(), &start, &stop, &step, &count)) throw py::error_already_set();
    py::list out;
    for (py::ssize_t k = 0; k < count; ++k) out.append(get(start + k * step));
    return out;
  }

  py::list all() {
    py::list out;
    for (int i = 0; i < size(); ++i) out.append(get(i));
    return out;
  }

 private:
  py::dict build(const EnvInfo& e) const {
    const InfoKeys& k = keys();
    py::dict d;
    d[k.t] = py::int_(e.t);
    d[k.reached] = py::bool_(e.reached);
    d[k.collided] = py::bool_(e.collided);
    d[k.failed] = py::bool_(e.failed);
    d[k.deadline_safe] = py::bool_(e.deadline_safe);
    d[k.balance] = py::float_(e.balance);
    d[k.truncated] = py::bool_(e.time_limit_truncated);
    if (e.terminal_row >= 0) {
      py::array_t<double> final_observation(observation_dim_);
      std::copy_n(terminal_.data() + static_cast<std::size_t>(e.terminal_row) * observation_dim_,
                  observation_dim_, final_observation.mutable_data());
      d[k.terminal] = final_observation;
      d[k.outcome] = e.deadline_safe ? k.deadline_safe_name
                     : e.collided    ? k.collision
                     : e.failed      ? k.failure
                                     : k.miss;
      d[k.success] = py::bool_(e.deadline_safe);
      py::dict episode;
      episode[k.r] = py::float_(e.episode_return);
      episode[k.l] = py::int_(e.t);
      d[k.episode] = episode;
    }
    return d;
  }

  int observation_dim_;
  std::vector<EnvInfo> info_;
  std::vector<double> terminal_;   ///< final observations of the environments that ended, by row
  std::vector<py::object> cache_;  ///< the dicts built so far
};

/// The buffers numpy views; shared with the arrays (through a capsule) so that an array outlives
/// the VecEnv that wrote it without a reference cycle between them.
struct Buffers {
  Buffers(int n, int observation_dim, int action_rows)
      : actions(static_cast<std::size_t>(n) * action_rows),
        action_indices(static_cast<std::size_t>(n)) {
    for (int k = 0; k < 2; ++k) {
      observations[k].assign(static_cast<std::size_t>(n) * observation_dim, 0.0);
      rewards[k].assign(static_cast<std::size_t>(n), 0.0);
      dones[k].reset(new bool[static_cast<std::size_t>(n)]());
      terminated[k].reset(new bool[static_cast<std::size_t>(n)]());
      truncated[k].reset(new bool[static_cast<std::size_t>(n)]());
    }
  }
  std::vector<double> observations[2], rewards[2];
  std::unique_ptr<bool[]> dones[2], terminated[2], truncated[2];
  std::vector<double> actions;                ///< sample_actions() of a continuous task
  std::vector<std::int64_t> action_indices;   ///< sample_actions() of a discrete task
};

/// Where step() reads its actions from: float64, float32 or integer data, row i for env i.
struct ActionInput {
  const double* f64 = nullptr;
  const float* f32 = nullptr;
  const std::int64_t* i64 = nullptr;
  py::array keep;  ///< holds the data alive (a converted copy if the input was not usable)
};

std::uint64_t entropy_seed() {
  std::random_device device;
  return (static_cast<std::uint64_t>(device()) << 32) ^ device();
}

class VecEnvCore {
 public:
  VecEnvCore(const task::Task& task, const env::EnvConfig& config, int n) {
    require(n >= 1 && n <= 1'000'000, "VecEnv: n must be in 1..1000000 (got {})", n);
    definition_ = std::make_shared<const env::EnvDefinition>(task, config);
    n_ = n;
    observation_dim_ = definition_->observation_dim();
    discrete_ = definition_->discrete_actions();
    action_dim_ = definition_->action_dim();
    envs_.assign(static_cast<std::size_t>(n), env::Env(definition_));
    rngs_.resize(static_cast<std::size_t>(n));
    buffers_ = std::make_shared<Buffers>(n, observation_dim_, discrete_ ? 1 : action_dim_);
    action_column_.resize(discrete_ ? 1 : action_dim_, 1);
    observation_column_.resize(observation_dim_, 1);
    action_scratch_.resize(action_dim_);
    make_views();
  }

  int n() const { return n_; }
  /// What every environment plays (they share it).
  const env::EnvDefinition& definition() const { return *definition_; }

  /// Starts every environment; seeds: None (continue each stream; fresh entropy the first time)
  /// or a sequence of n seeds. Returns the observations.
  py::object reset(py::handle seeds) {
    Guard guard(busy_);
    if (!seeds.is_none()) {
      const py::sequence list = py::reinterpret_borrow<py::sequence>(seeds);
      require(static_cast<int>(py::len(list)) == n_, "VecEnv.reset: {} seeds for {} environments",
              py::len(list), n_);
      for (int i = 0; i < n_; ++i) rngs_[i].reseed(to_seed(list[i], "VecEnv.reset: seed"));
      seeded_ = true;
    } else if (!seeded_) {
      for (Rng& rng : rngs_) rng.reseed(entropy_seed());
      seeded_ = true;
    }
    const int k = 1 - current_;
    Buffers& b = *buffers_;
    for (int i = 0; i < n_; ++i) {
      envs_[i].reset(rngs_[i]);
      write_observation(i, b.observations[k].data());
      b.rewards[k][i] = 0.0;
      b.dones[k][i] = b.terminated[k][i] = b.truncated[k][i] = false;
    }
    current_ = k;
    started_ = true;
    broken_ = false;
    return observations_[k];
  }

  /// Steps every environment with row i of `actions`; returns (obs, rewards, dones, infos).
  py::tuple step(py::handle actions) {
    Guard guard(busy_);
    require(started_, "VecEnv.step: call reset() first");
    require(!broken_, "VecEnv.step: an earlier step failed part-way; call reset()");
    ActionInput input = read_actions(actions);
    auto infos = std::make_unique<VecInfos>(n_, observation_dim_);
    const int k = 1 - current_;
    {
      py::gil_scoped_release release;
      check_actions(input);
      broken_ = true;  // until every environment has stepped
      step_all(input, k, *infos);
      broken_ = false;
    }
    current_ = k;
    return py::make_tuple(observations_[k], rewards_[k], dones_[k],
                          py::cast(std::move(infos)));
  }

  /// A uniform action per environment from its own generator (env::RandomPolicy's draws), into
  /// a buffer that the next call overwrites: (n, action_dim) float64, or (n,) int64 indices.
  py::object sample_actions() {
    Guard guard(busy_);
    if (!seeded_) {
      for (Rng& rng : rngs_) rng.reseed(entropy_seed());
      seeded_ = true;
    }
    const task::ActionSpace& space = definition().task().actions();
    Buffers& b = *buffers_;
    for (int i = 0; i < n_; ++i) {
      env::RandomPolicy policy(space, rngs_[i]);
      if (discrete_) {
        policy.act(observation_column_, action_column_);
        b.action_indices[i] = static_cast<std::int64_t>(action_column_(0, 0));
      } else {
        Eigen::Map<Matrix> row(b.actions.data() + static_cast<std::size_t>(i) * action_dim_,
                               action_dim_, 1);
        policy.act(observation_column_, row);
      }
    }
    return discrete_ ? sampled_indices_ : sampled_actions_;
  }

  py::object observations() const { return observations_[current_]; }
  py::object rewards() const { return rewards_[current_]; }
  py::object dones() const { return dones_[current_]; }
  py::object terminated() const { return terminated_[current_]; }
  py::object truncated() const { return truncated_[current_]; }
  py::array_t<double> states() const {
    py::array_t<double> out({n_, definition().task().state_dim()});
    for (int i = 0; i < n_; ++i)
      std::copy_n(envs_[i].state().data(), envs_[i].state().size(), out.mutable_data(i, 0));
    return out;
  }

 private:
  /// Refuses a second call while one is stepping (another thread: the GIL is released then).
  struct Guard {
    explicit Guard(bool& busy) : busy_(busy) {
      if (busy_) throw Error("VecEnv: already being stepped (from another thread)");
      busy_ = true;
    }
    ~Guard() { busy_ = false; }
    Guard(const Guard&) = delete;
    Guard& operator=(const Guard&) = delete;
    bool& busy_;
  };

  void make_views() {
    py::capsule owner(new std::shared_ptr<Buffers>(buffers_),
                      [](void* p) { delete static_cast<std::shared_ptr<Buffers>*>(p); });
    Buffers& b = *buffers_;
    const py::ssize_t n = n_, d = observation_dim_;
    for (int k = 0; k < 2; ++k) {
      observations_[k] = py::array_t<double>({n, d}, {d * py::ssize_t(sizeof(double)),
                                                      py::ssize_t(sizeof(double))},
                                             b.observations[k].data(), owner);
      rewards_[k] = py::array_t<double>({n}, {py::ssize_t(sizeof(double))}, b.rewards[k].data(),
                                        owner);
      dones_[k] = py::array_t<bool>({n}, {py::ssize_t(1)}, b.dones[k].get(), owner);
      terminated_[k] = py::array_t<bool>({n}, {py::ssize_t(1)}, b.terminated[k].get(), owner);
      truncated_[k] = py::array_t<bool>({n}, {py::ssize_t(1)}, b.truncated[k].get(), owner);
    }
    const py::ssize_t m = action_dim_;
    sampled_actions_ = py::array_t<double>(
        {n, m}, {m * py::ssize_t(sizeof(double)), py::ssize_t(sizeof(double))}, b.actions.data(),
        owner);
    sampled_indices_ = py::array_t<std::int64_t>({n}, {py::ssize_t(sizeof(std::int64_t))},
                                                 b.action_indices.data(), owner);
  }

  ActionInput read_actions(py::handle object) {
    ActionInput in;
    if (!py::isinstance<py::array>(object)) {
      py::object converted;
      try {
        converted = py::module_::import("numpy").attr("asarray")(object);
      } catch (const py::error_already_set&) {
        throw InvalidArgument("VecEnv.step: actions must be an array of numbers");
      }
      return read_actions(converted);
    }
    py::array array = py::reinterpret_borrow<py::array>(object);
    const char kind = array.dtype().kind();
    if (discrete_) {
      const bool fits = (array.ndim() == 1 && array.shape(0) == n_) ||
                        (array.ndim() == 2 && array.shape(0) == n_ && array.shape(1) == 1);
      if (!fits)
        throw InvalidArgument(fmt::format(
            "VecEnv.step: actions have shape {}, expected ({},) action indices",
            shape_text(array), n_));
      if (kind != 'i' && kind != 'u')
        throw InvalidArgument(fmt::format(
            "VecEnv.step: discrete actions must be integer indices (got dtype {})",
            py::str(array.dtype()).cast<std::string>()));
      in.keep = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(array);
      in.i64 = static_cast<const std::int64_t*>(in.keep.data());
      return in;
    }
    const bool fits = (array.ndim() == 2 && array.shape(0) == n_ && array.shape(1) == action_dim_) ||
                      (array.ndim() == 1 && array.shape(0) == n_ && action_dim_ == 1);
    if (!fits)
      throw InvalidArgument(fmt::format("VecEnv.step: actions have shape {}, expected ({}, {})",
                                        shape_text(array), n_, action_dim_));
    if (kind != 'f' && kind != 'i' && kind != 'u' && kind != 'b')
      throw InvalidArgument(fmt::format("VecEnv.step: actions must be numbers (got dtype {})",
                                        py::str(array.dtype()).cast<std::string>()));
    const bool contiguous = (array.flags() & py::array::c_style) != 0;
    if (contiguous && array.dtype().is(py::dtype::of<double>())) {
      in.keep = array;
      in.f64 = static_cast<const double*>(array.data());
    } else if (contiguous && array.dtype().is(py::dtype::of<float>())) {
      in.keep = array;
      in.f32 = static_cast<const float*>(array.data());
    } else {
      in.keep = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(array);
      in.f64 = static_cast<const double*>(in.keep.data());
    }
    return in;
  }

  /// Before any environment moves, so that a bad action leaves every one where it was.
  void check_actions(const ActionInput& in) const {
    if (discrete_) {
      const int count = definition().num_actions();
      for (int i = 0; i < n_; ++i)
        require(in.i64[i] >= 0 && in.i64[i] < count,
                "VecEnv.step: action index {} of environment {} is out of range [0, {})",
                in.i64[i], i, count);
      return;
    }
    const std::size_t total = static_cast<std::size_t>(n_) * action_dim_;
    for (std::size_t j = 0; j < total; ++j) {
      const double a = in.f64 != nullptr ? in.f64[j] : static_cast<double>(in.f32[j]);
      require(std::isfinite(a), "VecEnv.step: the action of environment {} is not finite",
              j / action_dim_);
    }
  }

  void step_all(const ActionInput& in, int k, VecInfos& infos) {
    Buffers& b = *buffers_;
    std::vector<EnvInfo>& info = infos.info();
    int ended = 0;
    for (int i = 0; i < n_; ++i) {
      env::Env& e = envs_[i];
      env::StepResult r;
      if (discrete_) {
        r = e.step(static_cast<int>(in.i64[i]));
      } else if (in.f64 != nullptr) {
        r = e.step(Eigen::Map<const Vector>(in.f64 + static_cast<std::size_t>(i) * action_dim_,
                                            action_dim_));
      } else {
        action_scratch_ = Eigen::Map<const Eigen::VectorXf>(
                              in.f32 + static_cast<std::size_t>(i) * action_dim_, action_dim_)
                              .cast<double>();
        r = e.step(action_scratch_);
      }
      const env::EpisodeSummary& s = e.summary();
      EnvInfo& out = info[i];
      out.balance = e.balance();
      out.episode_return = s.episode_return;
      out.t = e.t();
      out.reached = e.reached();
      out.collided = s.collision_step.has_value();
      out.failed = s.failure_step.has_value();
      out.deadline_safe = s.deadline_safe;
      out.time_limit_truncated = r.truncated && !r.terminated;
      b.rewards[k][i] = r.reward;
      b.terminated[k][i] = r.terminated;
      b.truncated[k][i] = r.truncated;
      b.dones[k][i] = r.done();
      if (r.done()) {
        std::vector<double>& terminal = infos.terminal();
        out.terminal_row = ended++;
        terminal.insert(terminal.end(), e.observation().data(),
                        e.observation().data() + observation_dim_);
        e.reset(rngs_[i]);
      }
      write_observation(i, b.observations[k].data());
    }
  }

  void write_observation(int i, double* observations) const {
    const Vector& o = envs_[i].observation();
    std::copy_n(o.data(), observation_dim_,
                observations + static_cast<std::size_t>(i) * observation_dim_);
  }

  int n_ = 0, observation_dim_ = 0, action_dim_ = 0;
  bool discrete_ = false;
  std::shared_ptr<const env::EnvDefinition> definition_;
  std::vector<env::Env> envs_;
  std::vector<Rng> rngs_;
  bool seeded_ = false, started_ = false, busy_ = false, broken_ = false;
  int current_ = 1;  // the first reset writes set 0
  std::shared_ptr<Buffers> buffers_;
  py::object observations_[2], rewards_[2], dones_[2], terminated_[2], truncated_[2];
  py::object sampled_actions_, sampled_indices_;
  Matrix action_column_, observation_column_;
  Vector action_scratch_;
};

}  // namespace

void bind_vec_env(py::module_& m) {
  py::class_<VecInfos>(m, "VecInfos",
                       "The infos of one VecEnv step: a sequence of dicts, built when read.")
      .def("__len__", &VecInfos::size)
      .def("__getitem__", &VecInfos::get, py::arg("index"))
      .def("__getitem__", &VecInfos::slice, py::arg("slice"))
      .def("__setitem__", &VecInfos::set, py::arg("index"), py::arg("value"))
      .def("__iter__", [](VecInfos& v) { return py::iter(v.all()); })
      .def("__repr__", [](VecInfos& v) { return py::repr(v.all()); });

  py::class_<VecEnvCore>(m, "VecEnvCore", "n environments stepped together (use dsrl.VecEnv).")
      .def(py::init([](py::handle task, int n, const std::string& reward, const std::string& obs,
                       py::handle deadline, py::dict reward_params, py::handle scale) {
             env::EnvConfig config = to_env_config(reward, obs, deadline, reward_params);
             task::Task t = to_task(task);
             config.observation_scale = to_observation_scale(scale, t.state_dim());
             return std::make_unique<VecEnvCore>(std::move(t), config, n);
           }),
           py::arg("task"), py::arg("n"), py::arg("reward"), py::arg("obs"), py::arg("deadline"),
           py::arg("reward_params"), py::arg("observation_scale") = py::none())
      .def("reset", &VecEnvCore::reset, py::arg("seeds"))
      .def("step", &VecEnvCore::step, py::arg("actions"))
      .def("sample_actions", &VecEnvCore::sample_actions)
      .def_property_readonly("n", &VecEnvCore::n)
      .def_property_readonly("task", [](const VecEnvCore& v) { return v.definition().task(); })
      .def_property_readonly("deadline", [](const VecEnvCore& v) { return v.definition().deadline(); })
      .def_property_readonly("observation_dim",
                             [](const VecEnvCore& v) { return v.definition().observation_dim(); })
      .def_property_readonly("action_dim",
                             [](const VecEnvCore& v) { return v.definition().action_dim(); })
      .def_property_readonly("num_actions",
                             [](const VecEnvCore& v) { return v.definition().num_actions(); })
      .def_property_readonly("discrete_actions",
                             [](const VecEnvCore& v) { return v.definition().discrete_actions(); })
      .def_property_readonly("action_low",
                             [](const VecEnvCore& v) { return to_numpy(v.definition().action_low()); })
      .def_property_readonly("action_high",
                             [](const VecEnvCore& v) { return to_numpy(v.definition().action_high()); })
      .def_property_readonly("reward", [](const VecEnvCore& v) {
        return reward::to_string(v.definition().config().reward);
      })
      .def_property_readonly("obs", [](const VecEnvCore& v) {
        return env::to_string(v.definition().config().observation);
      })
      .def_property_readonly("gamma", [](const VecEnvCore& v) { return v.definition().default_gamma(); })
      .def_property_readonly("observations", &VecEnvCore::observations)
      .def_property_readonly("rewards", &VecEnvCore::rewards)
      .def_property_readonly("dones", &VecEnvCore::dones)
      .def_property_readonly("terminated", &VecEnvCore::terminated)
      .def_property_readonly("truncated", &VecEnvCore::truncated)
      .def("states", &VecEnvCore::states, "The environments' current states (a copy).");
}

}  // namespace dsrl::python
