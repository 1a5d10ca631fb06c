dsrl_module(task
  SOURCES task.cpp registry.cpp toml.cpp
  DEPS dsrl_plant tomlplusplus::tomlplusplus fmt::fmt)
