dsrl_module(plant
  SOURCES plant.cpp expression_plant.cpp expression_c.cpp
  DEPS dsrl_core muparser::muparser)
