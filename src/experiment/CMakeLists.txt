# Experiments: the paper's tables and figures, their presets, plots.
file(GLOB_RECURSE EXPERIMENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
dsrl_module(experiment SOURCES ${EXPERIMENT_SOURCES} DEPS dsrl_run nlohmann_json::nlohmann_json)
