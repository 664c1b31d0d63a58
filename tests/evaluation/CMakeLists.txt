skysep_test(NAME evaluation_test
  SRCS report_test.cc stress_test.cc frontier_test.cc
  DEPS skysep::evaluation)
# One case runs `skysep report` end to end.
target_compile_definitions(evaluation_test PRIVATE SKYSEP_BINARY="$<TARGET_FILE:skysep>")
add_dependencies(evaluation_test skysep)
