# What a run is made of, between the command line and the components: the run graph (roles and
# topics, declared once), the endpoints opened from it, and the supervision policy.
skysep_library(NAME runtime
  SRCS graph.cc bus.cc endpoints.cc supervision.cc
  DEPS skysep::common skysep::dds skysep::actor)
