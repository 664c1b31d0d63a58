#include "actor/evaluate.h"

#include <chrono>

#include "common/sim/env.h"

namespace skysep::actor {
namespace {

// `episodes` episodes of `env`, each begun by reset(e).
template <typename Reset>
EvalResult Run(sim::Env* env, sim::Policy* policy, int episodes, const Reset& reset,
               const EvalProgress& progress) {
  using Clock = std::chrono::steady_clock;
  std::vector<double> actions;
  EvalResult result;
  const auto start = Clock::now();
  auto last_report = start;
  int64_t agent_steps = 0;
  const auto rate = [&] {
    const double s = std::chrono::duration<double>(Clock::now() - start).count();
    return s > 0 ? agent_steps / s : 0.0;
  };
  for (int e = 0; e < episodes; ++e) {
    reset(e);
    policy->BeginEpisode(env->scene());
    actions.resize(static_cast<size_t>(2 * env->num_aircraft()));
    while (!env->done()) {
      policy->Act(env->scene(), env->kinematics(), actions);
      env->Step(actions);
      agent_steps += env->num_aircraft();
    }
    result.episodes.push_back(env->episode_metrics());
    if (progress && Clock::now() - last_report >= std::chrono::seconds(1)) {
      last_report = Clock::now();
      progress(e + 1, episodes, rate());
    }
  }
  result.agent_steps_per_s = rate();
  return result;
}

}  // namespace

EvalResult Evaluate(const sim::EnvParams& params, sim::Policy* policy, int episodes,
                    uint64_t env_seed, const EvalProgress& progress) {
  sim::Env env(params, env_seed);
  return Run(
      &env, policy, episodes, [&](int) { env.Reset(); }, progress);
}

EvalResult Evaluate(const sim::EnvParams& params, sim::Policy* policy,
                    const std::vector<sim::Scene>& scenes, const EvalProgress& progress) {
  sim::Env env(params, 0);
  return Run(
      &env, policy, static_cast<int>(scenes.size()),
      [&](int e) { env.ResetTo(scenes[static_cast<size_t>(e)]); }, progress);
}

}  // namespace skysep::actor
