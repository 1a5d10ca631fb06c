dsrl_module(core
  SOURCES error.cpp random.cpp sets.cpp archive.cpp text.cpp toml.cpp output_directory.cpp
  DEPS Eigen3::Eigen fmt::fmt tomlplusplus::tomlplusplus Threads::Threads)
