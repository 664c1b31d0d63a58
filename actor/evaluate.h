// Runs a policy for whole episodes in one environment and collects the paper's measures.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "common/sim/metrics.h"
#include "common/sim/params.h"
#include "common/sim/policy.h"
#include "common/sim/scene.h"

namespace skysep::actor {

struct EvalResult {
  std::vector<sim::EpisodeMetrics> episodes;
  double agent_steps_per_s = 0;  // aircraft x steps per second of wall time, policy included
};

// Called about once a second with the episodes finished so far.
using EvalProgress = std::function<void(int done, int total, double agent_steps_per_s)>;

// Episodes use one env seeded with `env_seed`: the same seed gives the same scenarios whatever
// the policy. Throws what scenario generation throws.
EvalResult Evaluate(const sim::EnvParams& params, sim::Policy* policy, int episodes,
                    uint64_t env_seed, const EvalProgress& progress = {});
// One episode from each of `scenes` (imported scenarios), in order. Throws what
// sim::Env::ResetTo throws.
EvalResult Evaluate(const sim::EnvParams& params, sim::Policy* policy,
                    const std::vector<sim::Scene>& scenes, const EvalProgress& progress = {});

}  // namespace skysep::actor
