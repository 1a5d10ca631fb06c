#include "dsrl/controller/network_policy.h"

#include <cmath>
#include <vector>

#include "dsrl/controller/policy.h"
#include "dsrl/core/error.h"

namespace dsrl::controller {

namespace {

class NetworkPolicy final : public env::Policy {
 public:
  NetworkPolicy(std::shared_ptr<const Network> network, std::vector<bool> angle, Vector center,
                Vector half_width, Eigen::Index observation_dim)
      : network_(std::move(network)),
        evaluator_(*network_),
        angle_(std::move(angle)),
        observation_dim_(observation_dim),
        center_(std::move(center)),
        half_width_(std::move(half_width)),
        input_(network_->input_size()),
        output_(network_->output_size()) {}

  void act(const Eigen::Ref<const Matrix>& observations, Eigen::Ref<Matrix> actions) override {
    require(observations.rows() == observation_dim_ && actions.rows() == output_.size() &&
                actions.cols() == observations.cols(),
            "controller: {} x {} observations and {} x {} actions for a network {} -> {}",
            observations.rows(), observations.cols(), actions.rows(), actions.cols(),
            observation_dim_, output_.size());
    const Eigen::Index n = static_cast<Eigen::Index>(angle_.size());
    for (Eigen::Index c = 0; c < observations.cols(); ++c) {
      // dsrl's observation back to the controller's input: the state unscaled, an angle from its
      // (cos, sin), in (-pi, pi] (dsrl's exports take its cos and sin again, so the branch does
      // not change their action).
      Eigen::Index p = 0;
      for (Eigen::Index i = 0; i < n; ++i) {
        if (angle_[static_cast<std::size_t>(i)]) {
          input_[i] = std::atan2(observations(p + 1, c), observations(p, c));
          p += 2;
        } else {
          input_[i] = center_.size() > 0 ? center_[i] + half_width_[i] * observations(p, c) : observations(p, c);
          ++p;
        }
      }
      input_.tail(input_.size() - n) = observations.col(c).tail(observation_dim_ - p);
      evaluator_(input_, output_);
      actions.col(c) = output_;
    }
  }

 private:
  std::shared_ptr<const Network> network_;
  Evaluator<double> evaluator_;
  std::vector<bool> angle_;  // per state
  Eigen::Index observation_dim_;
  Vector center_, half_width_;  // empty when the task does not scale its state features
  Vector input_, output_;
};

}  // namespace

env::PolicyFactory network_policy(std::shared_ptr<const Network> network, const env::Env& env,
                                  std::string_view what) {
  require(network != nullptr, "network_policy: no network");
  check_fits(*network, env, what);
  const task::Task& task = env.task();
  std::vector<bool> angle(static_cast<std::size_t>(task.state_dim()), false);
  for (int i : task.features().angles) angle[static_cast<std::size_t>(i)] = true;
  Vector center, half_width;
  if (task.features().scale) {
    center = env.observation_scale().center();
    half_width = env.observation_scale().half_width();
  }
  const Eigen::Index observation_dim = env.observation_dim();
  return [network = std::move(network), angle, center, half_width,
          observation_dim]() -> std::unique_ptr<env::Policy> {
    return std::make_unique<NetworkPolicy>(network, angle, center, half_width, observation_dim);
  };
}

}  // namespace dsrl::controller
