skysep_test(NAME bluesky_scn_test
  SRCS scn_test.cc
  DEPS skysep::bluesky skysep::actor)
