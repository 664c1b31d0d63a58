// Simulator speed: one env step with reward, each observation builder, and the actor's hot
// path (step + reward + relative observation, normalised), at N = 10 to 1,000 aircraft at the
// training density. The second argument of the step benchmarks picks the pair index
// (0 = auto, 1 = all pairs, 2 = grid; common/sim/proximity.h), "Proximity" below.
// Run: build/bench/sim_bench   (agent_steps/s = aircraft x steps per second, one core)
#include <memory>
#include <vector>

#include <benchmark/benchmark.h>

#include "common/sim/dynamics.h"
#include "common/sim/env.h"
#include "common/sim/metrics.h"
#include "common/sim/normalization.h"
#include "common/sim/observation.h"
#include "common/sim/rng.h"
#include "common/sim/scenario.h"

namespace skysep::sim {
namespace {

EnvParams Params(int n) {
  pb::EnvConfig c;
  c.set_num_aircraft(n);
  // The density of 20 aircraft in 10,000 km^2 at every N (the sweeps' rule).
  c.set_airspace_area_m2(1e10 * n / 20.0);
  return ResolveEnvParams(c);
}

struct Fixture {
  explicit Fixture(int n, int64_t mode = 0) : params(Params(n)) {
    Rng rng(1);
    scene = GenerateScenario(params, &rng);
    start = scene;
    kin.proximity = static_cast<Proximity::Mode>(mode);
    ComputeKinematics(scene, &kin);
    actions.resize(static_cast<size_t>(2 * n * 64));
    for (double& a : actions) a = 0.33 * rng.Normal();
    rewards.resize(static_cast<size_t>(n));
  }
  // Step k of episodes of the scenario: every episode_steps steps it starts again from its
  // first state, so the timer measures scenes as an episode flies them (one scene flown for all
  // of the timer's steps, ~10,000 at N = 1,000, spreads far beyond its airspace). True when the
  // scene was reset (the caller starts what it accumulates per episode again).
  bool Step(int64_t k) {
    const bool reset = k > 0 && k % params.episode_steps == 0;
    if (reset) scene = start;
    StepDynamics(params, Actions(k), &scene, &kin);
    return reset;
  }
  std::span<const double> Actions(int64_t k) const {
    const size_t w = static_cast<size_t>(2 * params.num_aircraft);
    return std::span<const double>(actions).subspan((static_cast<size_t>(k) % 64) * w, w);
  }
  EnvParams params;
  Scene scene, start;
  Kinematics kin;
  std::vector<double> actions;
  std::vector<float> rewards;
};

void SetRate(benchmark::State& state, int n) {
  state.counters["agent_steps/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * n, benchmark::Counter::kIsRate);
}

void BM_StepWithReward(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  Fixture f(n, state.range(1));
  int64_t k = 0;
  for (auto _ : state) {
    f.Step(k++);
    benchmark::DoNotOptimize(ComputeRewards(f.params, f.kin, f.rewards));
  }
  SetRate(state, n);
}

// What the safety and efficiency measures add to a step (Env::Step runs both); compare with
// BM_StepWithReward of the same run.
void BM_StepRewardSafety(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  Fixture f(n, state.range(1));
  SafetyAccumulator acc;
  acc.Begin(f.params, f.scene, f.kin);
  int64_t k = 0;
  double los = 0;
  for (auto _ : state) {
    if (f.Step(k++)) {
      los += acc.Result().los_events;
      acc.Begin(f.params, f.scene, f.kin);
    }
    benchmark::DoNotOptimize(ComputeRewards(f.params, f.kin, f.rewards));
    acc.Add(f.scene, f.kin);
  }
  benchmark::DoNotOptimize(los + acc.Result().los_events);
  SetRate(state, n);
}

void BM_StepRewardRelObs(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  Fixture f(n, state.range(1));
  pb::EnvConfig env;
  const Normalizer norm = LoadNormalizer(env, f.params);
  std::vector<float> obs(static_cast<size_t>(n * ObsWidth(ObsView::kRelFnn, f.params)));
  int64_t k = 0;
  for (auto _ : state) {
    f.Step(k++);
    benchmark::DoNotOptimize(ComputeRewards(f.params, f.kin, f.rewards));
    BuildObservation(ObsView::kRelFnn, f.params, f.scene, f.kin, obs);
    norm.For(ObsView::kRelFnn).Apply(obs);
    benchmark::DoNotOptimize(obs.data());
  }
  SetRate(state, n);
}

void BM_Kinematics(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  Fixture f(n);
  for (auto _ : state) {
    ComputeKinematics(f.scene, &f.kin);
    benchmark::DoNotOptimize(f.kin.near.size());
  }
  SetRate(state, n);
}

template <ObsView kView>
void BM_Observation(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  Fixture f(n);
  std::vector<float> obs(static_cast<size_t>(n * ObsWidth(kView, f.params)));
  for (auto _ : state) {
    BuildObservation(kView, f.params, f.scene, f.kin, obs);
    benchmark::DoNotOptimize(obs.data());
  }
  SetRate(state, n);
}

// An observation builder over 64 different scenes in turn: what a batch of envs asks of it
// (BM_Observation repeats one scene, so its data-dependent branches are always predicted).
template <ObsView kView>
void BM_ObservationManyScenes(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const EnvParams params = Params(n);
  Rng rng(2);
  std::vector<Scene> scenes;
  std::vector<Kinematics> kins(64);
  for (int k = 0; k < 64; ++k) {
    scenes.push_back(GenerateScenario(params, &rng));
    ComputeKinematics(scenes.back(), &kins[static_cast<size_t>(k)]);
  }
  std::vector<float> obs(static_cast<size_t>(n * ObsWidth(kView, params)));
  int64_t k = 0;
  for (auto _ : state) {
    const size_t e = static_cast<size_t>(k++ % 64);
    BuildObservation(kView, params, scenes[e], kins[e], obs);
    benchmark::DoNotOptimize(obs.data());
  }
  SetRate(state, n);
}

// The whole env loop of 64 envs in turn (the work of skysep.VectorEnv(64) without Python):
// Env::Step (dynamics, reward, the episode's measures), the relative observation normalised,
// and a new scenario every 150 steps.
void BM_EnvLoopRelObs(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const EnvParams params = Params(n);
  pb::EnvConfig env_config;
  const Normalizer norm = LoadNormalizer(env_config, params);
  std::vector<std::unique_ptr<Env>> envs;
  for (int e = 0; e < 64; ++e) {
    envs.push_back(std::make_unique<Env>(params, EnvSeed(1, 0, static_cast<uint64_t>(e))));
    envs.back()->Reset();
  }
  Fixture f(n);
  std::vector<float> obs(static_cast<size_t>(n * ObsWidth(ObsView::kRelFnn, params)));
  int64_t k = 0;
  for (auto _ : state) {
    Env& env = *envs[static_cast<size_t>(k % 64)];
    if (env.done()) env.Reset();
    env.Step(f.Actions(k++));
    BuildObservation(ObsView::kRelFnn, params, env.scene(), env.kinematics(), obs);
    norm.For(ObsView::kRelFnn).Apply(obs);
    benchmark::DoNotOptimize(obs.data());
  }
  SetRate(state, n);
}

#define SKYSEP_SIZES ->Arg(10)->Arg(20)->Arg(40)
// Proximity: auto at every N, and both indexes where the switch (kGridMinAircraft) is decided
// and at N = 1,000 (all pairs there is what the simulator cost before the grid).
#define SKYSEP_STEP_SIZES \
  ->Args({10, 0})         \
      ->Args({20, 0})     \
      ->Args({40, 0})     \
      ->Args({100, 0})    \
      ->Args({1000, 0})   \
      ->Args({20, 1})     \
      ->Args({20, 2})     \
      ->Args({32, 1})     \
      ->Args({32, 2})     \
      ->Args({48, 1})     \
      ->Args({48, 2})     \
      ->Args({64, 1})     \
      ->Args({64, 2})     \
      ->Args({100, 1})    \
      ->Args({100, 2})    \
      ->Args({200, 1})    \
      ->Args({200, 2})    \
      ->Args({1000, 1})
BENCHMARK(BM_StepWithReward) SKYSEP_STEP_SIZES;
BENCHMARK(BM_StepRewardSafety) SKYSEP_STEP_SIZES;
BENCHMARK(BM_StepRewardRelObs) SKYSEP_STEP_SIZES;
BENCHMARK(BM_Kinematics) SKYSEP_SIZES;
BENCHMARK_TEMPLATE(BM_Observation, ObsView::kAbsFnn) SKYSEP_SIZES;
BENCHMARK_TEMPLATE(BM_Observation, ObsView::kRelFnn) SKYSEP_SIZES;
BENCHMARK_TEMPLATE(BM_Observation, ObsView::kAbsTokens) SKYSEP_SIZES;
BENCHMARK_TEMPLATE(BM_Observation, ObsView::kRelTokens) SKYSEP_SIZES;
BENCHMARK_TEMPLATE(BM_ObservationManyScenes, ObsView::kAbsFnn) SKYSEP_SIZES->Arg(100)->Arg(1000);
BENCHMARK_TEMPLATE(BM_ObservationManyScenes, ObsView::kRelFnn) SKYSEP_SIZES->Arg(100)->Arg(1000);
BENCHMARK(BM_EnvLoopRelObs) SKYSEP_SIZES;

}  // namespace
}  // namespace skysep::sim

BENCHMARK_MAIN();
