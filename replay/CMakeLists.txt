# The replay-buffer service.
skysep_library(NAME replay
  SRCS replay_config.cc scene_buffer.cc table_file.cc rate_limiter.cc service.cc replay_server.cc
  DEPS skysep::common skysep::sim skysep::wire)
