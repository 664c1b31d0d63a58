# The SAC learner.
skysep_library(NAME learner SRCS learner_config.cc DEPS skysep::common)
