# The replay-buffer service.
skysep_library(NAME replay SRCS replay_config.cc scene_buffer.cc DEPS skysep::common skysep::sim)
