# The Python package's engine in C++ (GoogleTest), then its Python tests (pytest on Debian's
# python3-pytest), one ctest per file.
skysep_test(NAME pyengine_test SRCS engine_test.cc DEPS skysep::pyengine)

execute_process(COMMAND ${Python3_EXECUTABLE} -c "import pytest"
                RESULT_VARIABLE skysep_pytest_rc OUTPUT_QUIET ERROR_QUIET)
if(NOT skysep_pytest_rc EQUAL 0)
  if(SKYSEP_PYTHON STREQUAL "ON")
    message(FATAL_ERROR "SKYSEP_PYTHON=ON: the Python tests need the Debian package "
                        "'python3-pytest' for ${Python3_EXECUTABLE} (deploy/install-deps.sh --python)")
  endif()
  message(STATUS "skysep: the Python tests are not registered (install python3-pytest)")
  return()
endif()
# The shared third-party packages (Gymnasium, PettingZoo, BlueSky) beside the checkout: CI and
# the development machines have them, and the files that need them then run against them,
# never skipped (with_thirdparty.sh).
set(skysep_thirdparty ${PROJECT_SOURCE_DIR}/../shared/thirdparty/setup.sh)
set(skysep_thirdparty_tests test_pettingzoo_api test_bluesky_scenarios)
file(GLOB skysep_py_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.py)
foreach(t ${skysep_py_tests})
  get_filename_component(name ${t} NAME_WE)
  if(EXISTS ${skysep_thirdparty} AND name IN_LIST skysep_thirdparty_tests)
    add_test(NAME python_${name}
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/with_thirdparty.sh ${skysep_thirdparty}
              ${PROJECT_BINARY_DIR} ${Python3_EXECUTABLE} ${t}
      WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
    set_tests_properties(python_${name} PROPERTIES LABELS "python" TIMEOUT 300
      ENVIRONMENT "SKYSEP_BINARY=$<TARGET_FILE:skysep>;PYTHONDONTWRITEBYTECODE=1")
    continue()
  endif()
  add_test(NAME python_${name}
    COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${t}
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  # pytest exits 5 when it collects nothing: a file that skips itself (test_pettingzoo_api.py
  # without pettingzoo) shows as skipped.
  set_tests_properties(python_${name} PROPERTIES LABELS "python" TIMEOUT 300 SKIP_RETURN_CODE 5
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;SKYSEP_BINARY=$<TARGET_FILE:skysep>;PYTHONDONTWRITEBYTECODE=1")
endforeach()
