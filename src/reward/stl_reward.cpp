#include <fmt/format.h>

#include "dsrl/core/error.h"
#include "dsrl/spec/monitor.h"
#include "dsrl/spec/parser.h"
#include "reward_internal.h"

namespace dsrl::reward {

namespace {

/// r_t = rho(s_0..s_t, phi): the task's spec on the prefix, evaluated online (dense STL reward).
class StlReward final : public Reward {
 public:
  StlReward(const spec::Formula& formula, int deadline) : monitor_(formula, deadline + 1) {}
  RewardKind kind() const override { return RewardKind::stl; }
  std::unique_ptr<Reward> clone() const override { return std::make_unique<StlReward>(*this); }
  void reset(const Vector& initial_state) override {
    monitor_.reset();
    monitor_.update(std::span<const double>(initial_state.data(), initial_state.size()));
  }
  double step(const Transition& tr) override {
    return monitor_.update(std::span<const double>(tr.state->data(), tr.state->size()));
  }

 private:
  spec::OnlineMonitor monitor_;
};

}  // namespace

std::unique_ptr<Reward> make_stl_reward(const task::Task& task, int deadline) {
  const std::string text = task.spec(deadline);
  const std::vector<std::string> signals = task.signal_names();
  try {
    return std::make_unique<StlReward>(spec::parse_formula(text, signals), deadline);
  } catch (const Error& e) {
    throw InvalidArgument(fmt::format("task '{}': its STL spec does not parse: {}", task.name(), e.what()));
  }
}

}  // namespace dsrl::reward
