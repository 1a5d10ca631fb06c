dsrl_module(reward
  SOURCES rewards.cpp stl_reward.cpp
  DEPS dsrl_task dsrl_spec)
