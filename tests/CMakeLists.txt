# Unit tests mirror the source tree; integration tests use real DDS on loopback; benchmarks are
# built here but never run by ctest; slow tests carry the label `slow` (ctest -L slow).
add_subdirectory(common)
add_subdirectory(replay)
add_subdirectory(learner)
add_subdirectory(cli)
add_subdirectory(integration)
add_subdirectory(benchmarks)
