skysep_test(NAME runtime_test
  SRCS graph_test.cc supervision_test.cc endpoints_test.cc supervisor_test.cc run_plan_test.cc
  DEPS skysep::runtime)
target_compile_definitions(runtime_test PRIVATE SKYSEP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

skysep_test(NAME inproc_trainer_test
  SRCS inproc_trainer_test.cc
  DEPS skysep::runtime_processes skysep::torch_runtime)
target_precompile_headers(inproc_trainer_test REUSE_FROM learner_test)

skysep_test(NAME slow_learning_test
  SRCS slow_learning_test.cc
  DEPS skysep::runtime_processes skysep::torch_runtime
  LABELS slow
  TIMEOUT 1800)
target_precompile_headers(slow_learning_test REUSE_FROM learner_test)
