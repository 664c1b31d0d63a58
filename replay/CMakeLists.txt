# The replay-buffer service.
skysep_library(NAME replay SRCS replay_config.cc DEPS skysep::common)
