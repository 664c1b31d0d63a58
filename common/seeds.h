// Every random stream of a run, derived from run.seed by name, in one place. The derivations are
// part of a run's reproducibility: changing one changes every later run's numbers (the golden
// values of tests/common/seeds_test.cc hold them).
#pragma once

#include <cstdint>

namespace skysep::seeds {

inline constexpr uint64_t kPolicyMask = 0x5eed5eed5eed5eedULL;

// Env `env` of actor `actor`: its scenarios and episode RNG (env e of an evaluation or of the
// Python engine is Env(seed, 0, e)).
constexpr uint64_t Env(uint64_t run_seed, uint64_t actor, uint64_t env) {
  return run_seed + actor * 1000003ULL + env;
}
// Torch's generator in actor `actor`: its initial network and its policy's sampling noise.
constexpr uint64_t ActorTorch(uint64_t run_seed, uint64_t actor) {
  return Env(run_seed, actor, 0) ^ kPolicyMask;
}
// Torch's generator in the learner: its initial networks (rank 0's, which every rank takes) and
// rank 0's policy noise.
constexpr uint64_t LearnerTorch(uint64_t run_seed) { return run_seed; }
// Learner rank `rank` >= 1's policy noise over its own shard.
constexpr uint64_t LearnerRankNoise(uint64_t run_seed, int rank) {
  return run_seed ^ (0x9E3779B97F4A7C15ULL * static_cast<uint64_t>(rank));
}
// The replay's sampling.
constexpr uint64_t ReplaySampling(uint64_t run_seed) { return run_seed ^ 0x7e7e7e7e7e7e7e7eULL; }
// A frozen policy's own draws in evaluation (random, a stochastic checkpoint), apart from the
// scenarios of `scenario_seed`, so that the scenarios do not depend on the policy.
constexpr uint64_t EvalPolicy(uint64_t scenario_seed) { return scenario_seed ^ kPolicyMask; }
// A stress condition's own draws (observation noise, which aircraft do not cooperate, a
// super-conflict's rotation and speed), the same for every policy: `condition` is the FNV-1a
// hash of its name ("noise:0.1"), so a condition draws the same wherever it is listed.
constexpr uint64_t Stress(uint64_t scenario_seed, uint64_t condition) {
  return (scenario_seed ^ 0x57e55c0d57e55c0dULL) + 0x9E3779B97F4A7C15ULL * condition;
}

}  // namespace skysep::seeds
