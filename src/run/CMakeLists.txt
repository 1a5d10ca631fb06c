# Run directories: the run configuration, the progress log, checkpoints, training and evaluation
# of runs.
dsrl_module(run
  SOURCES config.cpp agents.cpp progress.cpp directory.cpp train.cpp guide.cpp loaded_run.cpp controller.cpp export.cpp
  DEPS dsrl_shield dsrl_eval dsrl_agent dsrl_controller tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json)
