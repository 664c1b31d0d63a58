skysep_test(NAME cli_test
  SRCS validate_test.cc cli_test.cc report_test.cc inproc_trainer_test.cc script_test.cc
  DEPS skysep::cli)
target_compile_definitions(cli_test PRIVATE SKYSEP_BINARY="$<TARGET_FILE:skysep>")
add_dependencies(cli_test skysep)

skysep_test(NAME slow_learning_test
  SRCS slow_learning_test.cc
  DEPS skysep::cli
  LABELS slow
  TIMEOUT 1800)
