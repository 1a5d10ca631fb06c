# The bad-file tests edit exported models through the same protobuf messages the module uses.
find_package(Protobuf REQUIRED)
find_package(ONNX CONFIG REQUIRED)
file(GLOB CONTROLLER_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
dsrl_test(controller_tests SOURCES ${CONTROLLER_TEST_SOURCES}
          DEPS dsrl_controller dsrl_task dsrl_spec onnx_proto protobuf::libprotobuf nlohmann_json::nlohmann_json)
