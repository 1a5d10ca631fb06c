dsrl_module(plant
  SOURCES plant.cpp expression_plant.cpp
  DEPS dsrl_core muparser::muparser)
