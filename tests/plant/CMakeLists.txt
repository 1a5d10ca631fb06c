dsrl_test(plant_tests SOURCES plant_test.cpp DEPS dsrl_plant)
