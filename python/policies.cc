#include "python/policies.h"

#include <algorithm>
#include <cmath>

#include <optional>

#include <fmt/format.h>

#include "common/error.h"
#include "common/sim/reference_policies.h"

namespace skysep::python {

void PerEnvBatchPolicy::Act(VectorEngine& engine, double* actions) {
  if (bound_ != engine.id()) {
    per_env_.clear();
    for (int e = 0; e < engine.num_envs(); ++e) per_env_.push_back(Make(engine, e));
    seen_.assign(static_cast<size_t>(engine.num_envs()), 0);
    bound_ = engine.id();
  }
  const int m = engine.max_aircraft();
  engine.pool().For(engine.num_envs(), [&](int e) {
    const sim::Env& env = engine.env(e);
    if (engine.episode_index(e) == 0) {
      throw Error(ErrorCode::kInvalidArgument,
                  "the environment has no scenario yet: call reset() first");
    }
    if (seen_[e] != engine.episode_index(e)) {
      per_env_[e]->BeginEpisode(env.scene());
      seen_[e] = engine.episode_index(e);
    }
    const int n = env.num_aircraft();
    double* a = actions + static_cast<size_t>(e) * m * 2;
    per_env_[e]->Act(env.scene(), env.kinematics(),
                     std::span<double>(a, static_cast<size_t>(2 * n)));
    // The dynamics clip to [-1, 1]; the policy's output says so too (MVP's raw values are
    // scaled by the env's maxima and may exceed them).
    for (int k = 0; k < 2 * n; ++k) a[k] = std::clamp(a[k], -1.0, 1.0);
    std::fill(a + 2 * n, a + 2 * m, 0.0);
  });
}

ReferenceBatchPolicy::ReferenceBatchPolicy(const std::string& name, uint64_t seed)
    : name_(name), seed_(seed) {
  if (name != "no-drift" && name != "random" && !sim::ParseMvpName(name)) {
    throw Error(ErrorCode::kInvalidArgument, "policy = '" + name +
                                                 "': must be no-drift, random or an MVP (mvp, "
                                                 "mvp:SECONDS, mvp:SECONDS:MARGIN, mvp:bluesky)");
  }
}

std::unique_ptr<sim::Policy> ReferenceBatchPolicy::Make(const VectorEngine& engine, int e) {
  return sim::MakeReferencePolicy(name_, sim::EnvSeed(seed_, 0, static_cast<uint64_t>(e)),
                                  engine.params());
}

ShieldBatchPolicy::ShieldBatchPolicy(BatchPolicy* inner, const std::string& mvp, double horizon_s)
    : inner_(inner), mvp_name_(mvp), horizon_s_(horizon_s) {
  if (!(horizon_s > 0) || horizon_s > 3600) {
    throw Error(ErrorCode::kInvalidArgument,
                fmt::format("Shield(horizon_s = {}): must be in (0, 3600] seconds", horizon_s));
  }
  const auto options = mvp.rfind("mvp:bluesky", 0) == 0 ? std::nullopt : sim::ParseMvpName(mvp);
  if (!options) {
    throw Error(ErrorCode::kInvalidArgument,
                "Shield(mvp = '" + mvp + "'): must be mvp, mvp:SECONDS or mvp:SECONDS:MARGIN");
  }
  mvp_ = *options;
}

void ShieldBatchPolicy::Act(VectorEngine& engine, double* actions) {
  inner_->Act(engine, actions);
  if (bound_ != engine.id()) {
    overridden_before_ = overridden();
    decisions_before_ = decisions();
    per_env_.clear();
    for (int e = 0; e < engine.num_envs(); ++e)
      per_env_.emplace_back(engine.params(), mvp_, horizon_s_);
    seen_.assign(static_cast<size_t>(engine.num_envs()), 0);
    bound_ = engine.id();
  }
  const int m = engine.max_aircraft();
  engine.pool().For(engine.num_envs(), [&](int e) {
    const sim::Env& env = engine.env(e);
    if (seen_[e] != engine.episode_index(e)) {
      per_env_[e].BeginEpisode(env.scene());
      seen_[e] = engine.episode_index(e);
    }
    double* a = actions + static_cast<size_t>(e) * m * 2;
    per_env_[e].Apply(env.scene(), env.kinematics(),
                      std::span<double>(a, static_cast<size_t>(2 * env.num_aircraft())));
  });
}

int64_t ShieldBatchPolicy::overridden() const {
  int64_t sum = overridden_before_;
  for (const auto& s : per_env_) sum += s.overridden();
  return sum;
}

int64_t ShieldBatchPolicy::decisions() const {
  int64_t sum = decisions_before_;
  for (const auto& s : per_env_) sum += s.decisions();
  return sum;
}

}  // namespace skysep::python
