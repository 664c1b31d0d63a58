# The `skysep` program: the commands, the wiring of the components (to DDS: runtime_commands.cc;
# in memory: inproc_trainer.h), the supervisor of an all-in-one run (supervisor.cc), reports.
skysep_library(NAME cli
  SRCS validate.cc app.cc sim_commands.cc learn_commands.cc runtime_commands.cc supervisor.cc
       inproc_trainer.cc monitor_command.cc security.cc script.cc experiment_commands.cc report.cc
       bench_command.cc evaluation.cc eval_commands.cc sweep.cc
  DEPS skysep::common skysep::sim skysep::render skysep::actor skysep::replay skysep::learner skysep::dds
       skysep::torch_runtime skysep::monitor skysep::runtime CLI11::CLI11)
if(SKYSEP_DASHBOARD_BUILT)
  target_link_libraries(skysep_cli PUBLIC skysep::dashboard)
  target_compile_definitions(skysep_cli PRIVATE SKYSEP_HAVE_DASHBOARD)
endif()
file(READ report_plots.py SKYSEP_REPORT_PLOTS_PY)
configure_file(report_plots_py.h.in ${PROJECT_BINARY_DIR}/cli/report_plots_py.h @ONLY)
file(READ sweep_plots.py SKYSEP_SWEEP_PLOTS_PY)
configure_file(sweep_plots_py.h.in ${PROJECT_BINARY_DIR}/cli/sweep_plots_py.h @ONLY)
file(READ ${PROJECT_SOURCE_DIR}/deploy/security/make-credentials.sh SKYSEP_MAKE_CREDENTIALS_SH)
configure_file(make_credentials_sh.h.in ${PROJECT_BINARY_DIR}/cli/make_credentials_sh.h @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS report_plots.py sweep_plots.py
             ${PROJECT_SOURCE_DIR}/deploy/security/make-credentials.sh)
file(READ ${PROJECT_SOURCE_DIR}/deploy/protocols/reduced.txtpb SKYSEP_REDUCED_PROTOCOL)
file(READ ${PROJECT_SOURCE_DIR}/deploy/protocols/paper.txtpb SKYSEP_PAPER_PROTOCOL)
configure_file(protocols.h.in ${PROJECT_BINARY_DIR}/cli/protocols.h @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/deploy/protocols/reduced.txtpb ${PROJECT_SOURCE_DIR}/deploy/protocols/paper.txtpb)
target_compile_definitions(skysep_cli PRIVATE
  TORCH_VERSION_STRING="${Torch_VERSION}")

add_executable(skysep main.cc)
target_link_libraries(skysep PRIVATE skysep::cli)
skysep_executable(skysep)
set_target_properties(skysep PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
