# The SAC learner: the algorithm, batches, checkpoints, the learner loop and its runner over the
# transport seam (learner_runner.h).
skysep_library(NAME learner
  SRCS learner_config.cc sac.cc batch.cc checkpoint.cc batch_source.cc learner_loop.cc
       learner_runner.cc episode_log.cc speed.cc
  DEPS skysep::common skysep::nets skysep::wire skysep::render)
target_precompile_headers(skysep_learner REUSE_FROM skysep_nets)
