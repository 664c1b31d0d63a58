# BlueSky (TU Delft's air-traffic simulator): its scenario files out and in, Torch-free. The
# plugin that flies a skysep policy in BlueSky is Python (plugins/, README.md).
skysep_library(NAME bluesky
  SRCS geo.cc scn.cc
  DEPS skysep::sim)
