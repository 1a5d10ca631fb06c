#include "dsrl/controller/network_policy.h"

#include <cmath>
#include <vector>

#include "dsrl/controller/sac_export.h"
#include "dsrl/core/error.h"

namespace dsrl::controller {

namespace {

template <class T>
class NetworkPolicy final : public env::Policy {
 public:
  using VectorT = Eigen::Matrix<T, Eigen::Dynamic, 1>;

  NetworkPolicy(std::shared_ptr<const Network> network, const InputMap& map)
      : network_(std::move(network)),
        evaluator_(*network_),
        map_(map),
        input_(network_->input_size()),
        in_(network_->input_size()),
        out_(network_->output_size()) {}

  void act(const Eigen::Ref<const Matrix>& observations, Eigen::Ref<Matrix> actions) override {
    require(observations.rows() == map_.observation_dim && actions.rows() == out_.size() &&
                actions.cols() == observations.cols(),
            "controller: {} x {} observations and {} x {} actions for a network {} -> {}",
            observations.rows(), observations.cols(), actions.rows(), actions.cols(),
            map_.observation_dim, out_.size());
    const Eigen::Index n = static_cast<Eigen::Index>(map_.angle.size());
    const bool scaled = map_.center.size() > 0;
    for (Eigen::Index c = 0; c < observations.cols(); ++c) {
      // dsrl's observation back to the controller's input: the state unscaled, an angle from its
      // (cos, sin), in (-pi, pi] (dsrl's exports take its cos and sin again, so the branch does
      // not change their action).
      Eigen::Index p = 0;
      for (Eigen::Index i = 0; i < n; ++i) {
        if (map_.angle[static_cast<std::size_t>(i)]) {
          input_[i] = std::atan2(observations(p + 1, c), observations(p, c));
          p += 2;
        } else {
          input_[i] = scaled ? map_.center[i] + map_.half_width[i] * observations(p, c)
                             : observations(p, c);
          ++p;
        }
      }
      input_.tail(input_.size() - n) = observations.col(c).tail(map_.observation_dim - p);
      if constexpr (std::is_same_v<T, double>) {
        evaluator_(input_, out_);
      } else {
        in_ = input_.template cast<T>();
        evaluator_(in_, out_);
      }
      actions.col(c) = out_.template cast<double>();
    }
  }

 private:
  std::shared_ptr<const Network> network_;
  Evaluator<T> evaluator_;
  InputMap map_;
  Vector input_;
  VectorT in_, out_;
};

}  // namespace

Precision parse_precision(std::string_view name, std::string_view what) {
  if (name == "float32") return Precision::float32;
  if (name == "float64") return Precision::float64;
  throw InvalidArgument(
      fmt::format("{}: precision must be 'float32' or 'float64' (got '{}')", what, name));
}

std::string observation_without_metadata(int network_inputs, const task::Task& task) {
  return network_inputs == task.state_dim() + 1 ? "time" : "plain";
}

InputMap controller_input_map(const task::Task& task, const Box& scale,
                              Eigen::Index observation_dim) {
  InputMap map;
  map.observation_dim = observation_dim;
  map.angle.assign(static_cast<std::size_t>(task.state_dim()), false);
  for (int i : task.features().angles) map.angle[static_cast<std::size_t>(i)] = true;
  if (task.features().scale) {
    map.center = scale.center();
    map.half_width = scale.half_width();
  }
  return map;
}

InputMap controller_input_map(const env::Env& env) {
  return controller_input_map(env.task(), env.observation_scale(), env.observation_dim());
}

env::PolicyFactory network_policy(std::shared_ptr<const Network> network, InputMap inputs,
                                  Precision precision) {
  require(network != nullptr, "network_policy: no network");
  return [network = std::move(network), inputs = std::move(inputs),
          precision]() -> std::unique_ptr<env::Policy> {
    if (precision == Precision::float32)
      return std::make_unique<NetworkPolicy<float>>(network, inputs);
    return std::make_unique<NetworkPolicy<double>>(network, inputs);
  };
}

env::PolicyFactory network_policy(std::shared_ptr<const Network> network, const env::Env& env,
                                  std::string_view what, Precision precision) {
  require(network != nullptr, "network_policy: no network");
  check_fits(*network, env, what);
  return network_policy(std::move(network), controller_input_map(env), precision);
}

}  // namespace dsrl::controller
