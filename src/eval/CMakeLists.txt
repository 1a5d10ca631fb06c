# Evaluation: deadline-safe rates with intervals, the optimal-rate bracket, witness searches.
file(GLOB EVAL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
set(EVAL_DEPS dsrl_env)
if(TARGET dsrl_agent)
  list(APPEND EVAL_DEPS dsrl_agent)
endif()
if(EVAL_SOURCES)
  dsrl_module(eval SOURCES ${EVAL_SOURCES} DEPS ${EVAL_DEPS} Threads::Threads)
endif()
