# The SAC learner: the algorithm, batches, checkpoints, the learner loop and its runner over the
# transport seam (learner_runner.h).
skysep_library(NAME learner
  SRCS learner_config.cc sac.cc batch.cc checkpoint.cc legacy_archive.cc batch_source.cc
       learner_loop.cc learner_runner.cc episode_log.cc speed.cc gloo_group.cc bus_store.cc
       tensorboard.cc
  DEPS skysep::common skysep::nets skysep::wire skysep::render ZLIB::ZLIB)
# c10d's Gloo process group: Debian's LibTorch is built with it; its headers need Gloo's
# (libgloo-dev) and USE_C10D_GLOO.
find_path(SKYSEP_GLOO_INCLUDE gloo/config.h)
if(NOT SKYSEP_GLOO_INCLUDE)
  message(FATAL_ERROR "Gloo's headers not found: install the Debian package 'libgloo-dev' "
                      "(deploy/install-deps.sh installs everything).")
endif()
set_source_files_properties(gloo_group.cc PROPERTIES COMPILE_DEFINITIONS USE_C10D_GLOO)
# LibTorch's header precompiled for the units that use tensors; loading it costs a unit without
# them about 4.5 CPU-s, more than such a unit's whole compile.
target_precompile_headers(skysep_learner REUSE_FROM skysep_nets)
set_source_files_properties(learner_config.cc batch_source.cc episode_log.cc bus_store.cc
                            legacy_archive.cc PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
