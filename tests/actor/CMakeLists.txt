skysep_test(NAME actor_test
  SRCS actor_runner_test.cc
  DEPS skysep::actor skysep::torch_runtime)
target_precompile_headers(actor_test PRIVATE <torch/torch.h>)
