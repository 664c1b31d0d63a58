# Actor processes: step scenarios, run the policy, publish transitions (actor_runner.h over
# the transport seam); also the evaluation of policies on scenario sets.
skysep_library(NAME actor
  SRCS actor_config.cc evaluate.cc torch_policy.cc actor_loop.cc actor_runner.cc trajectory.cc
  DEPS skysep::common skysep::sim skysep::nets skysep::wire)
# LibTorch's header precompiled for the units that use tensors (see learner/CMakeLists.txt).
target_precompile_headers(skysep_actor REUSE_FROM skysep_nets)
set_source_files_properties(actor_config.cc evaluate.cc actor_runner.cc trajectory.cc
                            PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
