file(GLOB CLI_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
if(CLI_TEST_SOURCES)
  dsrl_test(cli_tests SOURCES ${CLI_TEST_SOURCES} cli_harness.cpp DEPS nlohmann_json::nlohmann_json fmt::fmt)
  add_dependencies(cli_tests dsrl)
endif()
if(TARGET cli_tests)
  # The example task files users are pointed at (docs/examples) are run as written.
  target_compile_definitions(cli_tests PRIVATE DSRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# The property harness (random task files through every command): a short pass here, the long one
# with scripts/property_harness.sh. Named *_harness so that the glob above leaves it out.
dsrl_test(cli_property_tests SOURCES property_harness.cpp property_generator.cpp cli_harness.cpp
          DEPS dsrl_core fmt::fmt)
add_dependencies(cli_property_tests dsrl)
target_compile_definitions(cli_property_tests PRIVATE DSRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
