dsrl_test(env_tests SOURCES env_test.cpp lemma_property_test.cpp propositions_test.cpp DEPS dsrl_env)
