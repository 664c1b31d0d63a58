#include "actor/actor_loop.h"

#include <cmath>

#include <algorithm>

#include <fmt/format.h>

#include "actor/torch_policy.h"
#include "actor/trajectory.h"
#include "common/seeds.h"
#include "common/error.h"
#include "common/nets/featurize.h"
#include "common/nets/weights.h"
#include "common/wire_checks.h"
#include "common/sim/reference_policies.h"
#include "common/sim/rng.h"
#include "common/step_codec.h"

namespace skysep::actor {

ActorLoop::ActorLoop(const pb::Config& config, uint32_t actor_id, Publisher<pb::StepBatch>* steps,
                     Publisher<pb::EpisodeReport>* episodes)
    : config_(config), actor_id_(actor_id), steps_(steps), episodes_out_(episodes) {
  params_ = sim::ResolveEnvParams(config.env());
  normalizer_ = std::make_unique<sim::Normalizer>(sim::LoadNormalizer(config.env(), params_));
  featurizer_ =
      std::make_unique<nets::Featurizer>(config.learner().architecture(), params_, *normalizer_);
  featurizer_->set_nearest_keys(config.learner().attention_k());
  torch::manual_seed(seeds::ActorTorch(config.run().seed(), actor_id));
  policy_ = std::make_unique<TorchPolicy>(nets::Actor(featurizer_->Spec(config.learner())),
                                          featurizer_.get(), /*deterministic=*/false);
  for (int e = 0; e < config.actor().num_envs(); ++e) {
    envs_.emplace_back(params_,
                       sim::EnvSeed(config.run().seed(), actor_id, static_cast<uint64_t>(e)));
    episode_rng_.push_back(envs_.back().rng_state());
    envs_.back().Reset();
    episode_ids_.push_back(0);
  }
  if (config.actor().shield_horizon_s() > 0) {
    const auto mvp = sim::ParseMvpName(config.actor().shield_mvp());
    SKYSEP_CHECK(mvp.has_value(), "actor.shield_mvp is validated at start-up");
    for (size_t e = 0; e < envs_.size(); ++e) {
      shields_.emplace_back(params_, *mvp, config.actor().shield_horizon_s());
      shield_at_start_.push_back(0);
      BeginShield(e);
    }
  }
}

void ActorLoop::BeginShield(size_t e) {
  if (shields_.empty()) return;
  shields_[e].BeginEpisode(envs_[e].scene());
  shield_at_start_[e] = shields_[e].overridden();
}

int64_t ActorLoop::shield_overrides() const {
  int64_t sum = 0;
  for (const auto& s : shields_) sum += s.overridden();
  return sum;
}

int64_t ActorLoop::shield_decisions() const {
  int64_t sum = 0;
  for (const auto& s : shields_) sum += s.decisions();
  return sum;
}

ActorLoop::~ActorLoop() = default;

void ActorLoop::RestartEpisodes(const std::vector<sim::Rng::State>& states, uint64_t episode) {
  if (states.size() != envs_.size()) {
    throw Error(ErrorCode::kInvalidArgument,
                fmt::format("{} env RNG states for {} envs", states.size(), envs_.size()));
  }
  for (size_t e = 0; e < envs_.size(); ++e) {
    envs_[e].set_rng_state(states[e]);
    episode_rng_[e] = states[e];
    envs_[e].Reset();
    episode_ids_[e] = episode;
    BeginShield(e);
  }
}

void ActorLoop::ApplyWeights(const pb::Weights& w) {
  if (w.version() > wire::kMaxWeightsVersion) {
    throw Error(ErrorCode::kInvalidArgument,
                fmt::format("weights version {}: above {} (2^40), more updates than any run makes",
                            w.version(), wire::kMaxWeightsVersion));
  }
  if (has_weights_ && w.version() == version_) return;
  nets::ImportActorWeights(w.blob(), policy_->mutable_actor());
  version_ = w.version();
  has_weights_ = true;
}

void ActorLoop::Step() {
  const size_t e_count = envs_.size();
  std::vector<sim::Scene> scenes(e_count);
  std::vector<size_t> offset(e_count + 1, 0);  // each env's first action (mixed traffic)
  for (size_t e = 0; e < e_count; ++e) {
    scenes[e] = envs_[e].scene();
    offset[e + 1] = offset[e] + 2 * static_cast<size_t>(scenes[e].num_aircraft());
  }
  std::vector<double> actions(offset[e_count]);
  policy_->ActBatch(scenes, actions);
  // The shield's overrides replace the learned actions before they are flown and recorded.
  for (size_t e = 0; e < shields_.size(); ++e) {
    shields_[e].Apply(scenes[e], envs_[e].kinematics(),
                      std::span<double>(actions.data() + offset[e], offset[e + 1] - offset[e]));
  }
  pb::StepBatch batch;
  bool ended = false;
  for (size_t e = 0; e < e_count; ++e) {
    sim::Env& env = envs_[e];
    const int step = env.step_index();
    const std::span<const double> a(actions.data() + offset[e], offset[e + 1] - offset[e]);
    env.Step(a);
    const uint32_t env_id = static_cast<uint32_t>(e);
    wire::AppendRecord(&batch, actor_id_, env_id, episode_ids_[e], step, version_, scenes[e], a,
                       env.rewards());
    ++env_steps_;
    if (e == 0 && !recording_.empty()) recording_.push_back(env.scene());
    if (env.done()) {
      wire::AppendRecord(&batch, actor_id_, env_id, episode_ids_[e], step + 1, version_,
                         env.scene());
      ended = true;
    }
  }
  steps_->Publish(batch);
  ++messages_published_;
  records_published_ += batch.records_size();
  if (!ended) return;
  for (size_t e = 0; e < e_count; ++e) {
    sim::Env& env = envs_[e];
    if (!env.done()) continue;
    const sim::EpisodeMetrics m = env.episode_metrics();
    pb::EpisodeReport rep;
    rep.set_actor_id(actor_id_);
    rep.set_env_id(static_cast<uint32_t>(e));
    rep.set_episode(episode_ids_[e]);
    rep.set_reward(m.reward);
    rep.set_intrusions(m.intrusions);
    rep.set_drift_deg(m.drift_deg);
    rep.set_policy_version(version_);
    rep.set_los_events(m.safety.los_events);
    rep.set_aircraft_hours(m.safety.aircraft_hours);
    if (std::isfinite(m.safety.min_separation_m)) {
      rep.set_min_separation_frac(m.safety.min_separation_frac());
    }
    if (!shields_.empty()) rep.set_shield_overrides(shields_[e].overridden() - shield_at_start_[e]);
    episodes_out_->Publish(rep);
    ++episodes_;
    if (e == 0 && !recording_.empty()) PublishTrajectory(m);
    ++episode_ids_[e];
    episode_rng_[e] = env.rng_state();
    env.Reset();
    BeginShield(e);
    if (e == 0) MaybeRecord();
  }
}

void ActorLoop::set_trajectory_sink(Publisher<pb::EpisodeTrajectory>* sink, int every_episodes) {
  trajectories_ = sink;
  trajectory_every_ = every_episodes;
  MaybeRecord();
}

void ActorLoop::MaybeRecord() {
  recording_.clear();
  if (trajectories_ == nullptr || trajectory_every_ <= 0) return;
  if (last_recorded_ >= 0 && episodes_ - last_recorded_ < trajectory_every_) return;
  recording_.push_back(envs_[0].scene());
}

void ActorLoop::PublishTrajectory(const sim::EpisodeMetrics& m) {
  pb::EpisodeTrajectory t = MakeTrajectory(params_, recording_, m);
  t.set_actor_id(actor_id_);
  t.set_episode(static_cast<uint64_t>(episodes_));
  t.set_policy_version(version_);
  trajectories_->Publish(t);
  last_recorded_ = episodes_;
  recording_.clear();
}

}  // namespace skysep::actor
