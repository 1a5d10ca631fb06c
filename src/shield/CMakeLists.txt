# The deadline-safe shield: run-time assurance around any controller, its closed loop and its
# evaluation under a model mismatch.
dsrl_module(shield SOURCES shield.cpp shielded_episodes.cpp disturbance.cpp c_export.cpp DEPS dsrl_eval dsrl_controller)
