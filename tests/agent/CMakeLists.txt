# Every *_test.cpp here (SAC, DGPQ, ...) goes into agent_tests; the counting allocator of tests/nn
# backs the allocation tests.
file(GLOB AGENT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
dsrl_test(agent_tests SOURCES ${AGENT_TEST_SOURCES} ${PROJECT_SOURCE_DIR}/tests/nn/alloc_counter.cpp
          DEPS dsrl_agent dsrl_task)
