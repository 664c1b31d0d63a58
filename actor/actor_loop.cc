#include "actor/actor_loop.h"

#include <algorithm>

#include <fmt/format.h>

#include "common/error.h"
#include "common/nets/weights.h"
#include "common/wire_checks.h"
#include "common/sim/rng.h"
#include "replay/scene_buffer.h"

namespace skysep::actor {

ActorLoop::ActorLoop(const pb::Config& config, uint32_t actor_id, Publisher<pb::StepBatch>* steps,
                     Publisher<pb::EpisodeReport>* episodes)
    : config_(config), actor_id_(actor_id), steps_(steps), episodes_out_(episodes) {
  params_ = sim::ResolveEnvParams(config.env());
  normalizer_ = std::make_unique<sim::Normalizer>(sim::LoadNormalizer(config.env(), params_));
  featurizer_ = std::make_unique<nets::Featurizer>(config.learner().architecture(), params_,
                                                   *normalizer_);
  torch::manual_seed(sim::EnvSeed(config.run().seed(), actor_id, 0) ^ 0x5eed5eed5eed5eedULL);
  actor_ = nets::Actor(featurizer_->Spec(config.learner().hidden()));
  policy_ = std::make_unique<TorchPolicy>(actor_, featurizer_.get(), /*deterministic=*/false);
  for (int e = 0; e < config.actor().num_envs(); ++e) {
    envs_.emplace_back(params_, sim::EnvSeed(config.run().seed(), actor_id, static_cast<uint64_t>(e)));
    envs_.back().Reset();
    episode_ids_.push_back(0);
  }
}

void ActorLoop::ApplyWeights(const pb::Weights& w) {
  if (w.version() > wire::kMaxWeightsVersion) {
    throw Error(ErrorCode::kInvalidArgument,
                fmt::format("weights version {}: above {} (2^40), more updates than any run makes",
                            w.version(), wire::kMaxWeightsVersion));
  }
  if (has_weights_ && w.version() == version_) return;
  nets::ImportActorWeights(w.blob(), &actor_);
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
  std::vector<float> packed;
  pb::StepBatch batch;
  batch.set_schema_version(1);
  const auto add = [&](size_t e, const sim::Scene& s, int step) {
    pb::StepRecord* r = batch.add_records();
    r->set_actor_id(actor_id_);
    r->set_env_id(static_cast<uint32_t>(e));
    r->set_episode(episode_ids_[e]);
    r->set_step_index(step);
    r->set_policy_version(version_);
    r->set_num_aircraft(s.num_aircraft());
    packed.resize(static_cast<size_t>(s.num_aircraft() * replay::kStateFloats));
    replay::PackScene(s, packed);
    r->mutable_state()->Add(packed.begin(), packed.end());
    return r;
  };
  bool ended = false;
  for (size_t e = 0; e < e_count; ++e) {
    sim::Env& env = envs_[e];
    const int step = env.step_index();
    const std::span<const double> a(actions.data() + offset[e], offset[e + 1] - offset[e]);
    env.Step(a);
    pb::StepRecord* r = add(e, scenes[e], step);
    for (double v : a) r->add_action(static_cast<float>(std::clamp(v, -1.0, 1.0)));
    r->mutable_reward()->Add(env.rewards().begin(), env.rewards().end());
    ++env_steps_;
    if (env.done()) {
      add(e, env.scene(), step + 1);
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
    rep.set_schema_version(1);
    rep.set_actor_id(actor_id_);
    rep.set_env_id(static_cast<uint32_t>(e));
    rep.set_episode(episode_ids_[e]);
    rep.set_reward(m.reward);
    rep.set_intrusions(m.intrusions);
    rep.set_drift_deg(m.drift_deg);
    rep.set_policy_version(version_);
    episodes_out_->Publish(rep);
    ++episodes_;
    ++episode_ids_[e];
    env.Reset();
  }
}

}  // namespace skysep::actor
