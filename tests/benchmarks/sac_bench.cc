// One SAC update per architecture, at 2048 agent rows and at 2048 joint steps (x 20 aircraft),
// with 1 and 2 LibTorch threads; and the matrix-product bound: the FNN update's GEMM FLOPs run
// as plain 2048x256x256 products. Run: build/bench/sac_bench (see tests/benchmarks/sac_bench.sh
// for the comparison with Python PyTorch).
#include <cstdio>

#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include "common/blas_env.h"
#include "common/nets/featurize.h"
#include "common/sim/normalization.h"
#include "common/sim/scenario.h"
#include "learner/sac.h"

namespace skysep {
namespace {

struct Fixture {
  explicit Fixture(pb::Architecture a, bool joint) {
    pb::EnvConfig env;
    params = sim::ResolveEnvParams(env);
    norm = std::make_unique<sim::Normalizer>(sim::LoadNormalizer(env, params));
    feat = std::make_unique<nets::Featurizer>(a, params, *norm);
    sim::Rng rng(1);
    std::vector<sim::Scene> s, s2;
    std::vector<int> agents;
    for (int k = 0; k < 2048; ++k) {
      s.push_back(sim::GenerateScenario(params, &rng));
      s2.push_back(s.back());
      agents.push_back(k % 20);
    }
    batch.obs = joint ? feat->AllAircraft(s) : feat->OneAircraft(s, agents);
    batch.next_obs = joint ? feat->AllAircraft(s2) : feat->OneAircraft(s2, agents);
    const int64_t r = batch.obs.rows();
    batch.action = torch::rand({r, 2}) * 2 - 1;
    batch.reward = -torch::rand({r, 1});
    batch.not_done = torch::ones({r, 1});
    pb::LearnerConfig lc;
    sac = std::make_unique<learner::Sac>(lc, feat->Spec(256));
  }
  sim::EnvParams params;
  std::unique_ptr<sim::Normalizer> norm;
  std::unique_ptr<nets::Featurizer> feat;
  learner::Batch batch;
  std::unique_ptr<learner::Sac> sac;
};

// Args: architecture, joint (0 = agent rows, 1 = joint steps), threads.
void BM_SacUpdate(benchmark::State& state) {
  const auto arch = static_cast<pb::Architecture>(state.range(0));
  const bool joint = state.range(1) != 0;
  torch::set_num_threads(static_cast<int>(state.range(2)));
  Fixture f(arch, joint);
  f.sac->Update(f.batch);  // warm-up: allocator, Adam state
  for (auto _ : state) f.sac->Update(f.batch);
  state.counters["rows"] = static_cast<double>(f.batch.obs.rows());
  state.counters["threads"] = static_cast<double>(state.range(2));
  state.SetLabel(std::string(nets::ArchitectureName(arch)) + (joint ? " joint" : " rows"));
}

// GEMM FLOPs of one FNN update at R rows, D inputs, H hidden, counting 2 R in out per Linear
// forward and twice that for a backward pass with weight gradients: target (actor + 2 critic
// forwards), critics (2 x forward + backward), actor loss (actor + 2 critic forwards, actor
// backward, and the critics' input gradients only, their weights being frozen).
double FnnUpdateFlops(double r, double d, double h) {
  const double actor = 2 * r * (d * h + h * h + 2 * h * 2);
  const double critic = 2 * r * ((d + 2) * h + h * h + h);
  const double target = actor + 2 * critic;
  const double critics = 2 * 3 * critic;
  const double actor_loss = (actor + 2 * critic) + 2 * actor + 2 * critic;
  return target + critics + actor_loss;
}

void BM_GemmBoundOfFnnUpdate(benchmark::State& state) {
  torch::set_num_threads(static_cast<int>(state.range(1)));
  const double rows = static_cast<double>(state.range(0));
  torch::NoGradGuard g;
  const auto a = torch::randn({2048, 256});
  const auto b = torch::randn({256, 256});
  const double per_mm = 2.0 * 2048 * 256 * 256;
  const int mms = static_cast<int>(FnnUpdateFlops(rows, 18, 256) / per_mm + 0.5);
  for (auto _ : state) {
    for (int k = 0; k < mms; ++k) benchmark::DoNotOptimize(torch::mm(a, b).data_ptr<float>());
  }
  state.counters["GFLOP"] = mms * per_mm / 1e9;
  state.counters["threads"] = static_cast<double>(state.range(1));
}

void Register() {
  for (int threads : {1, 2}) {
    benchmark::RegisterBenchmark("BM_GemmBoundOfFnnUpdate", BM_GemmBoundOfFnnUpdate)
        ->Args({2048, threads})->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2);
    for (int arch : {pb::ABS_FNN, pb::REL_FNN, pb::ABS_TRANSFORMER, pb::REL_TRANSFORMER}) {
      benchmark::RegisterBenchmark("BM_SacUpdate", BM_SacUpdate)
          ->Args({arch, 0, threads})->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2);
    }
  }
  for (int threads : {1, 2}) {
    benchmark::RegisterBenchmark("BM_GemmBoundOfFnnUpdate", BM_GemmBoundOfFnnUpdate)
        ->Args({40960, threads})->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);
    for (int arch : {pb::ABS_FNN, pb::REL_FNN, pb::ABS_TRANSFORMER, pb::REL_TRANSFORMER}) {
      benchmark::RegisterBenchmark("BM_SacUpdate", BM_SacUpdate)
          ->Args({arch, 1, threads})->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);
    }
  }
}

}  // namespace
}  // namespace skysep

int main(int argc, char** argv) {
  skysep::EnsureFastBlasEnvironment(argv);
  std::printf("BLAS: OpenBLAS %s kernel\n", skysep::BlasCoreName().c_str());
  skysep::Register();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
