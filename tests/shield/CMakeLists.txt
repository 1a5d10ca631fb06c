file(GLOB SHIELD_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
if(SHIELD_TEST_SOURCES AND TARGET dsrl_shield)
  dsrl_test(shield_tests SOURCES ${SHIELD_TEST_SOURCES} ${PROJECT_SOURCE_DIR}/tests/nn/alloc_counter.cpp
            DEPS dsrl_shield)
  # The guarantee is checked on every example task file (docs/examples) as written.
  target_compile_definitions(shield_tests PRIVATE DSRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
