skysep_test(NAME replay_test SRCS scene_buffer_test.cc DEPS skysep::replay)
