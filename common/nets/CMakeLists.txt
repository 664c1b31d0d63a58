# Policy and critic networks (LibTorch), shared by actor inference and the learner.
skysep_library(NAME nets
  SRCS networks.cc featurize.cc weights.cc tensor_io.cc precision.cc token_attention.cc
  DEPS skysep::sim ${TORCH_LIBRARIES})
target_precompile_headers(skysep_nets PRIVATE <torch/torch.h>)
# The fused kernels: their loops over keys are reductions, so let them vectorise (no NaN/Inf
# assumptions: masked keys are handled without infinities); and at::parallel_for is inline code
# that runs serially unless the file itself is compiled with OpenMP (LibTorch's libgomp pool).
find_package(OpenMP REQUIRED COMPONENTS CXX)
set_source_files_properties(token_attention.cc PROPERTIES SKIP_PRECOMPILE_HEADERS ON
  COMPILE_OPTIONS "-fassociative-math;-fno-signed-zeros;-fno-trapping-math;${OpenMP_CXX_FLAGS}")
target_link_libraries(skysep_nets PUBLIC OpenMP::OpenMP_CXX)
