skysep_test(NAME monitor_test
  SRCS run_state_test.cc
  DEPS skysep::monitor skysep::actor)
if(SKYSEP_DASHBOARD_BUILT)
  skysep_test(NAME dashboard_test
    SRCS dashboard_test.cc
    DEPS skysep::dashboard)
endif()
if(SKYSEP_DASHBOARD_BUILT)
  # The dashboard in headless Chromium against a real run (skips without Debian's chromium).
  add_test(NAME dashboard_browser_test
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/dashboard_browser_test.py
            $<TARGET_FILE:skysep> ${PROJECT_SOURCE_DIR} 130)
  set_tests_properties(dashboard_browser_test PROPERTIES
    LABELS "integration;browser" TIMEOUT 400 SKIP_RETURN_CODE 77)
endif()
