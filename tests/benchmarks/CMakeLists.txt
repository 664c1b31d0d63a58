skysep_benchmark(NAME blas_bench SRCS blas_bench.cc DEPS skysep::common ${TORCH_LIBRARIES})
