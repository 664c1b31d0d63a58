# Actor processes: step scenarios, run the policy, publish transitions.
skysep_library(NAME actor SRCS actor_config.cc evaluate.cc DEPS skysep::common skysep::sim)
