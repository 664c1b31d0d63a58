skysep_test(NAME learner_test
  SRCS sac_test.cc trainer_test.cc ../common/nets/networks_test.cc
  DEPS skysep::sac skysep::torch_runtime)
target_precompile_headers(learner_test PRIVATE <torch/torch.h>)
