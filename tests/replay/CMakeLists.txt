skysep_test(NAME replay_test
  SRCS scene_buffer_test.cc rate_limiter_test.cc service_test.cc replay_server_test.cc
  DEPS skysep::replay)
