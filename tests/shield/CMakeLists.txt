file(GLOB SHIELD_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
dsrl_test(shield_tests SOURCES ${SHIELD_TEST_SOURCES} DEPS dsrl_shield dsrl_task)
# The C shield is checked on the example task files (docs/examples) as written.
target_compile_definitions(shield_tests PRIVATE DSRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
