skysep_test(NAME actor_test
  SRCS actor_runner_test.cc
  DEPS skysep::actor skysep::torch_runtime)
# LibTorch as precompiled for the test programs (-fPIE) by learner_test.
target_precompile_headers(actor_test REUSE_FROM learner_test)
