# What a run is made of, between the command line and the components: the run graph (roles and
# topics, declared once), the endpoints opened from it, the run plan (what is derived from the
# config once), the run's credentials, the supervision policy and the supervisor of an all-in-one
# run.
skysep_library(NAME runtime
  SRCS graph.cc bus.cc endpoints.cc run_plan.cc supervision.cc supervisor.cc credentials.cc
       process.cc
  DEPS skysep::common skysep::dds skysep::actor skysep::replay)
file(READ ${PROJECT_SOURCE_DIR}/deploy/security/make-credentials.sh SKYSEP_MAKE_CREDENTIALS_SH)
configure_file(make_credentials_sh.h.in ${PROJECT_BINARY_DIR}/runtime/make_credentials_sh.h @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${PROJECT_SOURCE_DIR}/deploy/security/make-credentials.sh)

# The run's processes (processes.h): each role's over DDS and the single-process trainer (the
# three loops over the in-memory bus), with the replay table's start-up policy they share; and
# the run's code paths timed in one process (bench_paths.h). Those that hold tensors compile with
# LibTorch's header precompiled; the others include no LibTorch.
skysep_library(NAME runtime_processes
  SRCS table_start.cc replay_process.cc learner_process.cc actor_process.cc inproc_trainer.cc
       bench_paths.cc
  DEPS skysep::runtime skysep::actor skysep::replay skysep::learner)
target_precompile_headers(skysep_runtime_processes REUSE_FROM skysep_nets)
set_source_files_properties(table_start.cc replay_process.cc actor_process.cc
                            PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
