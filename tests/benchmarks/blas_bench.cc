// GEMM throughput of the BLAS LibTorch uses, at the learner's shape (2048x256 by 256x256).
// Prints the active OpenBLAS kernel first. Run: build/bench/blas_bench
#include <cstdio>

#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include "common/blas_env.h"

namespace {

void BM_Gemm2048x256x256(benchmark::State& state) {
  torch::set_num_threads(static_cast<int>(state.range(0)));
  torch::NoGradGuard no_grad;
  const auto a = torch::randn({2048, 256});
  const auto b = torch::randn({256, 256});
  for (auto _ : state) {
    auto c = torch::mm(a, b);
    benchmark::DoNotOptimize(c.data_ptr<float>());
  }
  const double flops = 2.0 * 2048 * 256 * 256;
  state.counters["GFLOP/s"] = benchmark::Counter(
      flops * static_cast<double>(state.iterations()) / 1e9, benchmark::Counter::kIsRate);
  state.counters["threads"] = static_cast<double>(state.range(0));
}
BENCHMARK(BM_Gemm2048x256x256)->Arg(1)->Arg(2)->UseRealTime()->MinTime(1.0);

}  // namespace

int main(int argc, char** argv) {
  skysep::EnsureFastBlasEnvironment(argv);
  const std::string core = skysep::BlasCoreName();
  std::printf("BLAS: %s; OPENBLAS_CORETYPE=%s; OMP_WAIT_POLICY=%s\n",
              core.empty() ? "not OpenBLAS" : ("OpenBLAS, " + core + " kernel").c_str(),
              std::getenv("OPENBLAS_CORETYPE") ? std::getenv("OPENBLAS_CORETYPE") : "(unset)",
              std::getenv("OMP_WAIT_POLICY") ? std::getenv("OMP_WAIT_POLICY") : "(unset)");
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
