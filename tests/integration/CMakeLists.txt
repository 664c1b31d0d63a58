skysep_test(NAME dds_integration_test
  SRCS dds_smoke_test.cc transport_test.cc dds_guard_test.cc graph_security_test.cc
  DEPS skysep::dds skysep::runtime
  LABELS integration)
target_compile_definitions(dds_integration_test PRIVATE SKYSEP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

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

skysep_test(NAME data_parallel_integration_test
  SRCS data_parallel_test.cc
  DEPS skysep::common
  LABELS integration
  TIMEOUT 420)
target_compile_definitions(data_parallel_integration_test PRIVATE SKYSEP_BINARY="$<TARGET_FILE:skysep>")
add_dependencies(data_parallel_integration_test skysep)

skysep_test(NAME learning_match_test
  SRCS learning_match_test.cc
  DEPS skysep::common
  LABELS slow
  TIMEOUT 1500)
target_compile_definitions(learning_match_test PRIVATE SKYSEP_BINARY="$<TARGET_FILE:skysep>")
add_dependencies(learning_match_test skysep)

# Across hosts, as network namespaces (needs root; skipped with a message elsewhere).
add_test(NAME multihost_integration_test
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/multihost_test.sh $<TARGET_FILE:skysep> ${PROJECT_SOURCE_DIR} 107)
set_tests_properties(multihost_integration_test PROPERTIES
  LABELS "integration;multihost" TIMEOUT 300 SKIP_RETURN_CODE 77)
# The same run under network faults (nftables in the namespaces); each prints its throughput.
foreach(fault loss5 loss20 partition-actor partition-learner)
  add_test(NAME multihost_${fault}_test
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/multihost_test.sh $<TARGET_FILE:skysep> ${PROJECT_SOURCE_DIR} 107 ${fault})
  set_tests_properties(multihost_${fault}_test PROPERTIES
    LABELS "integration;multihost;chaos" TIMEOUT 400 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
endforeach()

# An actor lost and found by DDS discovery (SIGSTOP past a participant lease): every step
# record stored once, no episode report logged twice.
set(lease_domain 136)
foreach(case starved stopped)
  add_test(NAME lease_${case}_test
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/lease_test.sh $<TARGET_FILE:skysep> ${PROJECT_SOURCE_DIR} ${lease_domain} ${case})
  set_tests_properties(lease_${case}_test PROPERTIES LABELS "integration;chaos" TIMEOUT 240)
  math(EXPR lease_domain "${lease_domain} + 1")
endforeach()

skysep_test(NAME experiment_integration_test
  SRCS experiment_test.cc
  DEPS skysep::common
  LABELS integration
  TIMEOUT 240)
target_compile_definitions(experiment_integration_test PRIVATE SKYSEP_BINARY="$<TARGET_FILE:skysep>")
add_dependencies(experiment_integration_test skysep)

skysep_test(NAME hostile_integration_test
  SRCS hostile_test.cc
  DEPS skysep::dds skysep::runtime
  LABELS integration
  TIMEOUT 240)
target_compile_definitions(hostile_integration_test PRIVATE SKYSEP_BINARY="$<TARGET_FILE:skysep>")
add_dependencies(hostile_integration_test skysep)

# Two hours all-in-one (4 actors, 2 learner ranks): no process grows after its first 10 minutes.
add_test(NAME soak_test
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/soak.sh $<TARGET_FILE:skysep> ${PROJECT_SOURCE_DIR} 135 7200)
set_tests_properties(soak_test PROPERTIES LABELS "slow;soak" TIMEOUT 7800 RUN_SERIAL TRUE)
