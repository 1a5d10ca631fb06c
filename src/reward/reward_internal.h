#pragma once

#include <memory>

#include "dsrl/reward/reward.h"

namespace dsrl::reward {

/// Baseline 1: r_t = robustness of the task's STL spec on the prefix s_0..s_t (stl_reward.cpp).
std::unique_ptr<Reward> make_stl_reward(const task::Task& task, int deadline);

}  // namespace dsrl::reward
