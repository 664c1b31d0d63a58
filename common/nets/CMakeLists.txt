# Policy and critic networks (LibTorch), shared by actor inference and the learner.
skysep_library(NAME nets
  SRCS networks.cc featurize.cc weights.cc precision.cc token_attention.cc
  DEPS skysep::sim ${TORCH_LIBRARIES})
target_precompile_headers(skysep_nets PRIVATE <torch/torch.h>)
# The attention kernel's loops over keys are reductions: let them vectorise (no NaN/Inf
# assumptions: masked keys are handled without infinities).
set_source_files_properties(token_attention.cc PROPERTIES SKIP_PRECOMPILE_HEADERS ON
  COMPILE_OPTIONS "-fassociative-math;-fno-signed-zeros;-fno-trapping-math")
