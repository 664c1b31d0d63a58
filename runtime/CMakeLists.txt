# What a run is made of, between the command line and the components: the run graph (roles and
# topics, declared once), the endpoints opened from it, the run plan (what is derived from the
# config once), the run's credentials, the supervision policy and the supervisor of an all-in-one
# run.
skysep_library(NAME runtime
  SRCS graph.cc bus.cc endpoints.cc run_plan.cc supervision.cc supervisor.cc credentials.cc
  DEPS skysep::common skysep::dds skysep::actor skysep::replay)
file(READ ${PROJECT_SOURCE_DIR}/deploy/security/make-credentials.sh SKYSEP_MAKE_CREDENTIALS_SH)
configure_file(make_credentials_sh.h.in ${PROJECT_BINARY_DIR}/runtime/make_credentials_sh.h @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${PROJECT_SOURCE_DIR}/deploy/security/make-credentials.sh)

# What ties the components' libraries together (links LibTorch): the replay table's start-up
# policy, shared by the replay process and the single-process trainer, and that trainer (the
# three loops over the in-memory bus).
skysep_library(NAME runtime_inproc
  SRCS table_start.cc inproc_trainer.cc
  DEPS skysep::runtime skysep::actor skysep::replay skysep::learner)
target_precompile_headers(skysep_runtime_inproc REUSE_FROM skysep_nets)
set_source_files_properties(table_start.cc PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
