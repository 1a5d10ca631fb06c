file(GLOB NN_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
dsrl_test(nn_tests SOURCES ${NN_TEST_SOURCES} alloc_counter.cpp DEPS dsrl_nn)
