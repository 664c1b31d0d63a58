# Unit tests mirror the source tree; integration tests use real DDS on loopback; benchmarks are
# built here but never run by ctest; slow tests carry the label `slow` (ctest -L slow).
if(SKYSEP_BUILD_TESTS)
  add_subdirectory(common)
  add_subdirectory(actor)
  add_subdirectory(replay)
  add_subdirectory(learner)
  add_subdirectory(cli)
  add_subdirectory(integration)
endif()
if(SKYSEP_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
