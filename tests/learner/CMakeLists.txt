skysep_test(NAME learner_test
  SRCS sac_test.cc trainer_test.cc learner_memory_test.cc episode_log_test.cc ../common/nets/networks_test.cc
  DEPS skysep::sac skysep::torch_runtime)
target_precompile_headers(learner_test PRIVATE <torch/torch.h>)

skysep_test(NAME slow_learning_test
  SRCS slow_learning_test.cc
  DEPS skysep::sac skysep::torch_runtime
  LABELS slow
  TIMEOUT 1800)
