# The airspace simulator and its MDP: plain data plus pure functions, Torch-free.
skysep_library(NAME sim
  SRCS params.cc
  DEPS skysep::common Eigen3::Eigen)
