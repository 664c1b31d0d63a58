skysep_test(NAME dds_integration_test
  SRCS dds_smoke_test.cc transport_test.cc
  DEPS skysep::dds
  LABELS integration)
