# What a monitor knows of the runs on a domain (run_state.h), and the dashboard that serves it
# over HTTP (dashboard.h): built when Debian's libcpp-httplib-dev is installed.
skysep_library(NAME monitor
  SRCS run_state.cc http_options.cc
  DEPS skysep::common skysep::proto)

set(SKYSEP_DASHBOARD AUTO CACHE STRING
    "Build the dashboard (monitor --http): ON, OFF, or AUTO (when libcpp-httplib-dev is installed)")
set_property(CACHE SKYSEP_DASHBOARD PROPERTY STRINGS AUTO ON OFF)
set(HTTPLIB_FOUND FALSE)
if(NOT SKYSEP_DASHBOARD STREQUAL "OFF")
  pkg_check_modules(HTTPLIB QUIET IMPORTED_TARGET cpp-httplib)
  if(SKYSEP_DASHBOARD STREQUAL "ON" AND NOT HTTPLIB_FOUND)
    message(FATAL_ERROR "SKYSEP_DASHBOARD=ON: cpp-httplib not found: install the Debian package "
                        "'libcpp-httplib-dev' (deploy/install-deps.sh --dashboard)")
  endif()
endif()
set(SKYSEP_DASHBOARD_BUILT ${HTTPLIB_FOUND} PARENT_SCOPE)
if(HTTPLIB_FOUND)
  file(READ dashboard.html SKYSEP_DASHBOARD_HTML)
  configure_file(dashboard_html.h.in ${PROJECT_BINARY_DIR}/monitor/dashboard_html.h @ONLY)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS dashboard.html)
  skysep_library(NAME dashboard
    SRCS dashboard.cc
    DEPS skysep::monitor PkgConfig::HTTPLIB)
  # Every unit that includes httplib.h sees the same value (its server code is inline).
  target_compile_definitions(skysep_dashboard PUBLIC CPPHTTPLIB_LISTEN_BACKLOG=128)
elseif(SKYSEP_DASHBOARD STREQUAL "OFF")
  message(STATUS "skysep: the dashboard (monitor --http) is not built (SKYSEP_DASHBOARD=OFF)")
else()
  message(STATUS "skysep: the dashboard (monitor --http) is not built: install the Debian package "
                 "'libcpp-httplib-dev' (deploy/install-deps.sh --dashboard)")
endif()
