dsrl_module(spec
  SOURCES formula.cpp parser.cpp evaluate.cpp monitor.cpp
  DEPS dsrl_core fmt::fmt)
