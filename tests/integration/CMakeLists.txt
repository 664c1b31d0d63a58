skysep_test(NAME dds_integration_test
  SRCS dds_smoke_test.cc transport_test.cc
  DEPS skysep::dds
  LABELS integration)

skysep_test(NAME runtime_integration_test
  SRCS runtime_test.cc
  DEPS skysep::common
  LABELS integration
  TIMEOUT 180)
target_compile_definitions(runtime_integration_test PRIVATE SKYSEP_BINARY="$<TARGET_FILE:skysep>")
add_dependencies(runtime_integration_test skysep)

skysep_test(NAME failover_integration_test
  SRCS failover_test.cc
  DEPS skysep::common
  LABELS integration
  TIMEOUT 240)
target_compile_definitions(failover_integration_test PRIVATE SKYSEP_BINARY="$<TARGET_FILE:skysep>")
add_dependencies(failover_integration_test skysep)
