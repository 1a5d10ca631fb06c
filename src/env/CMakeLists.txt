dsrl_module(env
  SOURCES env.cpp propositions.cpp
  DEPS dsrl_reward)
