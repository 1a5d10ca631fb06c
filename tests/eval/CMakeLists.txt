file(GLOB EVAL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
if(EVAL_TEST_SOURCES AND TARGET dsrl_eval)
  dsrl_test(eval_tests SOURCES ${EVAL_TEST_SOURCES} DEPS dsrl_eval)
  # The witness search is checked on an example task file (docs/examples) as written.
  target_compile_definitions(eval_tests PRIVATE DSRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
