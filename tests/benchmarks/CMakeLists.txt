skysep_benchmark(NAME blas_bench SRCS blas_bench.cc DEPS skysep::common ${TORCH_LIBRARIES})
skysep_benchmark(NAME sim_bench SRCS sim_bench.cc DEPS skysep::sim)
target_compile_options(sim_bench PRIVATE -O3)
skysep_benchmark(NAME sac_bench SRCS sac_bench.cc DEPS skysep::sac)
