# Unit tests mirror the source tree; integration tests use real DDS on loopback; benchmarks are
# built here but never run by ctest; slow tests carry the label `slow` (ctest -L slow).
if(SKYSEP_BUILD_TESTS)
  add_subdirectory(common)
  add_subdirectory(learner)  # first: its precompiled LibTorch header serves the other tests
  add_subdirectory(actor)
  add_subdirectory(replay)
  add_subdirectory(monitor)
  add_subdirectory(runtime)
  add_subdirectory(evaluation)
  add_subdirectory(cli)
  add_subdirectory(export)
  add_subdirectory(integrations/bluesky)
  add_subdirectory(integration)
  if(SKYSEP_PYTHON_BUILT)
    add_subdirectory(python)
  endif()
  # The committed results recomputed from the committed files behind them.
  add_test(NAME results_verify COMMAND bash ${PROJECT_SOURCE_DIR}/docs/results/verify.sh $<TARGET_FILE:skysep>)
  set_tests_properties(results_verify PROPERTIES LABELS "results" TIMEOUT 300)
  add_test(NAME results_verify_summary_tamper
           COMMAND bash ${PROJECT_SOURCE_DIR}/tests/evaluation/verify_summary_test.sh)
  set_tests_properties(results_verify_summary_tamper PROPERTIES LABELS "results" TIMEOUT 120)
endif()
if(SKYSEP_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
