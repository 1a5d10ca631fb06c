dsrl_test(core_tests SOURCES random_test.cpp sets_test.cpp sets_kinds_test.cpp archive_test.cpp text_test.cpp toml_test.cpp output_directory_test.cpp DEPS dsrl_core)
