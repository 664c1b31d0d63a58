# What a run is made of, between the command line and the components: the run graph (roles and
# topics, declared once), the endpoints opened from it, the run's credentials, the supervision
# policy and the supervisor of an all-in-one run.
skysep_library(NAME runtime
  SRCS graph.cc bus.cc endpoints.cc supervision.cc supervisor.cc credentials.cc
  DEPS skysep::common skysep::dds skysep::actor)
file(READ ${PROJECT_SOURCE_DIR}/deploy/security/make-credentials.sh SKYSEP_MAKE_CREDENTIALS_SH)
configure_file(make_credentials_sh.h.in ${PROJECT_BINARY_DIR}/runtime/make_credentials_sh.h @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${PROJECT_SOURCE_DIR}/deploy/security/make-credentials.sh)

# The single-process trainer: the three loops over the in-memory bus (links LibTorch).
skysep_library(NAME runtime_inproc
  SRCS inproc_trainer.cc
  DEPS skysep::runtime skysep::actor skysep::replay skysep::learner)
