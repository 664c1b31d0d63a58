// One episode of a real env as the step records an actor sends (wire::AppendRecord), for
// tests of what consumes them. Header-only, torch-free.
#pragma once

#include <vector>

#include "common/sim/env.h"
#include "common/sim/reference_policies.h"
#include "common/step_codec.h"
#include "proto/wire.pb.h"

namespace skysep::testing {

// `steps` random-policy steps of `n` aircraft (scenario seed 100 + episode), then the final state.
inline pb::StepBatch EpisodeBatch(uint32_t actor, uint64_t episode, int n = 4, int steps = 10,
                                  uint64_t policy_version = 0) {
  pb::EnvConfig c;
  c.set_num_aircraft(n);
  c.set_episode_steps(steps);
  const sim::EnvParams p = sim::ResolveEnvParams(c);
  sim::Env env(p, 100 + episode);
  sim::RandomPolicy policy(episode);
  std::vector<double> a(static_cast<size_t>(2 * n));
  pb::StepBatch out;
  env.Reset();
  while (!env.done()) {
    const sim::Scene before = env.scene();
    const int step = env.step_index();
    policy.Act(env.scene(), env.kinematics(), a);
    env.Step(a);
    wire::AppendRecord(&out, actor, 0, episode, step, policy_version, before, a, env.rewards());
  }
  wire::AppendRecord(&out, actor, 0, episode, env.step_index(), policy_version, env.scene());
  return out;
}

}  // namespace skysep::testing
