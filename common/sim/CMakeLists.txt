# The airspace simulator and its MDP: plain data plus pure functions, Torch-free.
file(READ normstats/atcenv.txtpb SKYSEP_NORMSTATS_ATCENV)
file(READ normstats/paper.txtpb SKYSEP_NORMSTATS_PAPER)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             normstats/atcenv.txtpb normstats/paper.txtpb)
configure_file(normstats_builtin.h.in ${PROJECT_BINARY_DIR}/common/sim/normstats_builtin.h @ONLY)

skysep_library(NAME sim
  SRCS params.cc geometry.cc proximity.cc scene.cc scenario.cc dynamics.cc observation.cc normalization.cc
       metrics.cc env.cc reference_policies.cc mvp.cc mvp_bluesky.cc shield.cc
  DEPS skysep::common Eigen3::Eigen)
target_compile_options(skysep_sim PRIVATE -O3)

skysep_library(NAME render
  SRCS render.cc
  DEPS skysep::sim PkgConfig::CAIRO)
