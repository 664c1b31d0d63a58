skysep_test(NAME cli_test
  SRCS validate_test.cc cli_test.cc
  DEPS skysep::cli)
target_compile_definitions(cli_test PRIVATE SKYSEP_BINARY="$<TARGET_FILE:skysep>")
add_dependencies(cli_test skysep)

