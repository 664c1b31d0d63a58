skysep_test(NAME learner_test
  SRCS sac_test.cc learner_loop_test.cc learner_memory_test.cc episode_log_test.cc ../common/nets/networks_test.cc ../common/nets/atcenv_networks_test.cc
       ../common/nets/variants_test.cc
       data_parallel_test.cc sac_value_test.cc tensorboard_test.cc bus_store_test.cc
       batch_source_test.cc checkpoint_format_test.cc
  DEPS skysep::learner skysep::replay skysep::torch_runtime)
# LibTorch precompiled for the programs (-fPIE; the libraries' is -fPIC, which GCC refuses for
# them): the other tests and benchmarks that include it reuse this one.
target_precompile_headers(learner_test PRIVATE <torch/torch.h>)
target_compile_definitions(learner_test PRIVATE SKYSEP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
