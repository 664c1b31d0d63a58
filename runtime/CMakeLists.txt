# What a run is made of, between the command line and the components: the run graph (roles and
# topics, declared once) and the endpoints opened from it.
skysep_library(NAME runtime
  SRCS graph.cc bus.cc
  DEPS skysep::common skysep::dds skysep::actor)
