dsrl_test(reward_tests SOURCES reward_test.cpp DEPS dsrl_reward)
