skysep_test(NAME common_test
  SRCS config_test.cc blas_env_test.cc
  DEPS skysep::common)
