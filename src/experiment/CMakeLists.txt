# Experiments: the paper's tables and figures, sweeps, plots.
file(GLOB EXPERIMENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(EXPERIMENT_SOURCES)
  dsrl_module(experiment SOURCES ${EXPERIMENT_SOURCES} DEPS dsrl_eval nlohmann_json::nlohmann_json)
endif()
