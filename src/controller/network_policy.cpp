#include "dsrl/controller/network_policy.h"

#include "dsrl/controller/policy.h"
#include "dsrl/core/error.h"

namespace dsrl::controller {

namespace {

class NetworkPolicy final : public env::Policy {
 public:
  NetworkPolicy(std::shared_ptr<const Network> network, int state_dim, Vector center, Vector half_width)
      : network_(std::move(network)),
        evaluator_(*network_),
        state_dim_(state_dim),
        center_(std::move(center)),
        half_width_(std::move(half_width)),
        input_(network_->input_size()),
        output_(network_->output_size()) {}

  void act(const Eigen::Ref<const Matrix>& observations, Eigen::Ref<Matrix> actions) override {
    require(observations.rows() == input_.size() && actions.rows() == output_.size() &&
                actions.cols() == observations.cols(),
            "controller: {} x {} observations and {} x {} actions for a network {} -> {}",
            observations.rows(), observations.cols(), actions.rows(), actions.cols(),
            input_.size(), output_.size());
    for (Eigen::Index c = 0; c < observations.cols(); ++c) {
      input_ = observations.col(c);
      if (center_.size() > 0) {
        input_.head(state_dim_) =
            center_ + half_width_.cwiseProduct(observations.col(c).head(state_dim_));
      }
      evaluator_(input_, output_);
      actions.col(c) = output_;
    }
  }

 private:
  std::shared_ptr<const Network> network_;
  Evaluator<double> evaluator_;
  int state_dim_;
  Vector center_, half_width_;  // empty when the task does not scale its state features
  Vector input_, output_;
};

}  // namespace

env::PolicyFactory network_policy(std::shared_ptr<const Network> network, const env::Env& env,
                                  std::string_view what) {
  require(network != nullptr, "network_policy: no network");
  check_fits(*network, env, what);
  const task::Task& task = env.task();
  require(task.features().angles.empty(),
          "{}: task '{}' observes angles as (cos, sin); a controller network takes the state itself, "
          "which dsrl does not feed it on such tasks",
          what, task.name());
  Vector center, half_width;
  if (task.features().scale) {
    center = env.observation_scale().center();
    half_width = env.observation_scale().half_width();
  }
  const int n = task.state_dim();
  return [network = std::move(network), n, center, half_width]() -> std::unique_ptr<env::Policy> {
    return std::make_unique<NetworkPolicy>(network, n, center, half_width);
  };
}

}  // namespace dsrl::controller
