# Actor processes: step scenarios, run the policy, publish transitions.
skysep_library(NAME actor SRCS actor_config.cc evaluate.cc DEPS skysep::common skysep::sim)

skysep_library(NAME torch_actor SRCS torch_policy.cc actor_loop.cc DEPS skysep::actor skysep::nets skysep::replay)
target_precompile_headers(skysep_torch_actor REUSE_FROM skysep_nets)
