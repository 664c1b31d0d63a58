# The SAC learner: the algorithm, checkpoints and the single-process trainer.
skysep_library(NAME learner SRCS learner_config.cc DEPS skysep::common)

skysep_library(NAME sac
  SRCS sac.cc batch.cc checkpoint.cc trainer.cc learner_loop.cc episode_log.cc speed.cc
  DEPS skysep::learner skysep::nets skysep::replay skysep::torch_actor skysep::render)
target_precompile_headers(skysep_sac REUSE_FROM skysep_nets)
