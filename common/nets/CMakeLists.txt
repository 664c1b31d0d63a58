# Policy and critic networks (LibTorch), shared by actor inference and the learner.
skysep_library(NAME nets
  SRCS networks.cc featurize.cc weights.cc
  DEPS skysep::sim ${TORCH_LIBRARIES})
target_precompile_headers(skysep_nets PRIVATE <torch/torch.h>)
