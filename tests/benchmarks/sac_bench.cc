// One SAC update per architecture, at 2048 agent rows and at 2048 joint steps (x 20 aircraft),
// with 1 and 2 LibTorch threads, in fp32 and bf16; and the matrix-product bound: the FNN
// update's GEMM FLOPs run as plain 2048x256x256 products at the same precision. Run:
// build/bench/sac_bench (see tests/benchmarks/sac_bench.sh for the comparison with Python
// PyTorch; `skysep bench` measures the same on a user's machine).
#include <cstdio>
#include <cstring>
#include <string>

#include <torch/csrc/autograd/profiler_legacy.h>

#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include "common/blas_env.h"
#include "common/heap.h"
#include "common/nets/networks.h"
#include "common/nets/token_attention.h"
#include "learner/speed.h"

namespace skysep {
namespace {

// Args: architecture, joint (0 = agent rows, 1 = joint steps), threads, bf16 (0 or 1).
// With `purge`, the heap's freed pages are handed back before every update (common/heap.h):
// the most a ReturnFreedPages can cost the update after it (the learner calls it once per
// checkpoint cadence, every learner.checkpoint_every_updates updates).
void RunSacUpdate(benchmark::State& state, bool purge) {
  const auto arch = static_cast<pb::Architecture>(state.range(0));
  const bool joint = state.range(1) != 0;
  const bool bf16 = state.range(3) != 0;
  torch::set_num_threads(static_cast<int>(state.range(2)));
  learner::UpdateBench bench(arch, joint ? pb::JOINT_STEPS : pb::AGENT_ROWS, bf16);
  bench.Update();  // warm-up: allocator, Adam state
  for (auto _ : state) {
    if (purge) {
      state.PauseTiming();
      heap::ReturnFreedPages();
      state.ResumeTiming();
    }
    bench.Update();
  }
  state.counters["rows"] = static_cast<double>(bench.rows());
  state.counters["threads"] = static_cast<double>(state.range(2));
  state.SetLabel(std::string(nets::ArchitectureName(arch)) + (joint ? " joint" : " rows") +
                 (bf16 ? " bf16" : " fp32") + (purge ? ", pages returned before each" : ""));
}

void BM_SacUpdate(benchmark::State& state) { RunSacUpdate(state, false); }
// BM_SacUpdate after ReturnFreedPages every time. Same arguments.
void BM_SacUpdateAfterPurge(benchmark::State& state) { RunSacUpdate(state, true); }

// Args: rows, threads, bf16.
void BM_GemmBoundOfFnnUpdate(benchmark::State& state) {
  torch::set_num_threads(static_cast<int>(state.range(1)));
  const double rows = static_cast<double>(state.range(0));
  const auto dtype = state.range(2) != 0 ? torch::kBFloat16 : torch::kFloat;
  torch::NoGradGuard g;
  const auto a = torch::randn({2048, 256}).to(dtype);
  const auto b = torch::randn({256, 256}).to(dtype);
  const double per_mm = 2.0 * 2048 * 256 * 256;
  const int mms = static_cast<int>(learner::FnnUpdateFlops(rows, 18, 256) / per_mm + 0.5);
  for (auto _ : state) {
    for (int k = 0; k < mms; ++k) benchmark::DoNotOptimize(torch::mm(a, b).data_ptr());
  }
  state.counters["GFLOP"] = mms * per_mm / 1e9;
  state.counters["threads"] = static_cast<double>(state.range(1));
  state.SetLabel(state.range(2) != 0 ? "bf16" : "fp32");
}

// The fused attention kernel alone at 40,960 rows x 20 keys x 5 values, 3 heads. Args: threads,
// backward (0 or 1).
void BM_TokenAttention(benchmark::State& state) {
  torch::set_num_threads(static_cast<int>(state.range(0)));
  const bool backward = state.range(1) != 0;
  torch::manual_seed(1);
  const auto keys = torch::randn({40960, 20, 5});
  const auto valid = torch::rand({40960, 20}) > 0.05;
  const auto qk = torch::randn({40960, 3, 5}, torch::requires_grad(backward));
  for (auto _ : state) {
    auto out = nets::TokenAttention(qk, keys, valid, 0.45);
    if (backward) out.sum().backward();
    benchmark::DoNotOptimize(out.data_ptr());
  }
  state.SetLabel(backward ? "forward + backward" : "forward");
}

void Register() {
  for (int arch : {pb::REL_FNN, pb::REL_TRANSFORMER}) {
    benchmark::RegisterBenchmark("BM_SacUpdateAfterPurge", BM_SacUpdateAfterPurge)
        ->Args({arch, 0, 1, 0})
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime()
        ->MinTime(2);
  }
  benchmark::RegisterBenchmark("BM_SacUpdateAfterPurge", BM_SacUpdateAfterPurge)
      ->Args({pb::REL_FNN, 1, 1, 0})
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime()
      ->Iterations(3);
  for (int threads : {1, 2}) {
    for (int backward : {0, 1}) {
      benchmark::RegisterBenchmark("BM_TokenAttention", BM_TokenAttention)
          ->Args({threads, backward})
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime()
          ->MinTime(1);
    }
  }
  for (int bf16 : {0, 1}) {
    for (int threads : {1, 2}) {
      benchmark::RegisterBenchmark("BM_GemmBoundOfFnnUpdate", BM_GemmBoundOfFnnUpdate)
          ->Args({2048, threads, bf16})
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime()
          ->MinTime(2);
      for (int arch : {pb::ABS_FNN, pb::REL_FNN, pb::ABS_TRANSFORMER, pb::REL_TRANSFORMER}) {
        benchmark::RegisterBenchmark("BM_SacUpdate", BM_SacUpdate)
            ->Args({arch, 0, threads, bf16})
            ->Unit(benchmark::kMillisecond)
            ->UseRealTime()
            ->MinTime(2);
      }
    }
    for (int threads : {1, 2}) {
      benchmark::RegisterBenchmark("BM_GemmBoundOfFnnUpdate", BM_GemmBoundOfFnnUpdate)
          ->Args({40960, threads, bf16})
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime()
          ->Iterations(3);
      for (int arch : {pb::ABS_FNN, pb::REL_FNN, pb::ABS_TRANSFORMER, pb::REL_TRANSFORMER}) {
        benchmark::RegisterBenchmark("BM_SacUpdate", BM_SacUpdate)
            ->Args({arch, 1, threads, bf16})
            ->Unit(benchmark::kMillisecond)
            ->UseRealTime()
            ->Iterations(3);
      }
    }
  }
}

}  // namespace
}  // namespace skysep

// --profile=ARCH,MODE,PRECISION,FILE (e.g. rel-transformer,joint,bf16,/tmp/u.trace): one update
// under LibTorch's profiler, written as a Chrome trace; tests/benchmarks/trace_summary.py sums it
// by operator.
int Profile(const std::string& spec) {
  std::vector<std::string> f;
  for (size_t p = 0, q; p <= spec.size(); p = q + 1) {
    q = spec.find(',', p);
    if (q == std::string::npos) q = spec.size();
    f.push_back(spec.substr(p, q - p));
  }
  if (f.size() != 4) {
    std::fprintf(stderr, "--profile=ARCH,joint|rows,fp32|bf16,FILE\n");
    return 2;
  }
  skysep::pb::Architecture arch = skysep::pb::REL_FNN;
  for (auto a : {skysep::pb::ABS_FNN, skysep::pb::REL_FNN, skysep::pb::ABS_TRANSFORMER,
                 skysep::pb::REL_TRANSFORMER}) {
    if (f[0] == skysep::nets::ArchitectureName(a)) arch = a;
  }
  torch::set_num_threads(2);
  skysep::learner::UpdateBench bench(
      arch, f[1] == "joint" ? skysep::pb::JOINT_STEPS : skysep::pb::AGENT_ROWS, f[2] == "bf16");
  bench.Update();
  bench.Update();
  {
    torch::autograd::profiler::RecordProfile guard(f[3]);
    bench.Update();
  }
  std::printf("trace of one %s %s %s update in %s\n", f[0].c_str(), f[1].c_str(), f[2].c_str(),
              f[3].c_str());
  return 0;
}

int main(int argc, char** argv) {
  skysep::EnsureFastBlasEnvironment(argv);
  std::printf("BLAS: OpenBLAS %s kernel\n", skysep::BlasCoreName().c_str());
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], "--profile=", 10) == 0) return Profile(argv[i] + 10);
  }
  skysep::Register();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
