# Every .cpp here belongs to the agent module (SAC, DGPQ, ...): adding an agent adds files only.
file(GLOB DSRL_AGENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
dsrl_module(agent SOURCES ${DSRL_AGENT_SOURCES} DEPS dsrl_nn dsrl_env)
