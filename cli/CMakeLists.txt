# The `skysep` program: the command line. Each command parses its flags and calls a component
# (runtime/ for the processes of a run, evaluation/ for eval, sweep, experiment and report).
skysep_library(NAME cli
  SRCS validate.cc app.cc sim_commands.cc learn_commands.cc runtime_commands.cc supervisor.cc
       monitor_command.cc experiment_commands.cc bench_command.cc eval_commands.cc
       scenario_commands.cc robustness_commands.cc
  DEPS skysep::common skysep::sim skysep::render skysep::actor skysep::replay skysep::learner skysep::dds
       skysep::torch_runtime skysep::monitor skysep::runtime skysep::runtime_processes skysep::evaluation skysep::export skysep::bluesky CLI11::CLI11)
if(SKYSEP_DASHBOARD_BUILT)
  target_link_libraries(skysep_cli PUBLIC skysep::dashboard)
  target_compile_definitions(skysep_cli PRIVATE SKYSEP_HAVE_DASHBOARD)
endif()
file(READ ${PROJECT_SOURCE_DIR}/deploy/protocols/reduced.txtpb SKYSEP_REDUCED_PROTOCOL)
file(READ ${PROJECT_SOURCE_DIR}/deploy/protocols/paper.txtpb SKYSEP_PAPER_PROTOCOL)
configure_file(protocols.h.in ${PROJECT_BINARY_DIR}/cli/protocols.h @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/deploy/protocols/reduced.txtpb ${PROJECT_SOURCE_DIR}/deploy/protocols/paper.txtpb)
target_compile_definitions(skysep_cli PRIVATE
  TORCH_VERSION_STRING="${Torch_VERSION}")
# No command includes LibTorch (the components do). Nor does any precompile CLI11: GCC loads such
# a header (164 MB) in the time it takes to parse CLI11's.

add_executable(skysep main.cc)
target_link_libraries(skysep PRIVATE skysep::cli)
skysep_executable(skysep)
set_target_properties(skysep PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
