dsrl_test(spec_tests
  SOURCES semantics_test.cpp parser_test.cpp monitor_test.cpp
  DEPS dsrl_spec)
