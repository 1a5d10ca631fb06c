dsrl_test(task_tests SOURCES task_test.cpp toml_test.cpp DEPS dsrl_task)
