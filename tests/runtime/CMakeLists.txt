skysep_test(NAME runtime_test
  SRCS graph_test.cc supervision_test.cc endpoints_test.cc
  DEPS skysep::runtime)
target_compile_definitions(runtime_test PRIVATE SKYSEP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
